// glTF 2.0 scenes in (.gltf with .bin, .glb, data: URIs), through Debian's tinygltf,
// flattened into world-space triangle meshes the filters can draw.
//
// What this layer adds to tinygltf, which accepts many broken files
// (../shared/invalid/tinygltf-2.7.0-debian-probe.tsv):
// - every accessor is checked against its buffer view and buffer with overflow-safe
//   64-bit arithmetic (offset, stride, count, element size), its type and component type
//   against what the attribute allows; sparse accessors are applied (tinygltf does not);
//   normalized integer attributes (KHR_mesh_quantization) are decoded as glTF 2.0 §3.11
//   says; indices are checked against the vertex count;
// - the node graph must be a forest (no cycles, no node with two parents), transforms
//   finite; a node's world matrix is parent * (matrix or T * R * S);
// - a negative-determinant world transform flips the winding, so front faces stay front;
// - file, buffer and image URIs may only name files inside the model's own folder
//   (no absolute paths, no "..", no scheme but data:), with size limits;
// - a required extension we do not implement is an error naming it; skins, morph targets
//   and animations are ignored with one warning each.
// Errors throw xh::Error as one line: "FILE: what (where)", where is a JSON pointer.
#pragma once

#include <string>
#include <vector>

#include "io/mesh.h"

namespace xh {

struct GltfLimits {
  uint64_t max_file_bytes = 1ull << 30;      // the .gltf/.glb and each buffer
  uint64_t max_vertices = 1ull << 26;        // per primitive
  uint64_t max_triangles = 1ull << 27;       // over the scene
  int max_node_depth = 1024;
};

// One drawable piece: a primitive of a mesh instanced by a node, in world space.
struct ScenePrimitive {
  Mesh mesh;             // world-space positions, unit normals (if the file had them)
  bool has_normals = false;
  int mesh_index = -1, primitive_index = -1, node_index = -1;
  glm::vec4 base_color{1.0f};       // pbrMetallicRoughness.baseColorFactor, linear
  std::vector<glm::vec3> color0;    // COLOR_0 (linear RGB), or empty
};

struct GltfScene {
  std::vector<ScenePrimitive> primitives;
  std::vector<std::string> warnings;
  glm::vec3 bounds_min{0.0f}, bounds_max{0.0f};
  size_t triangle_count() const;
  // Every primitive in one mesh (indices rebased); normals and uvs only if every
  // primitive has them, else none; colours (base colour times COLOR_0, sRGB-encoded) if
  // any primitive is coloured.
  Mesh merged() const;
};

// Loads the default scene (or scene 0, or every root node when the file has no scenes).
GltfScene load_gltf(const std::string& path, const GltfLimits& limits = {});

}  // namespace xh
