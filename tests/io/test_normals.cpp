// Generated normals: smooth, flat and with a crease angle, on a cube (hard edges at 90
// degrees) and a sphere (no edge above a few degrees).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "io/mesh.h"

namespace xh {
namespace {

// A cube of 8 shared corners, 12 outward triangles.
Mesh cube() {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.positions.emplace_back(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f, i & 4 ? 1.0f : -1.0f);
  const uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) m.indices.insert(m.indices.end(), {f[0], f[1], f[2], f[0], f[2], f[3]});
  return m;
}

glm::vec3 face_normal(const Mesh& m, size_t t) {
  const glm::vec3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]], c = m.positions[m.indices[3 * t + 2]];
  return glm::normalize(glm::cross(b - a, c - a));
}

TEST(Normals, CreaseAngleKeepsTheCubesEdgesHard) {
  Mesh m = cube();
  generate_normals(m, 60.0f);
  EXPECT_EQ(m.positions.size(), 24u) << "each corner split into its three faces";
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) EXPECT_LT(glm::length(m.normals[m.indices[3 * t + k]] - face_normal(m, t)), 1e-6f);
  Mesh flat = cube();
  generate_normals(flat, 0.0f);
  EXPECT_EQ(flat.positions.size(), 24u);
  for (size_t i = 0; i < m.normals.size(); ++i) EXPECT_LT(glm::length(flat.normals[i] - m.normals[i]), 1e-6f);
}

TEST(Normals, SmoothCubeCornersPointAlongTheDiagonal) {
  Mesh m = cube();
  generate_normals(m, 180.0f);
  EXPECT_EQ(m.positions.size(), 8u);
  // Angle weighting: each corner sees its three faces at 90 degrees in total, whatever the
  // split of the faces into triangles, so the normal is the diagonal.
  for (size_t v = 0; v < 8; ++v) EXPECT_LT(glm::length(m.normals[v] - glm::normalize(m.positions[v])), 1e-5f) << v;
}

TEST(Normals, SphereStaysSmoothBelowTheCreaseAngle) {
  Mesh m;
  const int nu = 32, nv = 16;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const float th = float(j) / float(nv) * 3.14159265f, ph = float(i) / float(nu) * 6.28318531f;
      m.positions.emplace_back(std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph));
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const uint32_t a = uint32_t(j * (nu + 1) + i), b = a + 1, c = a + uint32_t(nu + 1), d = c + 1;
      if (j > 0) m.indices.insert(m.indices.end(), {a, c, b});
      if (j < nv - 1) m.indices.insert(m.indices.end(), {b, c, d});
    }
  const size_t before = m.positions.size();
  generate_normals(m, 40.0f);
  EXPECT_EQ(m.positions.size(), before) << "no edge of the sphere is a crease";
  for (uint32_t v : m.indices) EXPECT_GT(glm::dot(m.normals[v], glm::normalize(m.positions[v])), 0.99f) << v;
}

}  // namespace
}  // namespace xh
