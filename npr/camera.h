// The camera and the seed's matrix uniforms (PVM, VM, m_normal, m_view), computed once
// per draw on the host as Nau3D computes them for its GLSL.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace xh {

struct Camera {
  glm::vec3 eye{0.0f, 2.0f, 3.6f};
  glm::vec3 target{0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float fov_y_degrees = 40.0f;
  float near_plane = 0.5f, far_plane = 20.0f;
  // Orthographic (glTF "orthographic" cameras): half the view's height in world units
  // (glTF's ymag); the width follows the image's aspect.
  bool orthographic = false;
  float ortho_half_height = 1.0f;
};

struct Transforms {
  glm::mat4 PVM{1.0f};      // projection * view * model
  glm::mat4 VM{1.0f};       // view * model
  glm::mat3 m_normal{1.0f}; // inverse transpose of VM's upper 3x3: normals to eye space
  glm::mat4 m_view{1.0f};   // view: world directions (the light) to eye space
  bool orthographic = false; // the direction to the eye is +z everywhere, not -position
};

inline Transforms make_transforms(const Camera& c, const glm::mat4& model, float aspect) {
  Transforms t;
  const glm::mat4 view = glm::lookAt(c.eye, c.target, c.up);
  const glm::mat4 proj =
      c.orthographic ? glm::ortho(-c.ortho_half_height * aspect, c.ortho_half_height * aspect, -c.ortho_half_height,
                                  c.ortho_half_height, c.near_plane, c.far_plane)
                     : glm::perspective(glm::radians(c.fov_y_degrees), aspect, c.near_plane, c.far_plane);
  t.orthographic = c.orthographic;
  t.VM = view * model;
  t.PVM = proj * t.VM;
  t.m_normal = glm::transpose(glm::inverse(glm::mat3(t.VM)));
  t.m_view = view;
  return t;
}

}  // namespace xh
