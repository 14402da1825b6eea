// Tessellation of the Newell teapot (see teapot.h).
#include "io/teapot.h"

#include <cmath>
#include <string>

#include "rasterizer/adjacency.h"
#include "rasterizer/error.h"

namespace xh {

namespace {

// Cubic Bernstein basis and its derivative at t.
void bernstein(double t, double b[4], double d[4]) {
  const double s = 1.0 - t;
  b[0] = s * s * s;
  b[1] = 3.0 * t * s * s;
  b[2] = 3.0 * t * t * s;
  b[3] = t * t * t;
  d[0] = -3.0 * s * s;
  d[1] = 3.0 * s * s - 6.0 * t * s;
  d[2] = 6.0 * t * s - 3.0 * t * t;
  d[3] = 3.0 * t * t;
}

struct PatchPoint {
  glm::dvec3 p, du, dv;
};

// Control point (row i, column j) of patch k, y-up.
glm::dvec3 control(int k, int i, int j) {
  const float* c = newell::kVertices[newell::kPatches[k][i * 4 + j] - 1];
  return glm::dvec3(c[0], c[2], -double(c[1]));
}

PatchPoint eval(int k, double u, double v) {
  double bu[4], du[4], bv[4], dv[4];
  bernstein(u, bu, du);
  bernstein(v, bv, dv);
  PatchPoint r{glm::dvec3(0.0), glm::dvec3(0.0), glm::dvec3(0.0)};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const glm::dvec3 c = control(k, i, j);
      r.p += bu[i] * bv[j] * c;
      r.du += du[i] * bv[j] * c;
      r.dv += bu[i] * dv[j] * c;
    }
  }
  return r;
}

}  // namespace

Mesh make_teapot(int n) {
  if (n < 1 || n > 256) throw Error("teapot: subdivision " + std::to_string(n) + " is outside 1..256");
  Mesh m;
  const size_t per_patch = static_cast<size_t>(n + 1) * (n + 1);
  m.positions.reserve(32 * per_patch);
  m.normals.reserve(32 * per_patch);
  m.uvs.reserve(32 * per_patch);
  m.indices.reserve(teapot_triangle_count(n) * 3);
  for (int k = 0; k < 32; ++k) {
    const uint32_t base = static_cast<uint32_t>(m.positions.size());
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        const double u = double(i) / n, v = double(j) / n;
        const PatchPoint pp = eval(k, u, v);
        // Newell's patches are parametrized so that dP/dv x dP/du points outward.
        glm::dvec3 nn = glm::cross(pp.dv, pp.du);
        if (glm::length(nn) < 1e-9 * (glm::length(pp.du) + glm::length(pp.dv) + 1.0)) {
          // A collapsed edge (pole): the normal a step inside the patch.
          const double e = 1e-4;
          const PatchPoint q = eval(k, u < 0.5 ? u + e : u - e, v < 0.5 ? v + e : v - e);
          nn = glm::cross(q.dv, q.du);
        }
        const double len = glm::length(nn);
        m.positions.push_back(glm::vec3(pp.p));
        m.normals.push_back(len > 0.0 ? glm::vec3(nn / len) : glm::vec3(0.0f, 1.0f, 0.0f));
        m.uvs.push_back(glm::vec2(float(u), float(v)));
      }
    }
    const uint32_t row = static_cast<uint32_t>(n + 1);
    for (uint32_t i = 0; i < static_cast<uint32_t>(n); ++i) {
      for (uint32_t j = 0; j < static_cast<uint32_t>(n); ++j) {
        const uint32_t a = base + i * row + j, b = a + row, c = b + 1, d = a + 1;
        // Counter-clockwise with the outward normal above.
        m.indices.insert(m.indices.end(), {a, d, c, a, c, b});
      }
    }
  }
  // Seams: evaluate-once positions can differ in the last bits between the two patches
  // of an edge (t and 1 - t round differently); give each welded group one position.
  const std::vector<uint32_t> weld = weld_positions(m.positions, 1e-5f);
  for (size_t v = 0; v < weld.size(); ++v) m.positions[v] = m.positions[weld[v]];
  return m;
}

}  // namespace xh
