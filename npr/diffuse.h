// Diffuse: the plain lit surface, the base every filter starts from. The vertex stage
// is the seed's, shared by toon, Gooch and hatching; the fragment stage is Lambert's
// cosine law with an ambient floor.
//
//   uniform mat4 PVM, VM; uniform mat3 m_normal; uniform mat4 m_view; uniform vec4 l_dir;
//   in vec4 position; in vec3 normal;  out vec3 n, e;
//   void main() { n = normalize(m_normal * normal); e = -vec3(VM * position);
//                 gl_Position = PVM * position; }
//
//   in vec3 n, e;  out vec4 colorOut;
//   void main() { vec3 l = normalize(vec3(m_view * -l_dir)); vec3 nn = normalize(n);
//                 float i = max(0.0, dot(l, nn));
//                 colorOut = vec4(diffuse.rgb * (ambient + (1 - ambient) * i), 1); }
#pragma once

#include "npr/attribs.h"
#include "npr/camera.h"
#include "rasterizer/program.h"

namespace xh {

struct Diffuse {
  // ---- uniforms ----
  glm::mat4 PVM{1.0f}, VM{1.0f}, m_view{1.0f};
  glm::mat3 m_normal{1.0f};
  glm::vec4 l_dir{-0.4f, -1.0f, -0.6f, 0.0f};  // light direction, world space
  glm::vec4 diffuse{0.85f, 0.55f, 0.25f, 1.0f};
  float ambient = 0.15f;

  void set_transforms(const Transforms& t) {
    PVM = t.PVM;
    VM = t.VM;
    m_view = t.m_view;
    m_normal = t.m_normal;
  }

  template <class T> using Attribs = SurfaceAttribs<T>;
  template <class T> struct Varyings {
    tvec3<T> n;
    tvec3<T> e;
  };

  // ---- vertex stage ----
  template <class T>
  XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    const tvec4<T> position(in.position, T(1.0f));
    out.n = normalize(m_normal * in.normal);
    out.e = -(VM * position).xyz();
    gl_Position = PVM * position;
  }

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                FragmentOutputs<T, 1>& out) const {
    const glm::vec3 l = glm::normalize(glm::vec3(m_view * -l_dir));
    const tvec3<T> nn = normalize(in.n);
    const T i = max(dot(tvec3<T>(l), nn), T(0.0f));
    const tvec3<T> c = tvec3<T>(glm::vec3(diffuse)) * (T(ambient) + T(1.0f - ambient) * i);
    out.color[0] = tvec4<T>(c, T(1.0f));
  }
};

}  // namespace xh
