// Rim lighting (seed report §4, inside its toon shader): light that wraps the object's
// outline, strongest where the surface turns away from the eye.
//
//   uniform float rimLight; uniform vec3 rimColor;
//   float rimLightIntensity = max(0.0, 1.0 - dot(ee, nn));
//   rimLightIntensity = smoothstep(rimLight, rimLight + 0.1, rimLightIntensity);
//
// Usable alone (this filter: the diffuse surface plus the rim) or inside toon, which calls
// rim_light(). The seed adds `rimLight` (the threshold) to its colour instead of the
// intensity; both here add rimLightIntensity * rimColor.
#pragma once

#include "npr/params.h"
#include "npr/surface.h"

namespace xh {

template <class T>
XH_INLINE T rim_light(const tvec3<T>& ee, const tvec3<T>& nn, float rimLight) {
  const T rimLightIntensity = max(T(1.0f) - dot(ee, nn), T(0.0f));
  return smoothstep(rimLight, rimLight + 0.1f, rimLightIntensity);
}

#define XH_RIM_PARAMS(X)                                                                   \
  X(color, diffuse, (0.85f, 0.55f, 0.25f), 0, 1, "surface colour, where the model has none")\
  X(f32, ambient, (0.15f), 0, 1, "light that reaches faces turned away from the light")   \
  X(f32, rimLight, (0.6f), 0, 1, "rim threshold on 1 - dot(ee, nn): lower is a wider rim") \
  X(color, rimColor, (1.0f, 0.0f, 0.0f), 0, 1, "rim colour (red, as in the report's figure)")

struct Rim : SeedSurface {
  static constexpr const char* name = "rim";
  XH_PARAMS(XH_RIM_PARAMS)

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                          FragmentOutputs<T, 1>& out) const {
    const tvec3<T> l(light());
    const tvec3<T> nn = normalize(in.n);
    const tvec3<T> ee = eye_direction(in.e);
    const T i = max(dot(l, nn), T(0.0f));
    const T rim = rim_light(ee, nn, rimLight);
    const tvec3<T> c = in.diffuse * (T(ambient) + T(1.0f - ambient) * i) + tvec3<T>(rimColor) * rim;
    out.color[0] = tvec4<T>(c, T(1.0f));
  }
};

}  // namespace xh
