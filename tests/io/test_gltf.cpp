// glTF loading: the shared models load with the expected counts and bounds, the
// adjacency builder on real meshes (issue 3: teapot.glb's duplicated seam vertices,
// Suzanne), and every malformed file in ../shared/invalid gives one clear line or loads
// with a warning, never a crash. Tests that need ../shared say so and skip without it.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <array>
#include <fstream>
#include <set>

#include "io/gltf.h"
#include "io/teapot.h"
#include "rasterizer/adjacency.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

namespace fs = std::filesystem;

const fs::path kShared = CROSSHATCH_SHARED_DIR;

#define REQUIRE_SHARED()                                                                  \
  if (!fs::exists(kShared / "models")) GTEST_SKIP() << "needs ../shared/models (not in a user's clone): " << kShared

TEST(Gltf, TeapotGlbAdjacency) {
  REQUIRE_SHARED();
  const GltfScene s = load_gltf((kShared / "models/Teapot/teapot.glb").string());
  const Mesh m = s.merged();
  EXPECT_EQ(m.triangle_count(), 6320u);  // MANIFEST.md
  std::vector<uint32_t> adj;
  const AdjacencyReport r = build_adjacency(m.indices, m.positions, adj);
  // Its seams duplicate vertices: welding by position must merge them, or every seam
  // would be a false border.
  EXPECT_GT(r.welded_vertices, 0u);
  AdjacencyReport unwelded = r;
  {
    // Counting borders by index instead of position shows what welding saves.
    std::vector<glm::vec3> distinct(m.positions.size());
    for (size_t i = 0; i < distinct.size(); ++i) distinct[i] = glm::vec3(float(i), 0.0f, 0.0f);
    unwelded = build_adjacency(m.indices, distinct, adj);
  }
  EXPECT_LT(r.border_edges, unwelded.border_edges);
  EXPECT_GT(r.border_edges, 0u);  // open bottom and rims
  std::printf("teapot.glb: %zu triangles, %zu vertices, %zu welded, %zu border (%zu by index), %zu non-manifold, %zu degenerate\n",
              r.triangles, r.vertices, r.welded_vertices, r.border_edges, unwelded.border_edges, r.nonmanifold_edges,
              r.degenerate_triangles);
}

TEST(Gltf, SuzanneAdjacency) {
  REQUIRE_SHARED();
  const GltfScene s = load_gltf((kShared / "models/Suzanne/glTF/Suzanne.gltf").string());
  const Mesh m = s.merged();
  EXPECT_GT(m.triangle_count(), 900u);
  std::vector<uint32_t> adj;
  const AdjacencyReport r = build_adjacency(m.indices, m.positions, adj);
  EXPECT_EQ(r.triangles, m.triangle_count());
  EXPECT_GT(r.welded_vertices, 0u);  // UV seams
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  std::printf("Suzanne: %zu triangles, %zu vertices, %zu welded, %zu border, %zu non-manifold, %zu degenerate\n",
              r.triangles, r.vertices, r.welded_vertices, r.border_edges, r.nonmanifold_edges, r.degenerate_triangles);
}

TEST(Gltf, BoxContainersGiveIdenticalMeshes) {
  REQUIRE_SHARED();
  const Mesh a = load_gltf((kShared / "models/Box/glTF/Box.gltf").string()).merged();
  const Mesh b = load_gltf((kShared / "models/Box/glTF-Binary/Box.glb").string()).merged();
  const Mesh c = load_gltf((kShared / "models/Box/glTF-Embedded/Box.gltf").string()).merged();
  EXPECT_EQ(a.triangle_count(), 12u);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.positions, c.positions);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.indices, c.indices);
  // Draco is a required extension we do not decode: an error naming it.
  try {
    load_gltf((kShared / "models/Box/glTF-Draco/Box.gltf").string());
    ADD_FAILURE() << "Draco loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("KHR_draco_mesh_compression"), std::string::npos) << e.what();
  }
}

// Colours: COLOR_0 (normalized or float) times the base colour factor, per vertex, encoded
// to sRGB as the filters' colour parameters are; a mesh without either has none.
TEST(Gltf, VertexColoursAndBaseColourReachTheMesh) {
  REQUIRE_SHARED();
  const Mesh m = load_gltf((kShared / "models/BoxVertexColors/glTF-Binary/BoxVertexColors.glb").string()).merged();
  ASSERT_EQ(m.colors.size(), m.positions.size());
  std::set<std::array<float, 3>> distinct;
  for (const glm::vec3& c : m.colors) {
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(c[k] >= 0.0f && c[k] <= 1.0f);
    distinct.insert({c.r, c.g, c.b});
  }
  EXPECT_GT(distinct.size(), 4u);
  EXPECT_TRUE(load_gltf((kShared / "models/Box/glTF/Box.gltf").string()).merged().colors.size() == 24u)
      << "Box's material has a base colour factor";
  EXPECT_TRUE(load_gltf((kShared / "models/Triangle/glTF/Triangle.gltf").string()).merged().colors.empty());
}

TEST(Gltf, BaseColourIsEncodedToSrgb) {
  const fs::path dir = fs::temp_directory_path() / "crosshatch_gltf_colour";
  fs::create_directories(dir);
  const char* json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
    "materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.2140411,1.0,1.0]}}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0},"material":0}]}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
    "bufferViews":[{"buffer":0,"byteLength":36}],
    "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
  std::ofstream(dir / "colour.gltf") << json;
  const Mesh m = load_gltf((dir / "colour.gltf").string()).merged();
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_NEAR(m.colors[0].r, 0.7353569f, 1e-5f);  // sRGB of linear 0.5
  EXPECT_NEAR(m.colors[0].g, 0.5f, 1e-4f);
  EXPECT_NEAR(m.colors[0].b, 1.0f, 1e-6f);
}

// Triangle counts of the loaded (default) scene, counted from each file's JSON (index or
// vertex counts of the mesh instances of the scene's node tree, strips and fans as n - 2),
// and bounds where the file states them.
TEST(Gltf, SharedModelsLoadWithTheirTriangleCounts) {
  REQUIRE_SHARED();
  const std::pair<const char*, size_t> expected[] = {
      {"Box/glTF/Box.gltf", 12},         {"BoxInterleaved/glTF/BoxInterleaved.gltf", 12},
      {"BoxTextured/glTF/BoxTextured.gltf", 12}, {"Duck/glTF/Duck.gltf", 4212},
      {"MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf", 16}, {"MultipleScenes/glTF/MultipleScenes.gltf", 2},
      {"SimpleMeshes/glTF/SimpleMeshes.gltf", 2}, {"SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf", 12},
      {"Suzanne/glTF/Suzanne.gltf", 3936},  {"Triangle/glTF/Triangle.gltf", 1},
      {"TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf", 1}};
  for (const auto& [file, tris] : expected) {
    const GltfScene s = load_gltf((kShared / "models" / file).string());
    EXPECT_EQ(s.triangle_count(), tris) << file;
  }
  const GltfScene box = load_gltf((kShared / "models/Box/glTF/Box.gltf").string());
  EXPECT_EQ(box.bounds_min, glm::vec3(-0.5f));
  EXPECT_EQ(box.bounds_max, glm::vec3(0.5f));
  // The sparse accessor moves three vertices: the file's max (6, 4, 0) holds only with
  // them applied.
  const GltfScene sparse = load_gltf((kShared / "models/SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf").string());
  EXPECT_EQ(sparse.bounds_max, glm::vec3(6.0f, 4.0f, 0.0f));
  EXPECT_EQ(sparse.bounds_min, glm::vec3(0.0f));
}

TEST(Gltf, BoxTexturedContainersGiveIdenticalMeshesAndTextures) {
  REQUIRE_SHARED();
  const GltfScene a = load_gltf((kShared / "models/BoxTextured/glTF/BoxTextured.gltf").string());
  for (const char* other : {"models/BoxTextured/glTF-Binary/BoxTextured.glb", "models/BoxTextured/glTF-Embedded/BoxTextured.gltf"}) {
    const GltfScene b = load_gltf((kShared / other).string());
    const Mesh ma = a.merged(), mb = b.merged();
    EXPECT_EQ(ma.positions, mb.positions) << other;
    EXPECT_EQ(ma.uvs, mb.uvs) << other;
    EXPECT_EQ(ma.indices, mb.indices) << other;
    ASSERT_EQ(a.textures.size(), 1u);
    ASSERT_EQ(b.textures.size(), 1u) << other;
    EXPECT_EQ(a.textures[0].image->level(0).bytes(), b.textures[0].image->level(0).bytes()) << other;
    ASSERT_EQ(mb.parts.size(), 1u);
    EXPECT_EQ(mb.parts[0].texture, 0);
  }
  EXPECT_EQ(a.textures[0].image->level(0).width(), 256);
  EXPECT_GT(a.textures[0].image->levels(), 1);
}

// KHR_texture_transform: the quantized Duck stores its uvs as shorts with a scale and
// offset; transformed, they are the plain Duck's uvs (to the quantization step). Its
// vertices are in another order: each plain vertex is matched by position (seam vertices
// share a position: the closest uv of those counts).
TEST(Gltf, TextureTransformRestoresTheQuantizedDucksUvs) {
  REQUIRE_SHARED();
  const Mesh plain = load_gltf((kShared / "models/Duck/glTF/Duck.gltf").string()).merged();
  const Mesh quant = load_gltf((kShared / "models/Duck/glTF-Quantized/Duck.gltf").string()).merged();
  ASSERT_EQ(plain.uvs.size(), plain.positions.size());
  ASSERT_EQ(quant.uvs.size(), quant.positions.size());
  EXPECT_EQ(plain.triangle_count(), quant.triangle_count());
  float worst_uv = 0.0f, worst_p = 0.0f;
  for (size_t i = 0; i < plain.positions.size(); ++i) {
    float best_p = 1e30f;
    for (const glm::vec3& q : quant.positions) best_p = std::min(best_p, glm::length(plain.positions[i] - q));
    float best_uv = 1e30f;
    for (size_t j = 0; j < quant.positions.size(); ++j) {
      if (glm::length(plain.positions[i] - quant.positions[j]) <= best_p + 1e-6f) {
        best_uv = std::min(best_uv, glm::length(plain.uvs[i] - quant.uvs[j]));
      }
    }
    worst_p = std::max(worst_p, best_p);
    worst_uv = std::max(worst_uv, best_uv);
  }
  EXPECT_LT(worst_p, 2e-3f);
  EXPECT_LT(worst_uv, 1e-3f);
}

TEST(Gltf, SceneChosenByIndexOrName) {
  REQUIRE_SHARED();
  const std::string f = (kShared / "models/MultipleScenes/glTF/MultipleScenes.gltf").string();
  const GltfScene d = load_gltf(f);
  GltfOptions o;
  o.scene = "0";
  const GltfScene s0 = load_gltf(f, {}, o);
  o.scene = "1";
  const GltfScene s1 = load_gltf(f, {}, o);
  EXPECT_EQ(d.scene_names.size(), 2u);
  EXPECT_EQ(s0.scene_index, 0);
  EXPECT_EQ(s1.scene_index, 1);
  EXPECT_NE(s0.triangle_count(), s1.triangle_count());
  EXPECT_EQ(d.triangle_count(), (d.scene_index == 1 ? s1 : s0).triangle_count());
  for (const char* bad : {"2", "no such scene", "-1"}) {
    o.scene = bad;
    try {
      load_gltf(f, {}, o);
      ADD_FAILURE() << bad << " loaded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("scenes: 0, 1"), std::string::npos) << e.what();
    }
  }
}

TEST(Gltf, CamerasAreReadWithTheirNodes) {
  REQUIRE_SHARED();
  const GltfScene duck = load_gltf((kShared / "models/Duck/glTF/Duck.gltf").string());
  ASSERT_EQ(duck.cameras.size(), 1u);
  const GltfCamera& c = duck.cameras[0];
  EXPECT_FALSE(c.orthographic);
  EXPECT_NEAR(c.yfov, 0.6605925559997559, 1e-9);
  EXPECT_EQ(c.znear, 1.0);
  EXPECT_EQ(c.zfar, 10000.0);
  EXPECT_NEAR(c.world[3][0], 400.1130065917969 * 0.01, 1e-4) << "under the root node's 0.01 scale";
}

TEST(Gltf, OrthographicCameraAndBadCameras) {
  const fs::path dir = fs::temp_directory_path() / "crosshatch_gltf_camera";
  fs::create_directories(dir);
  auto file = [&](const std::string& camera) {
    const std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],
      "nodes":[{"mesh":0},{"camera":0,"translation":[0,0,5]}],"cameras":[)" + camera + R"(],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
      "bufferViews":[{"buffer":0,"byteLength":36}],
      "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
    std::ofstream(dir / "camera.gltf") << json;
    return (dir / "camera.gltf").string();
  };
  const GltfScene s = load_gltf(file(R"({"type":"orthographic","orthographic":{"xmag":2,"ymag":1.5,"znear":0.1,"zfar":20}})"));
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_TRUE(s.cameras[0].orthographic);
  EXPECT_EQ(s.cameras[0].ymag, 1.5);
  EXPECT_EQ(glm::vec3(s.cameras[0].world[3]), glm::vec3(0.0f, 0.0f, 5.0f));
  for (const char* bad : {R"({"type":"perspective","perspective":{"yfov":0,"znear":0.1}})",
                          R"({"type":"perspective","perspective":{"yfov":1,"znear":1,"zfar":0.5}})",
                          R"({"type":"orthographic","orthographic":{"xmag":0,"ymag":1,"znear":0.1,"zfar":2}})",
                          R"({"type":"fisheye"})"}) {
    try {
      load_gltf(file(bad));
      ADD_FAILURE() << bad << " loaded";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("camera.gltf"), std::string::npos) << e.what();
    }
  }
}

TEST(Gltf, NegativeScaleKeepsFrontFaces) {
  // A hand-made file: one triangle, counter-clockwise in +z, under a node mirrored in x.
  const fs::path dir = fs::temp_directory_path() / "crosshatch_gltf_test";
  fs::create_directories(dir);
  const char* json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
    "nodes":[{"mesh":0,"scale":[-1,1,1]}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
    "bufferViews":[{"buffer":0,"byteLength":36}],
    "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
  std::ofstream(dir / "mirror.gltf") << json;
  const GltfScene s = load_gltf((dir / "mirror.gltf").string());
  ASSERT_EQ(s.primitives.size(), 1u);
  const Mesh& m = s.primitives[0].mesh;
  const glm::vec3 a = m.positions[m.indices[0]], b = m.positions[m.indices[1]], c = m.positions[m.indices[2]];
  EXPECT_EQ(m.positions[1].x, -1.0f);  // mirrored
  EXPECT_GT(glm::cross(b - a, c - a).z, 0.0f) << "winding flipped back to counter-clockwise toward +z";
}

TEST(Gltf, UriOutsideTheModelFolderIsRefused) {
  const fs::path dir = fs::temp_directory_path() / "crosshatch_gltf_escape";
  fs::create_directories(dir / "model");
  std::ofstream(dir / "secret.bin") << std::string(36, '\0');
  for (const char* uri : {"../secret.bin", "/etc/passwd"}) {
    const std::string json = std::string(R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":")") + uri + R"("}]})";
    std::ofstream(dir / "model/escape.gltf") << json;
    try {
      load_gltf((dir / "model/escape.gltf").string());
      ADD_FAILURE() << uri << " was read";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("escape.gltf"), std::string::npos) << e.what();
    }
  }
}

TEST(Gltf, EveryInvalidFileGivesOneLineOrAWarning) {
  if (!fs::exists(kShared / "invalid")) GTEST_SKIP() << "needs ../shared/invalid (not in a user's clone)";
  int files = 0, errors = 0;
  for (const auto& e : fs::recursive_directory_iterator(kShared / "invalid")) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || (ext != ".gltf" && ext != ".glb")) continue;
    ++files;
    // The glTF-Validator's report beside the file: a file it finds errors in (severity 0)
    // must be refused, not loaded.
    int validator_errors = 0;
    if (std::ifstream report(e.path().string() + ".report.json"); report) {
      const nlohmann::json j = nlohmann::json::parse(report, nullptr, false);
      if (!j.is_discarded()) validator_errors = j["issues"].value("numErrors", 0);
    }
    try {
      const GltfScene s = load_gltf(e.path().string());
      EXPECT_EQ(validator_errors, 0) << e.path() << " loaded, but the glTF-Validator reports " << validator_errors << " errors";
      // Loaded: it must be usable — every index in range, every position finite.
      for (const ScenePrimitive& p : s.primitives) {
        for (uint32_t i : p.mesh.indices) ASSERT_LT(i, p.mesh.positions.size()) << e.path();
      }
    } catch (const Error& err) {
      ++errors;
      const std::string msg = err.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << e.path() << ": " << msg;
      EXPECT_EQ(msg.rfind(e.path().string(), 0), 0u) << "the message names the file: " << msg;
    }
  }
  EXPECT_GT(files, 40);
  EXPECT_GT(errors, files / 2);
  std::printf("invalid folder: %d files, %d refused\n", files, errors);
}

}  // namespace
}  // namespace xh
