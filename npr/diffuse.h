// Diffuse: the plain lit surface, what filters that only add lines (outlines, Sobel) are
// drawn over. The seed's vertex stage (surface.h); the fragment stage is Lambert's cosine
// law with an ambient floor:
//
//   uniform float ambient;
//   in vec3 n, e, diffuse;  out vec4 colorOut;   // diffuse: see surface.h
//   void main() {
//     vec3 l = normalize(vec3(m_view * -l_dir));
//     vec3 nn = normalize(n);
//     float i = max(0.0, dot(l, nn));
//     colorOut = vec4(diffuse * (ambient + (1.0 - ambient) * i), 1.0);
//   }
#pragma once

#include "npr/params.h"
#include "npr/surface.h"

namespace xh {

#define XH_DIFFUSE_PARAMS(X)                                                         \
  X(color, diffuse, (0.85f, 0.55f, 0.25f), 0, 1, "surface colour (the seed's diffuse), where the model has none") \
  X(f32, ambient, (0.15f), 0, 1, "light that reaches faces turned away from the light")

struct Diffuse : SeedSurface {
  static constexpr const char* name = "diffuse";
  XH_PARAMS(XH_DIFFUSE_PARAMS)

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                          FragmentOutputs<T, 1>& out) const {
    const tvec3<T> l(light());
    const tvec3<T> nn = normalize(in.n);
    const T i = max(dot(l, nn), T(0.0f));
    const tvec3<T> c = in.diffuse * (T(ambient) + T(1.0f - ambient) * i);
    out.color[0] = tvec4<T>(c, T(1.0f));
  }
};

}  // namespace xh
