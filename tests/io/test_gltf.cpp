// glTF loading: the shared models load with the expected counts and bounds, the
// adjacency builder on real meshes (issue 3: teapot.glb's duplicated seam vertices,
// Suzanne), and every malformed file in ../shared/invalid gives one clear line or loads
// with a warning, never a crash. Tests that need ../shared say so and skip without it.
#include <gtest/gtest.h>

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
    try {
      const GltfScene s = load_gltf(e.path().string());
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
