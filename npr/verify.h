// crosshatch verify: the frame's visibility and its outlines checked against Embree ray
// casts (rasterizer/reference/visibility.h).
//
// Visibility: the surface's triangles, through the filters' vertex stage (surface.h), are
// drawn into a primitive-id and a depth buffer and ray cast through every pixel centre;
// each disagreement is an edge tie, a depth tie or an error (VisibilityReport).
//
// Outlines: the frame is drawn with diffuse+outlines and the silhouette geometry stage is
// run again on the CPU (the same Outline::geometry) to list the segments it emits. Each
// segment, clipped to the near and far planes, is sampled once per pixel of its length
// and a ray is cast through every sample: the sample is visible unless the first surface
// on its ray is nearer than it by more than `relative_depth_tolerance` of its distance.
//   - missing: a visible sample with no line pixel within one pixel of it;
//   - false: a line pixel whose samples within width / 2 + 1 pixels are all hidden (a
//     hidden silhouette drawn);
//   - stray: a line pixel with no sample near it (not a silhouette at all).
#pragma once

#include <string>

#include "npr/frame.h"
#include "rasterizer/reference/visibility.h"

namespace xh {

struct OutlineReport {
  uint64_t segments = 0;         // emitted by the geometry stage
  uint64_t samples = 0, visible_samples = 0, missing = 0;
  uint64_t line_pixels = 0, false_pixels = 0, stray_pixels = 0;
  double relative_depth_tolerance = 0.0;
  Texture image;  // rgba8: the frame faded, line pixels black, false red, stray magenta, missing green
  std::string summary() const;
};

struct VerifyReport {
  VisibilityReport visibility;
  OutlineReport outlines;
  bool ok() const { return visibility.errors == 0; }
};

// Checks the frame of `scene` at w x h; `outline` gives the line width and the border and
// crease options of the checked outlines.
VerifyReport verify_frame(Renderer& r, const FrameScene& scene, int w, int h, const Outline& outline = Outline{},
                          double relative_depth_tolerance = 1e-3);

}  // namespace xh
