// The G-buffer pass under the image-space filters (Sobel on normals or depth): the seed's
// vertex stage, and a fragment stage that writes what the surface is rather than how it
// looks, into one RGBA32F target:
//
//   out vec4 gbuffer;
//   void main() { gbuffer = vec4(normalize(n), length(e) * depth_scale); }
//
// xyz: the eye-space unit normal; w: the distance to the eye in units of depth_scale (the
// frame sets it to 1 / the scene's radius, so thresholds do not depend on the model's
// units). Linear distance, not window depth: window depth is hyperbolic, and a Sobel
// kernel over it would see edges far from the camera vanish.
#pragma once

#include "npr/surface.h"

namespace xh {

struct GBuffer : SeedSurface {
  float depth_scale = 1.0f;

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                          FragmentOutputs<T, 1>& out) const {
    // Orthographic: the distance along the view direction (e points at the eye plane).
    const T distance = orthographic ? in.e.z : length(in.e);
    out.color[0] = tvec4<T>(normalize(in.n), distance * T(depth_scale));
  }
};

}  // namespace xh
