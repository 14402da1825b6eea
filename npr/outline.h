// Outlines (seed report §2, listing 2.1): a geometry stage over GL_TRIANGLES_ADJACENCY that
// emits, as line strips, the silhouette edges of the mesh: edges between a front-facing
// triangle and a back-facing neighbour, as seen from the eye. Optionally also border
// edges (no neighbour) and crease edges (dihedral angle above crease_angle).
//
// The seed computes N042 = cross(ps[4] - ps[0], ps[2] - ps[0]), the normal of the
// clockwise order, so its "front" test reads dotView < 0 and its neighbour test >= 0. Here
// the normals are the counter-clockwise ones (GL's default front face), so front means
// dot(N, c) > 0. Facing is decided in eye space, with c the direction from the triangle to
// the eye, as the seed does with camPos.
//
// The lines are drawn over the shaded surface with the depth test on, so hidden
// silhouettes are removed. GL applies no polygon offset to lines (GL 4.5 §14.6.5 offsets
// polygons only): the filled pass is offset instead (see kFilledPassOffset).
//
//   layout(triangles_adjacency) in;  layout(line_strip, max_vertices = 6) out;
//   in vec3 pe[];   // eye-space positions from the vertex stage
//   void EmitLine(int a, int b) { gl_Position = gl_in[a].gl_Position; EmitVertex();
//                                 gl_Position = gl_in[b].gl_Position; EmitVertex(); EndPrimitive(); }
#pragma once

#include <algorithm>
#include <cmath>

#include "npr/attribs.h"
#include "npr/camera.h"
#include "npr/params.h"
#include "rasterizer/program.h"

namespace xh {

#define XH_OUTLINE_PARAMS(X)                                                             \
  X(color, line_color, (0.0f, 0.0f, 0.0f), 0, 1, "line colour")                           \
  X(f32, line_width, (2.0f), 0.5, 255, "line width in pixels (glLineWidth)")              \
  X(i32, reference_height, (0), 0, 16384, "0: line_width is in pixels at any size; H: it is the width at an image H pixels tall, scaled with the image") \
  X(flag, borders, (true), 0, 1, "also draw edges with no neighbour (open rims)")         \
  X(flag, creases, (false), 0, 1, "also draw edges sharper than crease_angle")            \
  X(f32, crease_angle, (60.0f), 0, 180, "degrees between the two faces' normals for a crease")

struct Outline {
  static constexpr const char* name = "outlines";
  // ---- uniforms ----
  glm::mat4 PVM{1.0f}, VM{1.0f};
  bool orthographic = false;
  XH_PARAMS(XH_OUTLINE_PARAMS)

  // The filled pass under the lines: glPolygonOffset(factor, units). A line reaches
  // width / 2 pixels inside the silhouette, where the surface is nearer than the edge.
  // At a grazing silhouette the triangle next to the edge projects thinner than a pixel,
  // so the pixel inside is covered by the next one in, nearer by more than one pixel of
  // its own slope: factor 1 left gaps in 1-px silhouettes of a finely tessellated sphere
  // and 2 did not; a factor above the width lets hidden lines show through nearby
  // surfaces (test_filters.cpp, Outlines*, measures both).
  static glm::vec2 filled_pass_offset(float line_width) { return glm::vec2(std::max(2.0f, line_width), 1.0f); }

  // The glLineWidth of a frame `height` pixels tall: line_width, or with reference_height
  // line_width scaled to the image, so a 1080p and a 4K render show the same drawing.
  float width_for(int height) const {
    if (reference_height == 0) return line_width;
    return std::clamp(line_width * float(height) / float(reference_height), 0.5f, 255.0f);
  }

  void set_transforms(const Transforms& t) {
    PVM = t.PVM;
    VM = t.VM;
    orthographic = t.orthographic;
  }

  template <class T> using Attribs = SurfaceAttribs<T>;
  template <class T> struct Varyings {
    tvec3<T> pe;  // eye-space position: the eye is at the origin
  };
  static constexpr const char* varying_decl = "vec3 pe;";
  template <class T> struct GeomVaryings {};

  static constexpr GeometryIn geometry_in = GeometryIn::triangles_adjacency;
  static constexpr GeometryOut geometry_out = GeometryOut::line_strip;
  static constexpr int max_vertices = 6;

  // ---- vertex stage ----
  template <class T>
  XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    const tvec4<T> position(in.position, T(1.0f));
    out.pe = (VM * position).xyz();
    gl_Position = PVM * position;
  }

  // ---- geometry stage ----
  void geometry(const GeometryInputs<Varyings<float>, 6>& in, GeometryOutputs<GeomVaryings<float>>& out) const {
    glm::vec3 ps[6];
    for (int i = 0; i < 6; ++i) ps[i] = glm::vec3(in.v[i].pe.x, in.v[i].pe.y, in.v[i].pe.z);
    auto EmitLine = [&](int a, int b) {
      out.gl_Position = in.gl_in[a].gl_Position;
      out.EmitVertex();
      out.gl_Position = in.gl_in[b].gl_Position;
      out.EmitVertex();
      out.EndPrimitive();
    };
    // c: towards the eye from the triangle's centre (the seed's normalize(camPos - centre));
    // under an orthographic camera, +z for every triangle.
    const glm::vec3 c = orthographic ? glm::vec3(0.0f, 0.0f, 1.0f) : -(ps[0] + ps[2] + ps[4]) / 3.0f;
    const glm::vec3 N024 = glm::cross(ps[2] - ps[0], ps[4] - ps[0]);
    const bool front = glm::dot(N024, c) > 0.0f;
    const float cos_crease = creases ? std::cos(glm::radians(crease_angle)) : 1.0f;
    for (int e = 0; e < 6; e += 2) {
      const int a = e, b = (e + 2) % 6, adj = e + 1, own = (e + 4) % 6;
      // The adjacency builder's border rule: the adjacent vertex is our own third corner.
      if (ps[adj] == ps[own]) {
        if (borders) EmitLine(a, b);
        continue;
      }
      // The neighbour across a -> b, in its own counter-clockwise order (a, adj, b).
      const glm::vec3 Nadj = glm::cross(ps[adj] - ps[a], ps[b] - ps[a]);
      const glm::vec3 cadj = orthographic ? c : -(ps[a] + ps[adj] + ps[b]) / 3.0f;
      const bool adj_front = glm::dot(Nadj, cadj) > 0.0f;
      if (front && !adj_front) {
        EmitLine(a, b);  // silhouette: emitted by its front-facing side only
      } else if (creases && front && adj_front) {
        // Both faces see the edge; the one whose edge runs "forward" draws it.
        const glm::vec3 pa = ps[a], pb = ps[b];
        const bool forward = pa.x != pb.x ? pa.x < pb.x : pa.y != pb.y ? pa.y < pb.y : pa.z < pb.z;
        const float l = glm::length(N024) * glm::length(Nadj);
        if (forward && l > 0.0f && glm::dot(N024, Nadj) < cos_crease * l) EmitLine(a, b);
      }
    }
  }

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const GeomVaryings<T>&, const FragmentInputs<T, GeomVaryings<T>>&,
                FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(tvec3<T>(line_color), T(1.0f));
  }
};

}  // namespace xh
