// The seed's vertex stage, shared by every surface filter (diffuse, toon, rim, Gooch,
// hatching), and the light direction its fragment stages start from:
//
//   uniform mat4 PVM, VM; uniform mat3 m_normal; uniform mat4 m_view; uniform vec4 l_dir;
//   in vec4 position; in vec3 normal; in vec3 color;
//   out vec3 n, e, diffuse;
//   void main() {
//     n = normalize(m_normal * normal);   // eye-space normal
//     e = -vec3(VM * position);           // towards the eye, in eye space
//     diffuse = color;                    // the surface colour (attribs.h)
//     gl_Position = PVM * position;
//   }
//   // fragment stage: vec3 l = normalize(vec3(m_view * -l_dir));
#pragma once

#include <cmath>

#include "npr/attribs.h"
#include "npr/camera.h"
#include "rasterizer/program.h"

namespace xh {

// The seed's Blinn-Phong highlight, computed only where the light reaches (i > 0):
//   if (i > 0.0) spec = specular * pow(max(dot(normalize(l + ee), nn), 0.0), shininess);
// GLSL's pow(x, y) is exp2(y log2 x); for a whole-number shininess (the default 32) it is
// taken by repeated squaring (glsl.h's pow(T, int)), closer to x^n and a fraction of the
// cost. The choice is made on the uniform's value, so every lane and both shading paths
// take the same function.
template <class T>
XH_INLINE tvec3<T> seed_specular(const tvec3<T>& l, const tvec3<T>& ee, const tvec3<T>& nn, const T& i,
                                 const glm::vec3& specular, float shininess) {
  const T intSpec = max(dot(normalize(l + ee), nn), T(0.0f));
  const bool whole = shininess == std::floor(shininess) && std::abs(shininess) <= 16777216.0f;
  const T p = whole ? pow(intSpec, static_cast<int>(shininess)) : pow(intSpec, T(shininess));
  return select(i > T(0.0f), tvec3<T>(specular) * p, tvec3<T>(T(0.0f)));
}

struct SeedSurface {
  // ---- uniforms (set per frame from the camera, not filter parameters) ----
  glm::mat4 PVM{1.0f}, VM{1.0f}, m_view{1.0f};
  glm::mat3 m_normal{1.0f};
  glm::vec4 l_dir{-0.4f, -1.0f, -0.6f, 0.0f};  // light direction, world space
  bool orthographic = false;

  void set_transforms(const Transforms& t) {
    PVM = t.PVM;
    VM = t.VM;
    m_view = t.m_view;
    m_normal = t.m_normal;
    orthographic = t.orthographic;
  }
  // The unit direction to the eye: the seed's normalize(e), which assumes a perspective
  // camera; under an orthographic one every point sees the eye along +z.
  //   vec3 ee = orthographic ? vec3(0.0, 0.0, 1.0) : normalize(e);
  template <class T> XH_INLINE tvec3<T> eye_direction(const tvec3<T>& e) const {
    return orthographic ? tvec3<T>(T(0.0f), T(0.0f), T(1.0f)) : normalize(e);
  }
  // l: towards the light, in eye space. Uniform over the draw, so prepare() computes it once
  // per draw (program.h). Computed in every fragment call, as the seed's GLSL does, it was
  // a matrix product, a square root and a division per group of 16 lanes: the compiler
  // cannot hoist them out of the tile loop, whose depth and colour stores might alias the
  // program's floats (toon on the 6k torus at 1080p, 2 threads: 3.10 -> 2.95 ms).
  void prepare() { l_eye = glm::normalize(glm::vec3(m_view * -l_dir)); }
  glm::vec3 light() const { return l_eye; }
  glm::vec3 l_eye{0.0f};  // set by prepare()

  template <class T> using Attribs = SurfaceAttribs<T>;
  template <class T> struct Varyings {
    tvec3<T> n;
    tvec3<T> e;
    tvec3<T> diffuse;  // the seed's uniform diffuse, or the model's colour
  };
  static constexpr const char* varying_decl = "vec3 n; vec3 e; vec3 diffuse;";

  // ---- vertex stage ----
  template <class T>
  XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    const tvec4<T> position(in.position, T(1.0f));
    out.n = normalize(m_normal * in.normal);
    out.e = -(VM * position).xyz();
    out.diffuse = in.color;
    gl_Position = PVM * position;
  }
};

}  // namespace xh
