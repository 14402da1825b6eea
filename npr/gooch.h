// Gooch shading (seed report §5; Gooch, Gooch, Shirley and Cohen, "A Non-Photorealistic
// Lighting Model for Automatic Technical Illustration", SIGGRAPH 1998): tone from cool to
// warm across the surface instead of dark to light, plus a Blinn-Phong highlight.
//
//   uniform vec3 coolColor, warmColor, specular; uniform float alpha, beta, shininess;
//   in vec3 n, e, diffuse;  out vec4 color;   // diffuse (k_d): see surface.h
//   void main() {
//     vec3 nn = normalize(n), ee = normalize(e);
//     vec3 l = normalize(vec3(m_view * -l_dir));
//     float diff = dot(l, nn);                 // unclamped: faces away are the cool half
//     vec3 finalCool = coolColor + alpha * diffuse;
//     vec3 finalWarm = warmColor + beta * diffuse;
//     float lerp = (1.0 + diff) / 2.0;
//     vec3 spec = diff > 0.0 ? specular * pow(max(dot(normalize(l + ee), nn), 0.0), shininess) : vec3(0.0);
//     color = vec4(lerp * finalWarm + (1.0 - lerp) * finalCool + spec, 1.0);
//   }
//
// The seed writes `alpha * * vec3(1)` (does not compile; the paper's k_d is the object
// colour) and clamps diff to [0, 1] before the lerp, which maps every face turned away
// from the light to one colour and throws the cool half away.
#pragma once

#include "npr/params.h"
#include "npr/surface.h"

namespace xh {

#define XH_GOOCH_PARAMS(X)                                                    \
  X(color, diffuse, (0.85f, 0.55f, 0.25f), 0, 1, "object colour (k_d), where the model has none")\
  X(color, coolColor, (0.0f, 0.0f, 0.8f), 0, 1, "cool tone (faces away from the light)") \
  X(color, warmColor, (0.4f, 0.4f, 0.0f), 0, 1, "warm tone (faces toward the light)")   \
  X(f32, alpha, (0.25f), 0, 1, "share of the object colour in the cool tone") \
  X(f32, beta, (0.5f), 0, 1, "share of the object colour in the warm tone")   \
  X(color, specular, (0.4f, 0.4f, 0.4f), 0, 1, "highlight colour")            \
  X(f32, shininess, (32.0f), 1, 1000, "Blinn-Phong exponent")

struct Gooch : SeedSurface {
  static constexpr const char* name = "gooch";
  // Its specular term's pow and second normalization (seed_specular): packed pixels pay.
  static constexpr bool costly_fragment = true;
  XH_PARAMS(XH_GOOCH_PARAMS)

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                          FragmentOutputs<T, 1>& out) const {
    const tvec3<T> nn = normalize(in.n);
    const tvec3<T> ee = eye_direction(in.e);
    const tvec3<T> l(light());
    const T diff = dot(l, nn);
    const tvec3<T> finalCool = tvec3<T>(coolColor) + in.diffuse * alpha;
    const tvec3<T> finalWarm = tvec3<T>(warmColor) + in.diffuse * beta;
    const T lerp = (T(1.0f) + diff) / 2.0f;
    const tvec3<T> spec = seed_specular(l, ee, nn, diff, specular, shininess);
    out.color[0] = tvec4<T>(finalWarm * lerp + finalCool * (T(1.0f) - lerp) + spec, T(1.0f));
  }
};

}  // namespace xh
