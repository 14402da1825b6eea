// Hostile geometry (issue 11): each case renders every filter chain and checks the result
// is sane: no crash or hang, no error for geometry that is merely degenerate, the same
// bytes on 1 and 2 threads (and the scalar path), and nothing drawn from what cannot be
// drawn (NaN, w = 0, behind the eye).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "npr/frame.h"

namespace xh {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

std::vector<std::string> every_chain() {
  return {"diffuse", "toon", "rim", "gooch", "hatching", "diffuse+outlines", "diffuse+sobel", "gooch+sobel",
          "diffuse+pixelation", "toon+outlines+sobel"};
}

uint64_t hash(const Texture& t) {
  uint64_t h = 1469598103934665603ull;
  for (std::byte b : t.bytes()) h = (h ^ uint64_t(b)) * 1099511628211ull;
  return h;
}

// A unit quad at z = 0 seen from +z: the well-formed part most cases add their poison to.
Mesh quad() {
  Mesh m;
  m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.normals.assign(4, glm::vec3(0, 0, 1));
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

Camera front() {
  Camera c;
  c.eye = glm::vec3(0, 0, 4);
  c.target = glm::vec3(0);
  c.near_plane = 0.5f;
  c.far_plane = 20.0f;
  return c;
}

// Renders every chain on 1 and 2 threads and the scalar path; returns the number of
// pixels that differ from the background in the diffuse frame.
int render_all(const std::string& what, const Mesh& m, const Camera& cam = front(), int w = 96, int h = 72) {
  FrameScene s;
  s.mesh = &m;
  s.camera = cam;
  int drawn = -1;
  for (const std::string& name : every_chain()) {
    uint64_t ref = 0;
    for (int pass = 0; pass < 3; ++pass) {
      Renderer r(pass == 1 ? 2 : 1);
      if (pass == 2) r.set_shading_path(ShadingPath::scalar);
      FilterChain c = FilterChain::parse(name);
      if (name == "gooch+sobel") c.set("sobel.source=normal");
      Texture img;
      EXPECT_NO_THROW(img = render_frame(r, s, c, w, h)) << what << ": " << name;
      if (img.empty()) return -1;
      const uint64_t hh = hash(img);
      if (pass == 0) ref = hh;
      EXPECT_EQ(hh, ref) << what << ": " << name << (pass == 1 ? " on 2 threads" : " on the scalar path");
      if (pass == 0 && name == "diffuse") {
        drawn = 0;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) drawn += img.read(x, y) != glm::vec4(1.0f);
      }
    }
  }
  return drawn;
}

TEST(Hostile, NanAndInfPositionsDropTheirTriangles) {
  Mesh m = quad();
  const size_t base = m.positions.size();
  m.positions.insert(m.positions.end(), {{kNaN, 0, 0}, {0.5f, 0.5f, 0}, {0, 0.5f, 0}, {kInf, 0, 0}, {0, -kInf, 0}, {0.2f, 0.1f, 0}});
  m.normals.resize(m.positions.size(), glm::vec3(0, 0, 1));
  m.uvs.resize(m.positions.size(), glm::vec2(0));
  for (uint32_t i = 0; i < 6; ++i) m.indices.push_back(uint32_t(base) + i);
  const int with = render_all("NaN/Inf positions", m);
  EXPECT_EQ(with, render_all("the quad alone", quad()));
}

TEST(Hostile, NanNormalsShadeWithoutPoisoningTheFrame) {
  Mesh m = quad();
  m.normals[0] = glm::vec3(kNaN);
  m.normals[2] = glm::vec3(kInf, 0, 0);
  EXPECT_GT(render_all("NaN/Inf normals", m), 0);
}

TEST(Hostile, ZeroAreaNeedleAndIdenticalVertices) {
  Mesh m = quad();
  m.positions.insert(m.positions.end(), {{0, 0, 0.1f}, {0, 0, 0.1f}, {0, 0, 0.1f},               // all identical
                                         {-1, 0, 0.2f}, {1, 0, 0.2f}, {0, 0, 0.2f},              // zero area (collinear)
                                         {-1, 0.3f, 0.3f}, {1, 0.3f, 0.3f}, {1, 0.30001f, 0.3f}});  // needle
  m.normals.resize(m.positions.size(), glm::vec3(0, 0, 1));
  m.uvs.resize(m.positions.size(), glm::vec2(0));
  for (uint32_t i = 4; i < 13; ++i) m.indices.push_back(i);
  EXPECT_GT(render_all("degenerate triangles", m), 0);
  // Every index the same vertex.
  Mesh one = quad();
  one.indices.assign(300, 2u);
  EXPECT_EQ(render_all("one vertex", one), 0);
}

TEST(Hostile, VerticesAtWZeroAndBehindTheEye) {
  // The quad's far corners pass through the eye's plane and behind it.
  Mesh m = quad();
  m.positions[2] = glm::vec3(1, 1, 4.0f);   // in the eye's plane: w = 0
  m.positions[3] = glm::vec3(-1, 1, 9.0f);  // behind the eye
  EXPECT_GT(render_all("w = 0 and behind the eye", m), 0);
}

TEST(Hostile, HugeCoordinates) {
  Mesh m = quad();
  for (glm::vec3& p : m.positions) p *= 1e30f;
  m.positions.push_back({0, 0, 0});
  m.positions.push_back({1e30f, 1e30f, -1e30f});
  m.positions.push_back({-1e30f, 1e30f, 1e30f});
  m.normals.resize(m.positions.size(), glm::vec3(0, 0, 1));
  m.uvs.resize(m.positions.size(), glm::vec2(0));
  m.indices.insert(m.indices.end(), {4, 5, 6});
  render_all("1e30 coordinates", m);
  // Seen from an orbit camera fitted to them (a radius of 1e30).
  render_all("1e30 coordinates, fitted camera", m, orbit_camera(m, 4.0f / 3.0f));
}

TEST(Hostile, AMillionTrianglesInOnePixel) {
  Mesh m;
  const int n = 1000000;
  m.positions.reserve(size_t(n) * 3);
  for (int i = 0; i < n; ++i) {
    const float o = float(i % 1000) * 1e-6f;
    m.positions.insert(m.positions.end(), {{o, 0, 0}, {o + 1e-3f, 0, 0}, {o, 1e-3f, 0}});
  }
  m.normals.assign(m.positions.size(), glm::vec3(0, 0, 1));
  m.indices.resize(m.positions.size());
  for (size_t i = 0; i < m.indices.size(); ++i) m.indices[i] = uint32_t(i);
  FrameScene s;
  s.mesh = &m;
  s.camera = front();
  // About 1 s per frame here (3 million vertices shaded, a million triangles set up): the
  // surface on 1 and 2 threads, and the outlines once (their adjacency has a thousand
  // triangles on every edge).
  Renderer r1(1), r2(2);
  FilterChain a = FilterChain::parse("toon"), b = FilterChain::parse("toon"), c = FilterChain::parse("diffuse+outlines");
  EXPECT_EQ(hash(render_frame(r1, s, a, 64, 48)), hash(render_frame(r2, s, b, 64, 48)));
  FrameStats st;
  EXPECT_NO_THROW(render_frame(r2, s, c, 64, 48, &st));
  EXPECT_GT(st.lines, 0u);
}

TEST(Hostile, OneTriangleCoveringA16kTarget) {
  Mesh m;
  m.positions = {{-1e4f, -1e4f, 0}, {1e4f, -1e4f, 0}, {0, 1e4f, 0}};
  m.normals.assign(3, glm::vec3(0, 0, 1));
  m.indices = {0, 1, 2};
  FrameScene s;
  s.mesh = &m;
  s.camera = front();
  Renderer r(2);
  FilterChain c = FilterChain::parse("diffuse+outlines");
  const Texture img = render_frame(r, s, c, kMaxTextureSize, kMaxTextureSize);
  // Every pixel is the triangle's: the corners and the centre.
  const glm::vec4 centre = img.read(kMaxTextureSize / 2, kMaxTextureSize / 2);
  EXPECT_NE(centre, glm::vec4(1.0f));
  EXPECT_EQ(img.read(0, 0), centre);
  EXPECT_EQ(img.read(kMaxTextureSize - 1, kMaxTextureSize - 1), centre);
}

TEST(Hostile, EveryEdgeNonManifold) {
  // Three triangles on every edge: a "book" of pages around shared spines.
  Mesh m;
  m.positions = {{0, -1, 0}, {0, 1, 0}, {1, 0, 0.5f}, {-1, 0, 0.5f}, {0.3f, 0, -1}};
  m.normals.assign(5, glm::vec3(0, 0, 1));
  for (uint32_t k = 2; k < 5; ++k)
    for (uint32_t j = k + 1; j < 5; ++j) m.indices.insert(m.indices.end(), {0, 1, k, 0, k, j, 1, j, k});
  EXPECT_GT(render_all("non-manifold edges", m), 0);
}

TEST(Hostile, EmptyMeshesDrawTheBackground) {
  Mesh empty;
  EXPECT_EQ(render_all("an empty mesh", empty), 0);
  Mesh no_triangles = quad();
  no_triangles.indices.clear();
  EXPECT_EQ(render_all("vertices without triangles", no_triangles), 0);
}

}  // namespace
}  // namespace xh
