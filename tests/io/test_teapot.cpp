// The built-in Newell teapot: counts, bounds, consistent outward winding and normals,
// and its adjacency (seams welded, open edges and poles as they are).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "io/teapot.h"
#include "rasterizer/adjacency.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

TEST(Teapot, CountsBoundsAndUnitNormals) {
  const Mesh m = make_teapot(8);
  EXPECT_EQ(m.triangle_count(), 32u * 8 * 8 * 2);
  EXPECT_EQ(m.positions.size(), 32u * 9 * 9);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  ASSERT_EQ(m.uvs.size(), m.positions.size());
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (size_t v = 0; v < m.positions.size(); ++v) {
    lo = glm::min(lo, m.positions[v]);
    hi = glm::max(hi, m.positions[v]);
    EXPECT_NEAR(glm::length(m.normals[v]), 1.0f, 1e-5f);
    EXPECT_GE(m.uvs[v].x, 0.0f);
    EXPECT_LE(m.uvs[v].y, 1.0f);
  }
  // Newell's data: x from the spout tip (3.434... at 8 rows: below) to the handle (-3),
  // height 0 .. 3.15 (y up), depth +-2.
  EXPECT_NEAR(lo.x, -3.0f, 0.05f);
  EXPECT_NEAR(hi.x, 3.43f, 0.05f);
  EXPECT_NEAR(lo.y, 0.0f, 1e-6f);
  EXPECT_NEAR(hi.y, 3.15f, 1e-3f);
  EXPECT_NEAR(lo.z, -2.0f, 1e-3f);
  EXPECT_NEAR(hi.z, 2.0f, 1e-3f);
  EXPECT_THROW(make_teapot(0), Error);
  EXPECT_THROW(make_teapot(100000), Error);
}

TEST(Teapot, TrianglesFaceOutwardAndAgreeWithTheirNormals) {
  const Mesh m = make_teapot(12);
  double volume = 0.0;
  size_t agree = 0, total = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const uint32_t i0 = m.indices[3 * t], i1 = m.indices[3 * t + 1], i2 = m.indices[3 * t + 2];
    const glm::dvec3 a(m.positions[i0]), b(m.positions[i1]), c(m.positions[i2]);
    const glm::dvec3 g = glm::cross(b - a, c - a);
    volume += glm::dot(a, glm::cross(b, c)) / 6.0;
    if (glm::length(g) < 1e-12) continue;  // pole slivers
    ++total;
    const glm::dvec3 n = glm::dvec3(m.normals[i0]) + glm::dvec3(m.normals[i1]) + glm::dvec3(m.normals[i2]);
    agree += glm::dot(g, n) > 0.0;
  }
  EXPECT_EQ(agree, total) << "counter-clockwise winding must match the outward normals";
  // Enclosed volume (divergence theorem; the lid's gap barely matters): positive when
  // the surface faces outward. The teapot body holds about 24 cubic units.
  EXPECT_GT(volume, 20.0);
  EXPECT_LT(volume, 40.0);
}

TEST(Teapot, SeamsWeldSoTheAdjacencyBuilderFindsNeighbours) {
  const Mesh m = make_teapot(12);
  std::vector<uint32_t> adj;
  const AdjacencyReport r = build_adjacency(m.indices, m.positions, adj);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  // Without welding every patch boundary would be a border: 32 patches * 4 sides * 12.
  EXPECT_LT(r.border_edges, 32u * 4 * 12 / 4);
  EXPECT_GT(r.border_edges, 0u);  // the lid's and body's rims are open edges
  // Poles: the lid knob's and the bottom's centres collapse a patch edge.
  EXPECT_GT(r.degenerate_triangles, 0u);
  EXPECT_GT(r.welded_vertices, 0u);
  // Border edges are where Newell's surfaces really are open (the lid's and body's rims,
  // the ends of the handle and spout where they pierce the body, the spout's tip, the
  // hole at the bottom's centre): closed loops, so every border point has an even number
  // of border edges.
  const std::vector<uint32_t> weld = weld_positions(m.positions);
  std::map<uint32_t, int> degree;
  size_t borders = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const uint32_t w[3] = {weld[m.indices[3 * t]], weld[m.indices[3 * t + 1]], weld[m.indices[3 * t + 2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    for (int k = 0; k < 3; ++k) {
      if (adj[6 * t + 2 * k + 1] != m.indices[3 * t + (k + 2) % 3]) continue;
      ++degree[w[k]];
      ++degree[w[(k + 1) % 3]];
      ++borders;
    }
  }
  EXPECT_EQ(borders, r.border_edges);
  for (const auto& [v, d] : degree) EXPECT_EQ(d % 2, 0) << "border point " << v << " ends an open chain";
  std::printf("teapot n=12: %zu triangles, %zu unique positions, %zu interior, %zu border, %zu degenerate\n",
              r.triangles, r.unique_positions, r.interior_edges, r.border_edges, r.degenerate_triangles);
}

}  // namespace
}  // namespace xh
