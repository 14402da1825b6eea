// A triangle mesh as the loaders and built-in models hand it to the filters: positions,
// normals, uvs and material colours per vertex, and a 32-bit triangle list. Counter-clockwise triangles
// face the viewer (GL's default glFrontFace).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "rasterizer/sampler.h"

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

  // Base colour textures (glTF), sampled with the uvs and multiplied into the colour.
  struct TextureRef {
    std::shared_ptr<const MipTexture> image;  // rgba8: sRGB-encoded values, as the colours
    SamplerState sampler;
  };
  std::vector<TextureRef> textures;
  // Draw order: runs of triangles [first, first + count) of `indices` (in indices, a
  // multiple of 3) and the texture each uses (-1: none). Empty: one untextured part.
  struct Part {
    size_t first = 0, count = 0;
    int texture = -1;
  };
  std::vector<Part> parts;

  size_t triangle_count() const { return indices.size() / 3; }
};

// Normals for a mesh (replacing any it has). Each corner of a triangle gets the sum of
// the face normals of the triangles around its position (welded: UV seams do not
// crease) that lie within crease_degrees of its own face, each weighted by its area
// times its corner angle there (so a fan of thin triangles does not outweigh one wide
// one). 180 or more: smooth everywhere; 0: flat. Vertices whose corners get different
// normals are split; the triangles keep their order. A zero-area triangle's corners take
// the smooth normal of their position, or +y where there is none.
void generate_normals(Mesh& m, float crease_degrees);
inline void generate_smooth_normals(Mesh& m) { generate_normals(m, 180.0f); }

}  // namespace xh
