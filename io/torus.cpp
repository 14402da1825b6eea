// Torus tessellation (see torus.h).
#include "io/torus.h"

#include <cmath>
#include <cstdio>

#include "rasterizer/error.h"

namespace xh {

Mesh make_torus(int nu, int nv, float R, float r) {
  if (nu < 3 || nv < 3 || nu > 4096 || nv > 4096) {
    throw Error("torus: " + std::to_string(nu) + "x" + std::to_string(nv) +
                " quads is outside 3..4096 per side");
  }
  Mesh m;
  const size_t n = static_cast<size_t>(nu) * nv;
  m.positions.reserve(n);
  m.normals.reserve(n);
  m.uvs.reserve(n);
  const double two_pi = 6.283185307179586;
  for (int i = 0; i < nu; ++i) {  // around the major circle (theta)
    const double th = two_pi * i / nu;
    for (int j = 0; j < nv; ++j) {  // around the tube (phi)
      const double ph = two_pi * j / nv;
      const double ring = double(R) + double(r) * std::cos(ph);
      m.positions.emplace_back(ring * std::cos(th), double(r) * std::sin(ph), ring * std::sin(th));
      m.normals.emplace_back(std::cos(ph) * std::cos(th), std::sin(ph), std::cos(ph) * std::sin(th));
      m.uvs.emplace_back(float(i) / float(nu), float(j) / float(nv));
    }
  }
  m.indices.reserve(n * 6);
  auto id = [&](int i, int j) { return static_cast<uint32_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      // d(phi) x d(theta) points outward: that order is counter-clockwise from outside.
      const uint32_t a = id(i, j), b = id(i, j + 1), c = id(i + 1, j + 1), d = id(i + 1, j);
      m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
    }
  }
  return m;
}

void parse_torus_size(const std::string& text, int& nu, int& nv) {
  char extra = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &nu, &nv, &extra) != 2 || nu < 3 || nv < 3 ||
      nu > 4096 || nv > 4096) {
    throw Error("torus size '" + text + "': expected NUxNV with 3..4096 quads per side");
  }
}

}  // namespace xh
