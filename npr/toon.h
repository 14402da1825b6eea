// Toon shading (seed report §4): the diffuse term quantized into num_divisions bands,
// Blinn-Phong specular where the light reaches, and the rim light (rim.h).
//
//   uniform vec3 specular; uniform float shininess;
//   uniform int num_divisions; uniform float rimLight; uniform vec3 rimColor;
//   in vec3 n, e, diffuse;  out vec4 color;   // diffuse: see surface.h
//   void main() {
//     vec3 nn = normalize(n), ee = normalize(e);   // (surface.h: eye_direction)
//     vec3 l = normalize(vec3(m_view * -l_dir));
//     float i = max(0.0, dot(l, nn));
//     vec3 spec = vec3(0.0);
//     if (i > 0.0) {
//       vec3 h = normalize(l + ee);
//       float intSpec = max(dot(h, nn), 0.0);
//       spec = specular * pow(intSpec, shininess);
//     }
//     float rimLightIntensity = rim ? smoothstep(rimLight, rimLight + 0.1,
//                                                max(0.0, 1.0 - dot(ee, nn))) : 0.0;
//     float division = 1.0 / float(num_divisions);
//     i = ceil((i + 0.00001) * num_divisions) * division;
//     color = vec4(i * diffuse + rimLightIntensity * rimColor + spec, 1.0);
//   }
//
// The seed's last line adds rimLight, the threshold, to every pixel; the intensity is
// what belongs there.
#pragma once

#include "npr/params.h"
#include "npr/rim.h"
#include "npr/surface.h"

namespace xh {

#define XH_TOON_PARAMS(X)                                                                  \
  X(color, diffuse, (0.85f, 0.55f, 0.25f), 0, 1, "surface colour (the seed's diffuse), where the model has none") \
  X(color, specular, (0.5f, 0.5f, 0.5f), 0, 1, "specular colour")                          \
  X(f32, shininess, (32.0f), 1, 1000, "Blinn-Phong exponent")                              \
  X(i32, num_divisions, (4), 1, 64, "number of diffuse bands")                             \
  X(flag, rim, (true), 0, 1, "add the rim light")                                          \
  X(f32, rimLight, (0.6f), 0, 1, "rim threshold on 1 - dot(ee, nn): lower is a wider rim") \
  X(color, rimColor, (1.0f, 0.0f, 0.0f), 0, 1, "rim colour")

struct Toon : SeedSurface {
  static constexpr const char* name = "toon";
  // Its specular term's pow and second normalization (seed_specular): packed pixels pay.
  static constexpr bool costly_fragment = true;
  XH_PARAMS(XH_TOON_PARAMS)

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                          FragmentOutputs<T, 1>& out) const {
    const tvec3<T> nn = normalize(in.n);
    const tvec3<T> ee = eye_direction(in.e);
    const tvec3<T> l(light());
    T i = max(T(0.0f), dot(l, nn));
    const tvec3<T> spec = seed_specular(l, ee, nn, i, specular, shininess);
    const T rimLightIntensity = rim ? rim_light(ee, nn, rimLight) : T(0.0f);
    const float division = 1.0f / float(num_divisions);
    i = ceil((i + 0.00001f) * float(num_divisions)) * division;
    out.color[0] = tvec4<T>(in.diffuse * i + tvec3<T>(rimColor) * rimLightIntensity + spec, T(1.0f));
  }
};

}  // namespace xh
