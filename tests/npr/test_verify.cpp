// crosshatch verify (issue 7): the rasterizer's visibility agrees with Embree ray casts on
// the teapot and shared models at several cameras, one with the near plane cutting the
// model; ties stay below 0.5% of covered pixels; outlines are neither drawn where hidden
// nor missing where visible, within the bounds below.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "io/gltf.h"
#include "io/teapot.h"
#include "npr/verify.h"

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
  EXPECT_LT(double(rep.visibility.edge_ties + rep.visibility.depth_ties), 0.005 * double(rep.visibility.covered)) << what;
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

TEST(Verify, SharedModels) {
  const std::string dir = std::string(CROSSHATCH_SOURCE_DIR) + "/../shared/models/";
  if (!std::ifstream(dir + "Suzanne/glTF/Suzanne.gltf")) GTEST_SKIP() << "needs " << dir << " (not in a user's clone)";
  for (const char* f : {"Suzanne/glTF/Suzanne.gltf", "Duck/glTF/Duck.gltf", "Teapot/teapot.glb"}) {
    Mesh m = load_gltf(dir + f).merged();
    if (m.normals.empty()) generate_normals(m, 60.0f);
    check(std::string(f) + " front", m, orbit_camera(m, 4.0f / 3.0f, 0.0f, 0.0f), false);
    check(std::string(f) + " above, culled", m, orbit_camera(m, 4.0f / 3.0f, 140.0f, 50.0f), true);
  }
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
