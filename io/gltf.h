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

#include <memory>
#include <string>
#include <vector>

#include "io/mesh.h"
#include "rasterizer/sampler.h"

namespace xh {

struct GltfLimits {
  uint64_t max_file_bytes = 1ull << 30;      // the .gltf/.glb and each buffer
  uint64_t max_vertices = 1ull << 26;        // per primitive
  uint64_t max_triangles = 1ull << 27;       // over the scene
  int max_node_depth = 1024;
  uint64_t max_image_pixels = uint64_t(1) << 26;  // per decoded texture (8192 x 8192)
};

struct GltfOptions {
  // The scene to load: "" for the file's default (or scene 0), an index ("1"), or a
  // scene's name.
  std::string scene;
};

struct GltfMaterial {
  std::string name;
  glm::vec4 base_color{1.0f};  // pbrMetallicRoughness.baseColorFactor, linear
  int texture = -1;            // base colour texture: index into GltfScene::textures
  int texcoord = 0;            // the TEXCOORD_n set it reads
};

struct GltfTexture {
  std::string name;            // the image's name or URI
  std::shared_ptr<const MipTexture> image;  // rgba8, sRGB-encoded bytes, top row first
  SamplerState sampler;        // the glTF sampler (default: repeat, trilinear)
};

// A camera node (glTF 2.0 §3.10): looks down its local -z with +y up.
struct GltfCamera {
  std::string name;
  int node = -1;
  bool orthographic = false;
  double yfov = 0.8, aspect = 0.0;  // perspective; aspect 0: not given
  double xmag = 1.0, ymag = 1.0;    // orthographic
  double znear = 0.1, zfar = 0.0;   // zfar 0: infinite (perspective only)
  glm::dmat4 world{1.0};
};

// One drawable piece: a primitive of a mesh instanced by a node, in world space.
struct ScenePrimitive {
  Mesh mesh;             // world-space positions, unit normals (if the file had them)
  bool has_normals = false;
  int mesh_index = -1, primitive_index = -1, node_index = -1;
  glm::vec4 base_color{1.0f};       // pbrMetallicRoughness.baseColorFactor, linear
  std::vector<glm::vec3> color0;    // COLOR_0 (linear RGB), or empty
  int material = -1;                // index into GltfScene::materials
  int texture = -1;                 // its base colour texture (uvs then in mesh.uvs)
};

struct GltfScene {
  std::vector<ScenePrimitive> primitives;
  std::vector<GltfMaterial> materials;
  std::vector<GltfTexture> textures;
  std::vector<GltfCamera> cameras;  // the loaded scene's camera nodes, in node order
  std::vector<std::string> scene_names;  // every scene of the file
  int scene_index = -1;             // the one loaded (-1: the file has no scenes)
  std::vector<std::string> warnings;
  glm::vec3 bounds_min{0.0f}, bounds_max{0.0f};
  size_t triangle_count() const;
  // Every primitive in one mesh (indices rebased), one part per run of primitives with
  // the same base colour texture; normals only if every primitive has them, else none;
  // uvs if any has them (zero elsewhere); colours (base colour times COLOR_0,
  // sRGB-encoded) if any primitive is coloured.
  Mesh merged() const;
};

// Loads the chosen scene (default: the file's default scene, or scene 0, or every root
// node when the file has no scenes).
GltfScene load_gltf(const std::string& path, const GltfLimits& limits = {}, const GltfOptions& options = {});
// The same from the file's bytes; `path` names it in errors, and external URIs resolve
// inside `folder` only (empty: none resolve).
GltfScene load_gltf_bytes(const std::vector<unsigned char>& bytes, const std::string& path, const std::string& folder,
                          const GltfLimits& limits = {}, const GltfOptions& options = {});

}  // namespace xh
