// glTF 2.0 loading and validation (see gltf.h).
#include "io/gltf.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "io/image.h"
#include "rasterizer/error.h"
#include "rasterizer/sampler.h"

namespace xh {

size_t GltfScene::triangle_count() const {
  size_t n = 0;
  for (const ScenePrimitive& p : primitives) n += p.mesh.triangle_count();
  return n;
}

Mesh GltfScene::merged() const {
  Mesh m;
  bool normals = true;
  bool uvs = false, colors = false;
  for (const GltfTexture& t : textures) m.textures.push_back({t.image, t.sampler});
  for (const ScenePrimitive& p : primitives) {
    normals = normals && p.has_normals;
    uvs = uvs || p.mesh.uvs.size() == p.mesh.positions.size();
    colors = colors || !p.color0.empty() || glm::vec3(p.base_color) != glm::vec3(1.0f) || p.texture >= 0;
  }
  for (const ScenePrimitive& p : primitives) {
    const uint32_t base = static_cast<uint32_t>(m.positions.size());
    m.positions.insert(m.positions.end(), p.mesh.positions.begin(), p.mesh.positions.end());
    if (normals) m.normals.insert(m.normals.end(), p.mesh.normals.begin(), p.mesh.normals.end());
    if (uvs) {
      if (p.mesh.uvs.size() == p.mesh.positions.size()) m.uvs.insert(m.uvs.end(), p.mesh.uvs.begin(), p.mesh.uvs.end());
      else m.uvs.resize(m.positions.size(), glm::vec2(0.0f));
    }
    const size_t first = m.indices.size();
    if (!m.parts.empty() && m.parts.back().texture == p.texture) m.parts.back().count += p.mesh.indices.size();
    else m.parts.push_back({first, p.mesh.indices.size(), p.texture});
    if (colors) {
      // The material's base colour times COLOR_0 (glTF 2.0 §3.9.2), per vertex; both are
      // linear, the filters' colours are display values (the seed writes them straight
      // to a non-sRGB framebuffer), so the product is encoded to sRGB.
      for (size_t v = 0; v < p.mesh.positions.size(); ++v) {
        const glm::vec3 c = glm::vec3(p.base_color) * (p.color0.empty() ? glm::vec3(1.0f) : p.color0[v]);
        m.colors.emplace_back(linear_to_srgb(c.r), linear_to_srgb(c.g), linear_to_srgb(c.b));
      }
    }
    for (uint32_t i : p.mesh.indices) m.indices.push_back(base + i);
  }
  return m;
}

namespace {

namespace fs = std::filesystem;

struct Ctx {
  std::string file;
  const tinygltf::Model* model = nullptr;
  const GltfLimits* limits = nullptr;
  const std::vector<GltfMaterial>* materials = nullptr;  // parsed, before any primitive
  // Per material: KHR_texture_transform of its base colour texture, as
  // uv' = offset + R(rotation) * (scale * uv) (the extension's T * R * S).
  struct UvTransform {
    bool any = false;
    glm::dvec2 offset{0.0}, scale{1.0};
    double rotation = 0.0;
  };
  const std::vector<UvTransform>* uv_transforms = nullptr;
  [[noreturn]] void fail(const std::string& what, const std::string& where) const {
    throw Error(file + ": " + what + " (" + where + ")");
  }
};

// ---- File access confined to the model's folder ----
struct FsGuard {
  fs::path root;
  uint64_t max_bytes = 0;
  std::string error;
};

bool guard_exists(const std::string& p, void* user) {
  auto* g = static_cast<FsGuard*>(user);
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(p, ec);
  if (ec) return false;
  const auto rel = c.lexically_relative(g->root);
  if (rel.empty() || *rel.begin() == "..") return false;
  return fs::is_regular_file(c, ec);
}
std::string guard_expand(const std::string& p, void*) { return p; }
bool guard_read(std::vector<unsigned char>* out, std::string* err, const std::string& p, void* user) {
  auto* g = static_cast<FsGuard*>(user);
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(p, ec);
  const auto rel = ec ? fs::path() : c.lexically_relative(g->root);
  if (ec || rel.empty() || *rel.begin() == "..") {
    if (err) *err = "refused: '" + p + "' is outside the model's folder";
    g->error = "URI '" + p + "' is outside the model's folder";
    return false;
  }
  const uint64_t size = fs::file_size(c, ec);
  if (ec) {
    if (err) *err = "cannot read '" + p + "'";
    return false;
  }
  if (size > g->max_bytes) {
    g->error = "'" + p + "' is " + std::to_string(size) + " bytes, over the limit of " + std::to_string(g->max_bytes);
    if (err) *err = g->error;
    return false;
  }
  std::ifstream in(c, std::ios::binary);
  out->resize(size);
  if (size && !in.read(reinterpret_cast<char*>(out->data()), static_cast<std::streamsize>(size))) {
    if (err) *err = "cannot read '" + p + "'";
    return false;
  }
  return true;
}
bool guard_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err = "writing is not allowed";
  return false;
}

// tinygltf hands over each image's encoded bytes (read through the guarded file
// callbacks, a data: URI or a buffer view); they are kept, and decoded by OpenImageIO
// only for the images a material uses (load_materials).
bool keep_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                int size, void*) {
  if (size < 0) return false;
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

// ---- Accessors ----
int components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}
int component_bytes(int ct) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

// Component c of element i at p, as a float; normalized integers decoded (glTF 2.0 §3.11:
// signed as max(c / (2^(n-1) - 1), -1), unsigned as c / (2^n - 1)).
double read_component(const unsigned char* p, int ct, bool normalized) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return double(f); }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const int8_t v = static_cast<int8_t>(p[0]);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0 : v; }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return v; }
  }
  return 0.0;
}

// The bytes of `count` elements of `elem` bytes at `offset` in view `view` with `stride`
// (0: packed), checked against the view and its buffer. Returns the first element.
const unsigned char* view_span(const Ctx& cx, int view, uint64_t offset, uint64_t count, uint64_t elem,
                               uint64_t stride, const std::string& where, uint64_t& out_stride) {
  const tinygltf::Model& m = *cx.model;
  if (view < 0 || static_cast<size_t>(view) >= m.bufferViews.size()) {
    cx.fail("buffer view " + std::to_string(view) + " does not exist", where);
  }
  const tinygltf::BufferView& bv = m.bufferViews[static_cast<size_t>(view)];
  const std::string vw = "/bufferViews/" + std::to_string(view);
  if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= m.buffers.size()) {
    cx.fail("buffer " + std::to_string(bv.buffer) + " does not exist", vw);
  }
  const tinygltf::Buffer& b = m.buffers[static_cast<size_t>(bv.buffer)];
  const uint64_t bsize = b.data.size();
  if (bv.byteOffset > bsize || bv.byteLength > bsize - bv.byteOffset) {
    cx.fail("byteOffset " + std::to_string(bv.byteOffset) + " + byteLength " + std::to_string(bv.byteLength) +
                " is past the end of buffer " + std::to_string(bv.buffer) + " (" + std::to_string(bsize) + " bytes)",
            vw);
  }
  // glTF 2.0 §5.11: byteStride in [4, 252], a multiple of 4, and no greater than the view.
  if (bv.byteStride && (bv.byteStride < 4 || bv.byteStride > 252 || bv.byteStride % 4 != 0 || bv.byteStride > bv.byteLength)) {
    cx.fail("byteStride " + std::to_string(bv.byteStride) + " is outside 4..252, not a multiple of 4, or greater than byteLength " +
                std::to_string(bv.byteLength),
            vw + "/byteStride");
  }
  const uint64_t s = bv.byteStride ? bv.byteStride : (stride ? stride : elem);
  if (bv.byteStride && (bv.byteStride < elem || bv.byteStride > 252 || bv.byteStride % 4 != 0)) {
    cx.fail("byteStride " + std::to_string(bv.byteStride) + " is invalid for elements of " + std::to_string(elem) +
                " bytes",
            vw);
  }
  out_stride = s;
  if (count == 0) return b.data.data() + bv.byteOffset;
  // offset + (count - 1) * s + elem <= byteLength, without overflow.
  const uint64_t len = bv.byteLength;
  if (offset > len || elem > len - offset || count - 1 > (len - offset - elem) / s) {
    cx.fail(std::to_string(count) + " elements of " + std::to_string(elem) + " bytes at offset " +
                std::to_string(offset) + " with stride " + std::to_string(s) + " overrun buffer view " +
                std::to_string(view) + " (" + std::to_string(len) + " bytes)",
            where);
  }
  return b.data.data() + bv.byteOffset + offset;
}

// Reads accessor `index` as `want` doubles per element (VEC2/VEC3/VEC4/SCALAR), applying
// sparse substitution. `allowed` lists the component types the attribute may use.
std::vector<double> read_accessor(const Ctx& cx, int index, int want_type, std::initializer_list<int> allowed,
                                  const std::string& where, bool allow_vec4_for_vec3 = false) {
  const tinygltf::Model& m = *cx.model;
  if (index < 0 || static_cast<size_t>(index) >= m.accessors.size()) {
    cx.fail("accessor " + std::to_string(index) + " does not exist", where);
  }
  const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(index)];
  const std::string aw = "/accessors/" + std::to_string(index);
  int nc = components(a.type);
  const int want = components(want_type);
  if (!(a.type == want_type || (allow_vec4_for_vec3 && want == 3 && nc == 4))) {
    cx.fail("accessor type " + std::to_string(a.type) + " is not the expected " + std::to_string(want_type), aw);
  }
  if (std::find(allowed.begin(), allowed.end(), a.componentType) == allowed.end()) {
    cx.fail("component type " + std::to_string(a.componentType) + " is not allowed here", aw);
  }
  if (a.count > cx.limits->max_vertices * 3) {
    cx.fail("count " + std::to_string(a.count) + " is over the limit", aw);
  }
  const uint64_t cb = static_cast<uint64_t>(component_bytes(a.componentType));
  const uint64_t elem = cb * static_cast<uint64_t>(nc);
  std::vector<double> out(a.count * static_cast<size_t>(want), 0.0);
  if (a.bufferView >= 0) {
    uint64_t stride = 0;
    const unsigned char* p = view_span(cx, a.bufferView, a.byteOffset, a.count, elem, 0, aw, stride);
    if (a.byteOffset % cb != 0) cx.fail("byteOffset " + std::to_string(a.byteOffset) + " is not aligned", aw);
    for (size_t i = 0; i < a.count; ++i) {
      for (int c = 0; c < want; ++c) {
        out[i * want + c] = read_component(p + i * stride + c * cb, a.componentType, a.normalized);
      }
    }
  }
  if (a.sparse.isSparse) {
    const std::string sw = aw + "/sparse";
    if (a.sparse.count <= 0 || static_cast<size_t>(a.sparse.count) > a.count) {
      cx.fail("sparse count " + std::to_string(a.sparse.count) + " is outside 1.." + std::to_string(a.count), sw);
    }
    const int ict = a.sparse.indices.componentType;
    if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      cx.fail("sparse index component type " + std::to_string(ict) + " is invalid", sw + "/indices");
    }
    const uint64_t n = static_cast<uint64_t>(a.sparse.count);
    uint64_t is = 0, vs = 0;
    const unsigned char* ip = view_span(cx, a.sparse.indices.bufferView, static_cast<uint64_t>(a.sparse.indices.byteOffset),
                                        n, static_cast<uint64_t>(component_bytes(ict)), 0, sw + "/indices", is);
    const unsigned char* vp = view_span(cx, a.sparse.values.bufferView, static_cast<uint64_t>(a.sparse.values.byteOffset),
                                        n, elem, elem, sw + "/values", vs);
    int64_t prev = -1;
    for (uint64_t k = 0; k < n; ++k) {
      const auto target = static_cast<int64_t>(read_component(ip + k * is, ict, false));
      if (target <= prev || static_cast<uint64_t>(target) >= a.count) {
        cx.fail("sparse index " + std::to_string(target) + " at " + std::to_string(k) +
                    " is out of range or not increasing",
                sw + "/indices");
      }
      prev = target;
      for (int c = 0; c < want; ++c) {
        out[static_cast<size_t>(target) * want + c] = read_component(vp + k * vs + c * cb, a.componentType, a.normalized);
      }
    }
  }
  (void)nc;
  return out;
}

glm::dmat4 local_matrix(const Ctx& cx, const tinygltf::Node& n, int index) {
  const std::string where = "/nodes/" + std::to_string(index);
  glm::dmat4 m(1.0);
  if (!n.matrix.empty()) {
    if (n.matrix.size() != 16) cx.fail("matrix has " + std::to_string(n.matrix.size()) + " numbers, not 16", where);
    for (int i = 0; i < 16; ++i) m[i / 4][i % 4] = n.matrix[static_cast<size_t>(i)];  // column-major
  } else {
    glm::dvec3 t(0.0), s(1.0);
    glm::dquat r(1.0, 0.0, 0.0, 0.0);
    if (!n.translation.empty()) {
      if (n.translation.size() != 3) cx.fail("translation needs 3 numbers", where);
      t = glm::dvec3(n.translation[0], n.translation[1], n.translation[2]);
    }
    if (!n.rotation.empty()) {
      if (n.rotation.size() != 4) cx.fail("rotation needs 4 numbers", where);
      // glTF stores (x, y, z, w); glm's constructor takes (w, x, y, z).
      r = glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
      const double len = glm::length(r);
      if (!(len > 0.0) || !std::isfinite(len)) cx.fail("rotation is not a unit quaternion", where);
      r = r / len;
    }
    if (!n.scale.empty()) {
      if (n.scale.size() != 3) cx.fail("scale needs 3 numbers", where);
      s = glm::dvec3(n.scale[0], n.scale[1], n.scale[2]);
    }
    m = glm::translate(glm::dmat4(1.0), t) * glm::mat4_cast(r) * glm::scale(glm::dmat4(1.0), s);
  }
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(m[i / 4][i % 4])) cx.fail("transform is not finite", where);
  }
  return m;
}

void add_primitive(const Ctx& cx, GltfScene& scene, int mesh_index, int prim_index, int node_index,
                   const glm::dmat4& world, std::set<std::string>& warned) {
  const tinygltf::Model& m = *cx.model;
  const tinygltf::Primitive& p = m.meshes[static_cast<size_t>(mesh_index)].primitives[static_cast<size_t>(prim_index)];
  const std::string where = "/meshes/" + std::to_string(mesh_index) + "/primitives/" + std::to_string(prim_index);
  if (!p.targets.empty() && warned.insert("morph").second) scene.warnings.push_back("morph targets are ignored");
  const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
  if (mode < 0 || mode > 6) cx.fail("primitive mode " + std::to_string(mode) + " is not a glTF mode", where);
  if (mode < TINYGLTF_MODE_TRIANGLES) {
    if (warned.insert("mode").second) scene.warnings.push_back("points and lines primitives are not drawn by the filters");
    return;
  }
  auto pos_it = p.attributes.find("POSITION");
  if (pos_it == p.attributes.end()) cx.fail("primitive has no POSITION", where);
  constexpr int F = TINYGLTF_COMPONENT_TYPE_FLOAT, B = TINYGLTF_COMPONENT_TYPE_BYTE, UB = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                S = TINYGLTF_COMPONENT_TYPE_SHORT, US = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  const std::vector<double> pos = read_accessor(cx, pos_it->second, TINYGLTF_TYPE_VEC3, {F, B, UB, S, US}, where + "/attributes/POSITION");
  const size_t nv = pos.size() / 3;
  if (nv > cx.limits->max_vertices) cx.fail(std::to_string(nv) + " vertices is over the limit", where);
  ScenePrimitive sp;
  sp.mesh_index = mesh_index;
  sp.primitive_index = prim_index;
  sp.node_index = node_index;
  Mesh& mesh = sp.mesh;
  mesh.positions.resize(nv);
  for (size_t v = 0; v < nv; ++v) {
    const glm::dvec4 w = world * glm::dvec4(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2], 1.0);
    mesh.positions[v] = glm::vec3(w);
    if (!std::isfinite(mesh.positions[v].x) || !std::isfinite(mesh.positions[v].y) || !std::isfinite(mesh.positions[v].z)) {
      cx.fail("position " + std::to_string(v) + " is not finite", where + "/attributes/POSITION");
    }
  }
  const glm::dmat3 nmat = glm::transpose(glm::inverse(glm::dmat3(world)));
  if (auto it = p.attributes.find("NORMAL"); it != p.attributes.end()) {
    const std::vector<double> nrm = read_accessor(cx, it->second, TINYGLTF_TYPE_VEC3, {F, B, S}, where + "/attributes/NORMAL");
    if (nrm.size() / 3 != nv) cx.fail("NORMAL count differs from POSITION count", where);
    mesh.normals.resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      const glm::dvec3 n = nmat * glm::dvec3(nrm[3 * v], nrm[3 * v + 1], nrm[3 * v + 2]);
      const double len = glm::length(n);
      mesh.normals[v] = len > 0.0 && std::isfinite(len) ? glm::vec3(n / len) : glm::vec3(0.0f, 0.0f, 1.0f);
    }
    sp.has_normals = true;
  }
  if (p.material >= 0 && static_cast<size_t>(p.material) >= cx.materials->size()) {
    cx.fail("material " + std::to_string(p.material) + " does not exist", where);
  }
  const GltfMaterial* material = p.material >= 0 ? &(*cx.materials)[static_cast<size_t>(p.material)] : nullptr;
  // The uvs: the set the base colour texture reads (TEXCOORD_0 without one).
  const std::string uv_name = "TEXCOORD_" + std::to_string(material && material->texture >= 0 ? material->texcoord : 0);
  if (auto it = p.attributes.find(uv_name); it != p.attributes.end()) {
    const std::vector<double> uv = read_accessor(cx, it->second, TINYGLTF_TYPE_VEC2, {F, B, UB, S, US}, where + "/attributes/" + uv_name);
    if (uv.size() / 2 != nv) cx.fail(uv_name + " count differs from POSITION count", where);
    const Ctx::UvTransform tr = material ? (*cx.uv_transforms)[static_cast<size_t>(p.material)] : Ctx::UvTransform{};
    const double c = std::cos(tr.rotation), s = std::sin(tr.rotation);
    mesh.uvs.resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      glm::dvec2 t(uv[2 * v], uv[2 * v + 1]);
      if (tr.any) {
        t *= tr.scale;
        t = glm::dvec2(c * t.x + s * t.y, -s * t.x + c * t.y) + tr.offset;
      }
      mesh.uvs[v] = glm::vec2(t);
    }
    if (material) sp.texture = material->texture;
  } else if (material && material->texture >= 0) {
    if (warned.insert("uvs").second) scene.warnings.push_back("a textured primitive has no " + uv_name + ": drawn untextured (" + where + ")");
  }
  if (auto it = p.attributes.find("COLOR_0"); it != p.attributes.end()) {
    // glTF 2.0 §3.7.2.1: VEC3 or VEC4, float or normalized unsigned byte/short; linear
    // RGB. Alpha is read and dropped: the filters draw opaque surfaces.
    const int ai = it->second;
    if (ai >= 0 && static_cast<size_t>(ai) < m.accessors.size() && m.accessors[static_cast<size_t>(ai)].componentType != F &&
        !m.accessors[static_cast<size_t>(ai)].normalized) {
      cx.fail("COLOR_0 integer components must be normalized", where + "/attributes/COLOR_0");
    }
    const std::vector<double> col = read_accessor(cx, ai, TINYGLTF_TYPE_VEC3, {F, UB, US}, where + "/attributes/COLOR_0", true);
    if (col.size() / 3 != nv) cx.fail("COLOR_0 count differs from POSITION count", where);
    sp.color0.resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      sp.color0[v] = glm::clamp(glm::vec3(float(col[3 * v]), float(col[3 * v + 1]), float(col[3 * v + 2])), 0.0f, 1.0f);
    }
  }
  std::vector<uint32_t> idx;
  if (p.indices >= 0) {
    const std::vector<double> ix = read_accessor(cx, p.indices, TINYGLTF_TYPE_SCALAR,
                                                 {UB, US, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT}, where + "/indices");
    idx.resize(ix.size());
    // glTF 2.0 §3.7.2.1: indices must not hold the primitive restart value of their type
    // (GL would cut the strip there; glTF forbids it).
    const int ict = m.accessors[static_cast<size_t>(p.indices)].componentType;
    const double restart = ict == UB ? 255.0 : ict == US ? 65535.0 : 4294967295.0;
    for (size_t i = 0; i < ix.size(); ++i) {
      if (ix[i] == restart) {
        cx.fail("index " + std::to_string(i) + " is the primitive restart value " + std::to_string(uint64_t(restart)), where + "/indices");
      }
      if (ix[i] >= double(nv)) {
        cx.fail("index " + std::to_string(static_cast<uint64_t>(ix[i])) + " at position " + std::to_string(i) +
                    " is out of range for " + std::to_string(nv) + " vertices",
                where + "/indices");
      }
      idx[i] = static_cast<uint32_t>(ix[i]);
    }
  } else {
    idx.resize(nv);
    for (size_t i = 0; i < nv; ++i) idx[i] = static_cast<uint32_t>(i);
  }
  // Strips and fans become lists, in GL's order (odd strip triangles swap their first two).
  std::vector<uint32_t>& tri = mesh.indices;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (idx.size() % 3 != 0) cx.fail(std::to_string(idx.size()) + " vertices is not a whole number of triangles", where);
    tri = idx;
  } else {
    for (size_t k = 0; k + 2 < idx.size(); ++k) {
      if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        if (k % 2 == 0) tri.insert(tri.end(), {idx[k], idx[k + 1], idx[k + 2]});
        else tri.insert(tri.end(), {idx[k + 1], idx[k], idx[k + 2]});
      } else {
        tri.insert(tri.end(), {idx[0], idx[k + 1], idx[k + 2]});
      }
    }
  }
  // Triangles with a repeated index draw nothing: unusual, not broken (a warning).
  size_t degenerate = 0;
  for (size_t t = 0; t + 2 < tri.size(); t += 3) degenerate += tri[t] == tri[t + 1] || tri[t + 1] == tri[t + 2] || tri[t] == tri[t + 2];
  if (degenerate) {
    scene.warnings.push_back(std::to_string(degenerate) + " of " + std::to_string(tri.size() / 3) +
                             " triangles repeat an index and draw nothing (" + where + ")");
  }
  // A mirroring transform turns counter-clockwise into clockwise: flip back.
  if (glm::determinant(glm::dmat3(world)) < 0.0) {
    for (size_t t = 0; t + 2 < tri.size(); t += 3) std::swap(tri[t + 1], tri[t + 2]);
  }
  if (material) {
    sp.material = p.material;
    sp.base_color = material->base_color;
  }
  if (scene.triangle_count() + mesh.triangle_count() > cx.limits->max_triangles) {
    cx.fail("the scene has more than " + std::to_string(cx.limits->max_triangles) + " triangles", where);
  }
  scene.primitives.push_back(std::move(sp));
}

// tinygltf's multi-line messages as one line (errors are one line, "FILE: what").
std::string one_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s) if (c == '\n') c = ';';
  return s;
}

// Extensions we implement (or that change nothing we draw).
const std::set<std::string>& supported_extensions() {
  static const std::set<std::string> s = {"KHR_mesh_quantization", "KHR_materials_emissive_strength",
                                          "KHR_texture_transform"};
  return s;
}

// Before tinygltf sees the file: a required extension we do not implement is named as
// such (tinygltf would fail later on its data with a less useful message).
void check_required_extensions(const std::string& path, const std::vector<unsigned char>& bytes, bool glb) {
  const unsigned char* json = bytes.data();
  size_t len = bytes.size();
  if (glb) {
    // 12-byte header, then the JSON chunk: length, type "JSON" (glTF 2.0 §4.4).
    if (bytes.size() < 20) return;  // tinygltf reports the broken container
    uint32_t clen = 0, ctype = 0;
    std::memcpy(&clen, bytes.data() + 12, 4);
    std::memcpy(&ctype, bytes.data() + 16, 4);
    if (ctype != 0x4E4F534Au || clen > bytes.size() - 20) return;
    json = bytes.data() + 20;
    len = clen;
  }
  // JSON nested deeper than any glTF needs is refused before any parser sees it:
  // tinygltf converts "extras" to its values recursively, and 100000 nested arrays
  // overflowed the stack (tests/regressions/gltf/json_nesting_bomb.gltf, written as a fuzz seed).
  constexpr int kMaxDepth = 256;
  int depth = 0;
  bool in_string = false, escaped = false;
  for (size_t i = 0; i < len; ++i) {
    const unsigned char c = json[i];
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxDepth) {
        throw Error(path + ": JSON nested deeper than " + std::to_string(kMaxDepth) + " levels (byte " + std::to_string(i) + ")");
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  const nlohmann::json j = nlohmann::json::parse(json, json + len, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return;
  auto it = j.find("extensionsRequired");
  if (it == j.end() || !it->is_array()) return;
  for (size_t i = 0; i < it->size(); ++i) {
    const auto& x = (*it)[i];
    if (x.is_string() && !supported_extensions().count(x.get<std::string>())) {
      throw Error(path + ": required extension " + x.get<std::string>() + " is not supported (/extensionsRequired/" +
                  std::to_string(i) + ")");
    }
  }
}

// glTF sampler -> SamplerState (glTF 2.0 §5.26; the GL enums). No sampler: repeat and
// trilinear, the "auto filtering" the spec suggests.
SamplerState sampler_state(const Ctx& cx, int index, const std::string& where) {
  SamplerState s;
  s.mip_filter = MipFilter::linear;
  if (index < 0) return s;
  const tinygltf::Model& m = *cx.model;
  if (static_cast<size_t>(index) >= m.samplers.size()) cx.fail("sampler " + std::to_string(index) + " does not exist", where);
  const tinygltf::Sampler& g = m.samplers[static_cast<size_t>(index)];
  const std::string sw = "/samplers/" + std::to_string(index);
  auto wrap = [&](int w, const char* field) {
    switch (w) {
      case -1: case 10497: return Wrap::repeat;
      case 33071: return Wrap::clamp_to_edge;
      case 33648: return Wrap::mirrored_repeat;
      default: cx.fail(std::string(field) + " " + std::to_string(w) + " is not a wrap mode", sw);
    }
  };
  s.wrap_s = wrap(g.wrapS, "wrapS");
  s.wrap_t = wrap(g.wrapT, "wrapT");
  switch (g.magFilter) {
    case -1: case 9729: s.mag_filter = Filter::linear; break;
    case 9728: s.mag_filter = Filter::nearest; break;
    default: cx.fail("magFilter " + std::to_string(g.magFilter) + " is not a filter", sw);
  }
  switch (g.minFilter) {
    case -1: case 9987: s.min_filter = Filter::linear; s.mip_filter = MipFilter::linear; break;  // LINEAR_MIPMAP_LINEAR
    case 9728: s.min_filter = Filter::nearest; s.mip_filter = MipFilter::none; break;
    case 9729: s.min_filter = Filter::linear; s.mip_filter = MipFilter::none; break;
    case 9984: s.min_filter = Filter::nearest; s.mip_filter = MipFilter::nearest; break;
    case 9985: s.min_filter = Filter::linear; s.mip_filter = MipFilter::nearest; break;
    case 9986: s.min_filter = Filter::nearest; s.mip_filter = MipFilter::linear; break;
    default: cx.fail("minFilter " + std::to_string(g.minFilter) + " is not a filter", sw);
  }
  return s;
}

double number(const tinygltf::Value& v, double fallback) { return v.IsNumber() ? v.GetNumberAsDouble() : fallback; }

// Materials: the base colour factor and texture of each (the rest of PBR is not drawn by
// the filters); the images of the base colour textures decoded, each once.
void load_materials(const Ctx& cx, GltfScene& scene, std::vector<Ctx::UvTransform>& transforms) {
  const tinygltf::Model& m = *cx.model;
  std::vector<int> texture_of(m.textures.size(), -1);  // glTF texture -> scene texture
  transforms.assign(m.materials.size(), Ctx::UvTransform{});
  for (size_t i = 0; i < m.materials.size(); ++i) {
    const tinygltf::Material& g = m.materials[i];
    const std::string where = "/materials/" + std::to_string(i) + "/pbrMetallicRoughness";
    GltfMaterial mat;
    mat.name = g.name;
    const std::vector<double>& f = g.pbrMetallicRoughness.baseColorFactor;
    if (f.size() != 4) cx.fail("baseColorFactor needs 4 numbers", where);
    for (int c = 0; c < 4; ++c) {
      if (!(f[static_cast<size_t>(c)] >= 0.0 && f[static_cast<size_t>(c)] <= 1.0)) cx.fail("baseColorFactor is not in [0, 1]", where);
      mat.base_color[c] = float(f[static_cast<size_t>(c)]);
    }
    const tinygltf::TextureInfo& ti = g.pbrMetallicRoughness.baseColorTexture;
    if (ti.index >= 0) {
      const std::string tw = where + "/baseColorTexture";
      if (static_cast<size_t>(ti.index) >= m.textures.size()) cx.fail("texture " + std::to_string(ti.index) + " does not exist", tw);
      if (ti.texCoord < 0 || ti.texCoord > 7) cx.fail("texCoord " + std::to_string(ti.texCoord) + " is out of range", tw);
      mat.texcoord = ti.texCoord;
      if (auto x = ti.extensions.find("KHR_texture_transform"); x != ti.extensions.end()) {
        Ctx::UvTransform& t = transforms[i];
        const tinygltf::Value& v = x->second;
        t.any = true;
        if (v.Has("offset") && v.Get("offset").IsArray() && v.Get("offset").ArrayLen() == 2) {
          t.offset = glm::dvec2(number(v.Get("offset").Get(0), 0.0), number(v.Get("offset").Get(1), 0.0));
        }
        if (v.Has("scale") && v.Get("scale").IsArray() && v.Get("scale").ArrayLen() == 2) {
          t.scale = glm::dvec2(number(v.Get("scale").Get(0), 1.0), number(v.Get("scale").Get(1), 1.0));
        }
        if (v.Has("rotation")) t.rotation = number(v.Get("rotation"), 0.0);
        if (v.Has("texCoord")) {
          const double tc = number(v.Get("texCoord"), -1.0);
          if (!(tc >= 0.0 && tc <= 7.0)) cx.fail("KHR_texture_transform texCoord is out of range", tw);
          mat.texcoord = int(tc);
        }
        if (!std::isfinite(t.offset.x + t.offset.y + t.scale.x + t.scale.y + t.rotation)) {
          cx.fail("KHR_texture_transform is not finite", tw);
        }
      }
      int& st = texture_of[static_cast<size_t>(ti.index)];
      if (st < 0) {
        const tinygltf::Texture& tex = m.textures[static_cast<size_t>(ti.index)];
        const std::string xw = "/textures/" + std::to_string(ti.index);
        if (tex.source < 0 || static_cast<size_t>(tex.source) >= m.images.size()) {
          cx.fail("image " + std::to_string(tex.source) + " does not exist", xw + "/source");
        }
        const tinygltf::Image& img = m.images[static_cast<size_t>(tex.source)];
        GltfTexture out;
        out.name = !img.name.empty() ? img.name : !img.uri.empty() && img.uri.rfind("data:", 0) != 0 ? img.uri
                                                                                                       : "image " + std::to_string(tex.source);
        const std::string what = cx.file + ": " + out.name + " (/images/" + std::to_string(tex.source) + ")";
        if (img.image.empty()) cx.fail("image " + std::to_string(tex.source) + " has no data", "/images/" + std::to_string(tex.source));
        out.image = std::make_shared<const MipTexture>(decode_texture(img.image.data(), img.image.size(), what, cx.limits->max_image_pixels));
        out.sampler = sampler_state(cx, tex.sampler, xw + "/sampler");
        st = static_cast<int>(scene.textures.size());
        scene.textures.push_back(std::move(out));
      }
      mat.texture = st;
    }
    scene.materials.push_back(std::move(mat));
  }
}

// glTF cameras (§5.12): the numbers checked as the spec bounds them.
GltfCamera camera_of(const Ctx& cx, int index, int node, const glm::dmat4& world) {
  const tinygltf::Model& m = *cx.model;
  const std::string where = "/cameras/" + std::to_string(index);
  if (index < 0 || static_cast<size_t>(index) >= m.cameras.size()) {
    cx.fail("camera " + std::to_string(index) + " does not exist", "/nodes/" + std::to_string(node) + "/camera");
  }
  const tinygltf::Camera& g = m.cameras[static_cast<size_t>(index)];
  GltfCamera c;
  c.name = g.name.empty() ? "camera " + std::to_string(index) : g.name;
  c.node = node;
  c.world = world;
  if (g.type == "perspective") {
    c.yfov = g.perspective.yfov;
    c.aspect = g.perspective.aspectRatio;
    c.znear = g.perspective.znear;
    c.zfar = g.perspective.zfar;
    if (!(c.yfov > 0.0 && c.yfov < 3.14159)) cx.fail("yfov " + std::to_string(c.yfov) + " is outside (0, pi)", where + "/perspective");
    if (!(c.znear > 0.0) || !std::isfinite(c.znear)) cx.fail("znear must be positive", where + "/perspective");
    if (c.zfar != 0.0 && !(c.zfar > c.znear && std::isfinite(c.zfar))) cx.fail("zfar must be greater than znear", where + "/perspective");
    if (!(c.aspect >= 0.0) || !std::isfinite(c.aspect)) cx.fail("aspectRatio must be positive", where + "/perspective");
  } else if (g.type == "orthographic") {
    c.orthographic = true;
    c.xmag = g.orthographic.xmag;
    c.ymag = g.orthographic.ymag;
    c.znear = g.orthographic.znear;
    c.zfar = g.orthographic.zfar;
    if (!(std::abs(c.xmag) > 0.0 && std::abs(c.ymag) > 0.0) || !std::isfinite(c.xmag + c.ymag)) {
      cx.fail("xmag and ymag must be non-zero", where + "/orthographic");
    }
    if (!(c.znear >= 0.0) || !(c.zfar > c.znear) || !std::isfinite(c.zfar)) cx.fail("need 0 <= znear < zfar", where + "/orthographic");
  } else {
    cx.fail("camera type '" + g.type + "' is neither perspective nor orthographic", where + "/type");
  }
  return c;
}

}  // namespace

GltfScene load_gltf(const std::string& path, const GltfLimits& limits, const GltfOptions& options) {
  std::error_code ec;
  const fs::path file = fs::weakly_canonical(path, ec);
  if (ec || !fs::is_regular_file(file, ec)) throw Error(path + ": cannot open the file");
  const uint64_t size = fs::file_size(file, ec);
  if (ec) throw Error(path + ": cannot read the file size");
  if (size > limits.max_file_bytes) {
    throw Error(path + ": file is " + std::to_string(size) + " bytes, over the limit of " + std::to_string(limits.max_file_bytes));
  }
  std::ifstream in(file, std::ios::binary);
  std::vector<unsigned char> bytes(size);
  if (size && !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size))) {
    throw Error(path + ": cannot read the file");
  }
  return load_gltf_bytes(bytes, path, file.parent_path().string(), limits, options);
}

GltfScene load_gltf_bytes(const std::vector<unsigned char>& bytes, const std::string& path, const std::string& folder,
                          const GltfLimits& limits, const GltfOptions& options) {
  const uint64_t size = bytes.size();
  if (size > limits.max_file_bytes) {
    throw Error(path + ": file is " + std::to_string(size) + " bytes, over the limit of " + std::to_string(limits.max_file_bytes));
  }
  FsGuard guard;
  std::error_code ec;
  guard.root = folder.empty() ? fs::path() : fs::weakly_canonical(folder, ec);
  guard.max_bytes = limits.max_file_bytes;
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks(tinygltf::FsCallbacks{guard_exists, guard_expand, guard_read, guard_write, &guard});
  loader.SetImageLoader(keep_image, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool glb = size >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  check_required_extensions(path, bytes, glb);
  const std::string base = guard.root.string();
  const bool ok = glb ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), static_cast<unsigned>(size), base)
                      : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                                   static_cast<unsigned>(size), base);
  if (!guard.error.empty()) throw Error(path + ": " + guard.error);
  if (!ok) {
    throw Error(path + ": " + one_line(err.empty() ? std::string("not a valid glTF file") : err));
  }
  Ctx cx{path, &model, &limits};
  GltfScene scene;
  // Every image must have resolved to data (tinygltf skips a missing file silently).
  for (size_t i = 0; i < model.images.size(); ++i) {
    const tinygltf::Image& img = model.images[i];
    if (img.image.empty() && img.bufferView < 0) {
      cx.fail("image " + (img.uri.rfind("data:", 0) == 0 ? std::string("data: URI") : "'" + img.uri + "'") + " was not found or is empty",
              "/images/" + std::to_string(i) + "/uri");
    }
  }
  std::vector<Ctx::UvTransform> uv_transforms;
  load_materials(cx, scene, uv_transforms);
  cx.materials = &scene.materials;
  cx.uv_transforms = &uv_transforms;
  if (!warn.empty()) scene.warnings.push_back(one_line(warn));
  // glTF 2.x only (glTF 2.0 §5.2: the major version must be 2).
  const std::string& ver = model.asset.version;
  if (ver.size() < 3 || ver.compare(0, 2, "2.") != 0 ||
      ver.find_first_not_of("0123456789", 2) != std::string::npos) {
    cx.fail("asset version '" + ver + "' is not glTF 2.x", "/asset/version");
  }
  // Everything the file declares is checked, drawn or not: a broken file is refused
  // even where the broken part is unused.
  for (size_t v = 0; v < model.bufferViews.size(); ++v) {
    uint64_t stride = 0;
    view_span(cx, static_cast<int>(v), 0, 0, 1, 0, "/bufferViews/" + std::to_string(v), stride);
  }
  for (size_t a = 0; a < model.accessors.size(); ++a) {
    const tinygltf::Accessor& acc = model.accessors[a];
    const int want = components(acc.type) == 0 ? -1 : acc.type;
    if (want < 0) cx.fail("unknown accessor type", "/accessors/" + std::to_string(a));
    read_accessor(cx, static_cast<int>(a), want,
                  {TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_SHORT,
                   TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                   TINYGLTF_COMPONENT_TYPE_FLOAT},
                  "/accessors/" + std::to_string(a));
  }
  if (model.defaultScene >= 0 && static_cast<size_t>(model.defaultScene) >= model.scenes.size()) {
    cx.fail("default scene " + std::to_string(model.defaultScene) + " does not exist", "/scene");
  }
  {
    // Every primitive of every mesh, instanced or not, must be drawable.
    GltfScene probe;
    std::set<std::string> quiet;
    for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
      for (size_t pi = 0; pi < model.meshes[mi].primitives.size(); ++pi) {
        add_primitive(cx, probe, static_cast<int>(mi), static_cast<int>(pi), -1, glm::dmat4(1.0), quiet);
        probe.primitives.clear();
      }
    }
  }
  // Extensions: required ones we do not implement are errors.
  const std::set<std::string>& supported = supported_extensions();
  for (size_t i = 0; i < model.extensionsRequired.size(); ++i) {
    const std::string& x = model.extensionsRequired[i];
    if (!supported.count(x)) cx.fail("required extension " + x + " is not supported", "/extensionsRequired/" + std::to_string(i));
  }
  // Used (not required) extensions we do not implement: drawn without them, said once each.
  for (const std::string& x : model.extensionsUsed) {
    if (supported.count(x)) continue;
    const bool instancing = x == "EXT_mesh_gpu_instancing";
    scene.warnings.push_back("extension " + x + " is ignored" +
                             (instancing ? " (each node's mesh is drawn once, not per instance)" : ""));
  }
  if (!model.skins.empty()) scene.warnings.push_back("skins are ignored (the bind pose is drawn)");
  if (!model.animations.empty()) scene.warnings.push_back("animations are ignored");

  // The node forest: every node has at most one parent, and no cycles.
  const size_t nn = model.nodes.size();
  std::vector<int> parent(nn, -1);
  for (size_t i = 0; i < nn; ++i) {
    for (int c : model.nodes[i].children) {
      const std::string where = "/nodes/" + std::to_string(i) + "/children";
      if (c < 0 || static_cast<size_t>(c) >= nn) cx.fail("child node " + std::to_string(c) + " does not exist", where);
      if (parent[static_cast<size_t>(c)] >= 0 || static_cast<size_t>(c) == i) {
        cx.fail("node " + std::to_string(c) + " has more than one parent or is its own child", where);
      }
      parent[static_cast<size_t>(c)] = static_cast<int>(i);
    }
  }
  std::vector<int> roots;
  for (const tinygltf::Scene& s : model.scenes) scene.scene_names.push_back(s.name);
  if (!options.scene.empty() && model.scenes.empty()) throw Error(path + ": --scene '" + options.scene + "': the file has no scenes");
  if (!model.scenes.empty()) {
    int si = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (!options.scene.empty()) {
      si = -1;
      if (options.scene.find_first_not_of("0123456789") == std::string::npos && options.scene.size() < 9) {
        si = std::stoi(options.scene);
        if (static_cast<size_t>(si) >= model.scenes.size()) si = -1;
      } else {
        for (size_t i = 0; i < model.scenes.size() && si < 0; ++i) if (model.scenes[i].name == options.scene) si = static_cast<int>(i);
      }
      if (si < 0) {
        std::string known;
        for (size_t i = 0; i < model.scenes.size(); ++i) {
          known += (i ? ", " : "") + std::to_string(i) + (model.scenes[i].name.empty() ? "" : " '" + model.scenes[i].name + "'");
        }
        throw Error(path + ": no scene '" + options.scene + "' (scenes: " + known + ")");
      }
    }
    if (static_cast<size_t>(si) >= model.scenes.size()) cx.fail("default scene " + std::to_string(si) + " does not exist", "/scene");
    scene.scene_index = si;
    roots = model.scenes[static_cast<size_t>(si)].nodes;
    for (int r : roots) {
      if (r < 0 || static_cast<size_t>(r) >= nn) cx.fail("root node " + std::to_string(r) + " does not exist", "/scenes/" + std::to_string(si));
    }
  } else {
    for (size_t i = 0; i < nn; ++i) if (parent[i] < 0) roots.push_back(static_cast<int>(i));
  }
  std::set<std::string> warned;
  std::vector<uint8_t> visited(nn, 0);
  struct Item {
    int node, depth;
    glm::dmat4 world;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, 0, glm::dmat4(1.0)});
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    const size_t ni = static_cast<size_t>(item.node);
    // A cycle with no parent conflict can only be reached from itself: visited twice.
    if (visited[ni]) cx.fail("node " + std::to_string(ni) + " is reached twice (a cycle)", "/nodes/" + std::to_string(ni));
    visited[ni] = 1;
    if (item.depth > limits.max_node_depth) cx.fail("node hierarchy is deeper than " + std::to_string(limits.max_node_depth), "/nodes/" + std::to_string(ni));
    const tinygltf::Node& n = model.nodes[ni];
    const glm::dmat4 world = item.world * local_matrix(cx, n, item.node);
    if (n.camera >= 0 || n.camera < -1) scene.cameras.push_back(camera_of(cx, n.camera, item.node, world));
    if (n.mesh >= 0) {
      if (static_cast<size_t>(n.mesh) >= model.meshes.size()) cx.fail("mesh " + std::to_string(n.mesh) + " does not exist", "/nodes/" + std::to_string(ni));
      for (size_t p = 0; p < model.meshes[static_cast<size_t>(n.mesh)].primitives.size(); ++p) {
        add_primitive(cx, scene, n.mesh, static_cast<int>(p), item.node, world, warned);
      }
    }
    for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.push_back({*c, item.depth + 1, world});
  }
  bool first = true;
  for (const ScenePrimitive& p : scene.primitives) {
    for (const glm::vec3& v : p.mesh.positions) {
      scene.bounds_min = first ? v : glm::min(scene.bounds_min, v);
      scene.bounds_max = first ? v : glm::max(scene.bounds_max, v);
      first = false;
    }
  }
  return scene;
}

}  // namespace xh
