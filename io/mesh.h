// A triangle mesh as the loaders and built-in models hand it to the filters: positions,
// normals, uvs and material colours per vertex, and a 32-bit triangle list. Counter-clockwise triangles
// face the viewer (GL's default glFrontFace).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace xh {

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uvs;
  // The surface colour per vertex, as a display (sRGB-encoded) value like the filters'
  // colour parameters (glTF: base colour factor times COLOR_0, encoded); empty when the
  // model gives none, and the filters use their own colour parameter.
  std::vector<glm::vec3> colors;
  std::vector<uint32_t> indices;  // three per triangle

  size_t triangle_count() const { return indices.size() / 3; }
};

// Smooth normals for a mesh that has none: area-weighted face normals summed over the
// triangles that share a position (so UV seams do not crease).
void generate_smooth_normals(Mesh& m);

}  // namespace xh
