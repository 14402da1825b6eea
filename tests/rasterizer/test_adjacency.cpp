// The adjacency builder on small hand-made meshes with known answers, and on the torus.
// (The shared glTF models are tested in tests/io once they load.)
#include <gtest/gtest.h>

#include <vector>

#include "io/torus.h"
#include "rasterizer/adjacency.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

// A unit cube as a renderer would hold it: 4 vertices per face (24), so every edge is a
// normal seam; 12 outward counter-clockwise triangles.
void cube(std::vector<glm::vec3>& p, std::vector<uint32_t>& idx, float jitter = 0.0f) {
  const glm::vec3 n[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  int salt = 0;
  for (const glm::vec3& f : n) {
    const glm::vec3 u = glm::abs(f.x) > 0 ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    const glm::vec3 v = glm::cross(f, u);
    const uint32_t b = static_cast<uint32_t>(p.size());
    for (int c = 0; c < 4; ++c) {
      const float su = (c == 1 || c == 2) ? 1.0f : -1.0f, sv = c >= 2 ? 1.0f : -1.0f;
      const float j = jitter * static_cast<float>((salt++ * 37) % 7 - 3) / 3.0f;
      p.push_back(f + su * u + sv * v + glm::vec3(j));
    }
    // (u, v, f) is right-handed, so 0,1,2 is counter-clockwise seen from outside.
    idx.insert(idx.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  }
}

TEST(Adjacency, ClosedCubeHasNoBordersAcrossItsSeams) {
  std::vector<glm::vec3> p;
  std::vector<uint32_t> idx, adj;
  cube(p, idx);
  const AdjacencyReport r = build_adjacency(idx, p, adj);
  EXPECT_EQ(r.triangles, 12u);
  EXPECT_EQ(r.vertices, 24u);
  EXPECT_EQ(r.unique_positions, 8u);
  EXPECT_EQ(r.welded_vertices, 16u);
  EXPECT_EQ(r.interior_edges, 18u);
  EXPECT_EQ(r.border_edges, 0u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.degenerate_triangles, 0u);
  ASSERT_EQ(adj.size(), 72u);
  for (size_t t = 0; t < 12; ++t) {
    for (int k = 0; k < 3; ++k) {
      // The triangle's own indices stay in the even slots.
      EXPECT_EQ(adj[6 * t + 2 * k], idx[3 * t + k]);
      // The adjacent vertex is off the edge and off the triangle's own plane side: the
      // neighbour across a cube edge lies on the other face, so it is not one of the
      // triangle's own positions.
      const glm::vec3 a = p[idx[3 * t + k]], b = p[idx[3 * t + (k + 1) % 3]], o = p[adj[6 * t + 2 * k + 1]];
      EXPECT_NE(o, a);
      EXPECT_NE(o, b);
      EXPECT_NE(o, p[idx[3 * t + (k + 2) % 3]]) << "triangle " << t << " edge " << k << " is not paired";
    }
  }
}

TEST(Adjacency, OpenQuadHasFourBordersMarkedByTheOwnOppositeCorner) {
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const std::vector<uint32_t> idx = {0, 1, 2, 0, 2, 3};
  std::vector<uint32_t> adj;
  const AdjacencyReport r = build_adjacency(idx, p, adj);
  EXPECT_EQ(r.border_edges, 4u);
  EXPECT_EQ(r.interior_edges, 1u);
  // Triangle 0 = (0, 1, 2): edge 0-1 border -> 2; edge 1-2 border -> 0; edge 2-0 shared -> 3.
  // Triangle 1 = (0, 2, 3): edge 0-2 shared -> 1; edge 2-3 border -> 0; edge 3-0 border -> 2.
  EXPECT_EQ(adj, (std::vector<uint32_t>{0, 2, 1, 0, 2, 3, 0, 1, 2, 0, 3, 2}));
}

TEST(Adjacency, ThreeTrianglesOnOneEdgeAreNonManifold) {
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
  const std::vector<uint32_t> idx = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  std::vector<uint32_t> adj;
  const AdjacencyReport r = build_adjacency(idx, p, adj);
  EXPECT_EQ(r.nonmanifold_edges, 1u);
  EXPECT_EQ(r.interior_edges, 0u);
  EXPECT_EQ(r.border_edges, 6u);
  // The shared edge 0-1 follows the border rule in all three.
  EXPECT_EQ(adj[1], 2u);
  EXPECT_EQ(adj[6 + 1], 3u);
  EXPECT_EQ(adj[12 + 1], 4u);
}

TEST(Adjacency, DegenerateTrianglesAreCountedAndNeverPaired) {
  // A quad plus a sliver whose two corners weld to one point (a pole, as on the teapot lid).
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {1, 0, 0}};
  const std::vector<uint32_t> idx = {0, 1, 2, 0, 2, 3, 1, 4, 2};
  std::vector<uint32_t> adj;
  const AdjacencyReport r = build_adjacency(idx, p, adj);
  EXPECT_EQ(r.degenerate_triangles, 1u);
  EXPECT_EQ(r.welded_vertices, 1u);
  EXPECT_EQ(r.border_edges, 4u);  // the quad's own borders; the sliver adds none
  EXPECT_EQ((std::vector<uint32_t>(adj.begin() + 12, adj.end())), (std::vector<uint32_t>{1, 2, 4, 1, 2, 4}));
}

TEST(Adjacency, EpsilonWeldClosesCracks) {
  std::vector<glm::vec3> p;
  std::vector<uint32_t> idx, adj;
  cube(p, idx, 1e-6f);
  const AdjacencyReport exact = build_adjacency(idx, p, adj);
  EXPECT_GT(exact.border_edges, 0u);
  AdjacencyOptions o;
  o.weld_epsilon = 1e-5f;
  const AdjacencyReport welded = build_adjacency(idx, p, adj, o);
  EXPECT_EQ(welded.border_edges, 0u);
  EXPECT_EQ(welded.unique_positions, 8u);
}

TEST(Adjacency, TorusIsClosed) {
  const Mesh m = make_torus(60, 50);
  std::vector<uint32_t> adj;
  const AdjacencyReport r = build_adjacency(m.indices, m.positions, adj);
  EXPECT_EQ(r.triangles, 6000u);
  EXPECT_EQ(r.border_edges, 0u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.interior_edges, 9000u);  // 3 edges per triangle, each shared by two
  EXPECT_EQ(r.unique_positions, 3000u);
}

TEST(Adjacency, BadInputIsRefused) {
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}};
  std::vector<uint32_t> adj;
  EXPECT_THROW(build_adjacency(std::vector<uint32_t>{0, 1}, p, adj), Error);
  try {
    build_adjacency(std::vector<uint32_t>{0, 1, 7}, p, adj);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("index 7 at position 2"), std::string::npos) << e.what();
  }
  // NaN positions never weld and never produce NaN adjacency: they are just borders.
  const std::vector<glm::vec3> q = {{NAN, 0, 0}, {NAN, 0, 0}, {1, 1, 0}};
  const AdjacencyReport r = build_adjacency(std::vector<uint32_t>{0, 1, 2}, q, adj);
  EXPECT_EQ(r.unique_positions, 3u);
  EXPECT_EQ(r.border_edges, 3u);
}

}  // namespace
}  // namespace xh
