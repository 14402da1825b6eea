// Reference visibility: which triangle is visible at each pixel centre, and at what depth,
// found by casting one ray per pixel centre with Embree (Embree 3, Debian's
// libembree-dev, linked PRIVATE), beside the same buffers written by the rasterizer. The
// two are compared pixel by pixel and every disagreement is classified.
//
// Rays are cast in clip space, through the very gl_Position values the vertex stage
// produced, so no camera or projection is assumed. A point of a triangle is seen at NDC
// (u, v) when x = u w and y = v w; in the 3D space (x, y, w) that is the ray t (u, v, 1)
// from the origin, with t = w. Clip space is linear in the triangle, so triangles stay
// triangles there, and Embree's barycentrics at the hit interpolate z and w exactly as
// the rasterizer's clip-space planes do. Points behind the eye (w <= 0) are never hit
// (t > 0); the near and far planes (-w <= z <= w, GL 4.5 §13.5) and back-face culling
// are an intersection filter that lets the ray go on. Embree runs in robust
// (watertight) mode, so a ray through a shared edge finds one of the two triangles.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "rasterizer/renderer.h"
#include "rasterizer/texture.h"

namespace xh {

// Per pixel, bottom row first: the visible triangle (index into the triangle list + 1;
// 0 = nothing) and its window depth (1 where nothing).
struct VisibilityBuffers {
  int width = 0, height = 0;
  std::vector<uint32_t> prim;
  std::vector<float> depth;
  uint32_t at(int x, int y) const { return prim[size_t(y) * size_t(width) + size_t(x)]; }
};

struct VisibilityScene {
  std::span<const glm::vec4> clip;       // gl_Position of every vertex
  std::span<const uint32_t> indices;     // triangle list
  bool cull_back = false;                // counter-clockwise front faces (GL's default)
};

// The Embree scene of a VisibilityScene (the scene's spans must outlive it): rays through
// any NDC point.
class ReferenceScene {
 public:
  explicit ReferenceScene(const VisibilityScene& s, int threads = 0);
  ~ReferenceScene();
  ReferenceScene(const ReferenceScene&) = delete;
  ReferenceScene& operator=(const ReferenceScene&) = delete;
  // The first surface the rasterizer would draw along the ray through NDC (u, v): its
  // triangle (+1; 0: none), clip w (the ray parameter) and window depth.
  struct Hit {
    uint32_t prim = 0;
    double w = 0.0, depth = 1.0;
  };
  Hit cast(double u, double v) const;
  // One ray per pixel centre of a w x h viewport at the origin, depth range [0, 1], rows
  // in parallel (16-ray packets).
  VisibilityBuffers visibility(int w, int h) const;
  // The same into `out`, reusing its storage.
  void visibility(int w, int h, VisibilityBuffers& out) const;

 private:
  struct Impl;
  Impl* impl_;
};

// ReferenceScene(s, threads).visibility(w, h).
VisibilityBuffers reference_visibility(const VisibilityScene& s, int w, int h, int threads = 0);

// The same buffers from the rasterizer: the triangles drawn with their gl_Position into
// an R32UI primitive-id target (gl_PrimitiveID + 1) and a depth32f target, depth test
// less, culling as asked.
VisibilityBuffers raster_visibility(Renderer& r, const VisibilityScene& s, int w, int h);
// The same into `out`, with the render targets kept in `targets` between calls (a frame
// loop that allocates nothing).
struct VisibilityTargets {
  Texture ids, depth;
};
void raster_visibility(Renderer& r, const VisibilityScene& s, int w, int h, VisibilityBuffers& out, VisibilityTargets& targets);

// A disagreement is: an edge tie (the pixel centre lies within edge_tolerance pixels of
// an edge of one of the two triangles, in window space: the fill rule and Embree's
// watertight test may settle it differently), a depth tie (both found a triangle, and
// their depths at the pixel centre differ by at most depth_tolerance: coplanar or
// crossing surfaces), or an error. Depths where the two agree on the triangle are
// compared too.
struct VisibilityReport {
  uint64_t pixels = 0, covered = 0;  // covered: either side found a triangle
  uint64_t agree = 0, edge_ties = 0, depth_ties = 0, errors = 0;
  uint64_t depth_errors = 0;         // same triangle, depth differs by more than depth_tolerance
                                     // plus the depth slope over 2/256 pixel (vertex snapping)
  double max_depth_difference = 0.0; // same triangle
  double edge_tolerance = 0.0, depth_tolerance = 0.0;
  Texture image;                     // rgba8: agree grey (by depth), edge ties yellow, depth ties blue, errors red
  std::string summary() const;
};

VisibilityReport compare_visibility(const VisibilityScene& s, const VisibilityBuffers& raster, const VisibilityBuffers& ref,
                                    double edge_tolerance = 2.0 / 256.0, double depth_tolerance = 1e-6);

}  // namespace xh
