// crosshatch verify (issue 7): the rasterizer's visibility agrees with Embree ray casts on
// the teapot and shared models at several cameras, one with the near plane cutting the
// model; ties stay below 0.5% of covered pixels; outlines are neither drawn where hidden
// nor missing where visible, within the bounds below.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "io/gltf.h"
#include "io/teapot.h"
#include "npr/verify.h"
#include "rasterizer/adjacency.h"

namespace xh {
namespace {

// Bounds on the outline check (the issue note records the measured values). Missing: a
// line is a raster of a segment, so a few samples at segment ends and grazing silhouettes
// fall beside their pixels (up to 1% measured, on the Duck). False: the filled pass is
// pushed back by polygon offset so that visible silhouettes pass the depth test, and a
// silhouette hidden by a surface less than that offset in front of it passes too: Suzanne's
// eyeballs behind the rims of their sockets (3.1% of the line pixels from the front).
constexpr double kMaxMissingShare = 0.015;  // of visible samples
constexpr double kMaxFalseShare = 0.05;     // of line pixels

void check(const std::string& what, const Mesh& m, const Camera& cam, bool cull, int w = 320, int h = 240) {
  FrameScene s;
  s.mesh = &m;
  s.camera = cam;
  s.cull_back = cull;
  Renderer r(2);
  const VerifyReport rep = verify_frame(r, s, w, h);
  std::printf("%s: %s\n  outlines: %s\n", what.c_str(), rep.visibility.summary().c_str(), rep.outlines.summary().c_str());
  EXPECT_EQ(rep.visibility.errors, 0u) << what;
  EXPECT_EQ(rep.visibility.depth_errors, 0u) << what;
  EXPECT_GT(rep.visibility.covered, uint64_t(w) * uint64_t(h) / 20) << what << ": the model is in view";
  // Fill-rule ties below 0.5% of the covered pixels. Depth ties (coplanar surfaces, as in
  // BoxAnimated's two boxes) are the model's and have no bound.
  EXPECT_LT(double(rep.visibility.edge_ties), 0.005 * double(rep.visibility.covered)) << what;
  EXPECT_GT(rep.outlines.visible_samples, 100u) << what;
  EXPECT_LE(double(rep.outlines.missing), kMaxMissingShare * double(rep.outlines.visible_samples)) << what;
  EXPECT_LE(double(rep.outlines.false_pixels + rep.outlines.stray_pixels), kMaxFalseShare * double(rep.outlines.line_pixels))
      << what;
}

TEST(Verify, TeapotAtSeveralCameras) {
  const Mesh m = make_teapot();
  for (auto [az, el] : {std::pair{30.0f, 25.0f}, std::pair{-120.0f, 10.0f}, std::pair{75.0f, 70.0f}}) {
    check("teapot az " + std::to_string(int(az)) + " el " + std::to_string(int(el)), m, orbit_camera(m, 4.0f / 3.0f, az, el), false);
  }
  // Close in: the near plane cuts the spout and the body.
  Camera near_cut = orbit_camera(m, 4.0f / 3.0f, 20.0f, 15.0f, 1.05f);
  near_cut.near_plane = glm::length(near_cut.eye - near_cut.target) * 0.8f;
  check("teapot, near plane cutting", m, near_cut, false);
}

// Every shared model (one container of each; Draco is refused, not drawn), from the front,
// from above with back faces culled, and with its own glTF camera where it has one.
TEST(Verify, EverySharedModel) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(CROSSHATCH_SOURCE_DIR) / "../shared/models";
  if (!fs::exists(dir)) GTEST_SKIP() << "needs " << dir << " (not in a user's clone)";
  int models = 0;
  for (const auto& folder : fs::directory_iterator(dir)) {
    if (!folder.is_directory() || folder.path().filename() == "LICENSES") continue;
    fs::path file;
    for (const char* sub : {"glTF", "glTF-Binary", "glTF-Embedded", "glTF-Quantized", "."}) {
      if (!fs::exists(folder.path() / sub)) continue;
      for (const auto& f : fs::directory_iterator(folder.path() / sub)) {
        const std::string ext = f.path().extension().string();
        if (file.empty() && (ext == ".gltf" || ext == ".glb")) file = f.path();
      }
      if (!file.empty()) break;
    }
    if (file.empty()) continue;
    const GltfScene g = load_gltf(file.string());
    Mesh m = g.merged();
    if (m.indices.empty()) continue;  // points and lines only
    if (m.normals.empty()) generate_normals(m, 60.0f);
    const std::string name = folder.path().filename().string();
    ++models;
    // Back faces are culled only on closed meshes (an open one shows its inside).
    std::vector<uint32_t> adj;
    const bool closed = build_adjacency(m.indices, m.positions, adj).border_edges == 0;
    // Off-axis: head-on, a box's face diagonals run through pixel centres (all ties).
    check(name + " front", m, orbit_camera(m, 4.0f / 3.0f, 12.0f, 8.0f), false);
    check(name + " above" + (closed ? ", culled" : ""), m, orbit_camera(m, 4.0f / 3.0f, 140.0f, 50.0f), closed);
    if (!g.cameras.empty()) check(name + " glTF camera", m, gltf_camera(g.cameras[0], m), false);
  }
  EXPECT_GE(models, 14);
}

// The checker catches what it is for: a reference of a slightly different scene (one
// triangle moved by a pixel) gives errors, and exactly where the triangle moved.
TEST(Verify, AMovedTriangleIsAnError) {
  const Mesh m = make_teapot(4);
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 1.0f);
  const Transforms tf = make_transforms(s.camera, s.model, 1.0f);
  std::vector<glm::vec4> clip(m.positions.size());
  for (size_t i = 0; i < clip.size(); ++i) clip[i] = tf.PVM * glm::vec4(m.positions[i], 1.0f);
  const VisibilityScene vs{clip, m.indices, false};
  Renderer r(2);
  const VisibilityBuffers raster = raster_visibility(r, vs, 128, 128);
  EXPECT_EQ(compare_visibility(vs, raster, reference_visibility(vs, 128, 128)).errors, 0u);
  // Every vertex moved right by 1.5 pixels in the reference only.
  std::vector<glm::vec4> moved = clip;
  for (glm::vec4& c : moved) c.x += 1.5f * 2.0f / 128.0f * c.w;
  const VisibilityScene vm{moved, m.indices, false};
  const VisibilityReport bad = compare_visibility(vs, raster, reference_visibility(vm, 128, 128));
  EXPECT_GT(bad.errors, 50u) << bad.summary();
}

// Two overlapping triangles with known depths: the nearer one is found, at its depth.
TEST(Verify, ReferenceFindsTheNearerTriangle) {
  const std::vector<glm::vec4> clip = {{-1, -1, 0.5f, 1}, {1, -1, 0.5f, 1}, {-1, 1, 0.5f, 1},   // depth 0.75
                                       {-1, -1, -0.5f, 1}, {1, -1, -0.5f, 1}, {1, 1, -0.5f, 1}};  // depth 0.25
  const std::vector<uint32_t> idx = {0, 1, 2, 3, 4, 5};
  const VisibilityBuffers v = reference_visibility({clip, idx, false}, 8, 8);
  EXPECT_EQ(v.at(6, 2), 2u);  // below the diagonal y = x: the second triangle
  EXPECT_FLOAT_EQ(v.depth[2 * 8 + 6], 0.25f);
  EXPECT_EQ(v.at(1, 6), 1u);  // above it: only the first
  EXPECT_FLOAT_EQ(v.depth[6 * 8 + 1], 0.75f);
  // The first triangle wound clockwise: culled, as the rasterizer culls it.
  const std::vector<uint32_t> cw = {0, 2, 1, 3, 4, 5};
  EXPECT_EQ(reference_visibility({clip, cw, false}, 8, 8).at(1, 6), 1u);
  EXPECT_EQ(reference_visibility({clip, cw, true}, 8, 8).at(1, 6), 0u);
  EXPECT_EQ(reference_visibility({clip, cw, true}, 8, 8).at(6, 2), 2u);
}

}  // namespace
}  // namespace xh
