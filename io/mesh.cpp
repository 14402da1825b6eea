// Mesh utilities (see mesh.h).
#include "io/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "rasterizer/adjacency.h"

namespace xh {

void generate_normals(Mesh& m, float crease_degrees) {
  const size_t nt = m.indices.size() / 3;
  const std::vector<uint32_t> weld = weld_positions(m.positions);
  // Face normals (length: twice the area) and unit ones; corner angles.
  std::vector<glm::vec3> face(nt), unit(nt, glm::vec3(0.0f));
  std::vector<float> angle(nt * 3, 0.0f);
  for (size_t t = 0; t < nt; ++t) {
    const glm::vec3 p[3] = {m.positions[m.indices[3 * t]], m.positions[m.indices[3 * t + 1]], m.positions[m.indices[3 * t + 2]]};
    face[t] = glm::cross(p[1] - p[0], p[2] - p[0]);
    const float l = glm::length(face[t]);
    if (l > 0.0f && std::isfinite(l)) unit[t] = face[t] / l;
    else face[t] = glm::vec3(0.0f);
    for (int k = 0; k < 3; ++k) {
      const glm::vec3 a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
      const float la = glm::length(a), lb = glm::length(b);
      if (la > 0.0f && lb > 0.0f) angle[3 * t + size_t(k)] = std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0f, 1.0f));
    }
  }
  // The corners around each welded position.
  std::vector<uint32_t> start(m.positions.size() + 1, 0), corners(nt * 3);
  for (size_t c = 0; c < nt * 3; ++c) ++start[weld[m.indices[c]] + 1];
  for (size_t v = 0; v < m.positions.size(); ++v) start[v + 1] += start[v];
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (size_t c = 0; c < nt * 3; ++c) corners[fill[weld[m.indices[c]]]++] = uint32_t(c);
  const bool smooth = crease_degrees >= 180.0f;
  const float cos_crease = std::cos(glm::radians(std::clamp(crease_degrees, 0.0f, 180.0f)));
  auto corner_normal = [&](size_t c, bool all) {
    const size_t t = c / 3;
    const uint32_t w = weld[m.indices[c]];
    glm::vec3 n(0.0f);
    for (uint32_t k = start[w]; k < start[w + 1]; ++k) {
      const size_t u = corners[k] / 3;
      if (all || u == t || glm::dot(unit[t], unit[u]) >= cos_crease) n += face[u] * angle[corners[k]];
    }
    const float l = glm::length(n);
    return l > 0.0f && std::isfinite(l) ? n / l : glm::vec3(0.0f);
  };
  std::vector<glm::vec3> normal(nt * 3);
  for (size_t c = 0; c < nt * 3; ++c) {
    const bool degenerate = unit[c / 3] == glm::vec3(0.0f);
    glm::vec3 n = corner_normal(c, smooth || degenerate);
    if (n == glm::vec3(0.0f)) n = glm::vec3(0.0f, 1.0f, 0.0f);
    normal[c] = n;
  }
  // One vertex per (vertex, normal): the first corner keeps the index, others that differ
  // get copies (found again by a map, so corners with equal normals share).
  const size_t nv = m.positions.size();
  std::vector<int64_t> first(nv, -1);
  std::map<std::pair<uint32_t, std::array<float, 3>>, uint32_t> split;
  m.normals.assign(nv, glm::vec3(0.0f, 1.0f, 0.0f));
  for (size_t c = 0; c < nt * 3; ++c) {
    const uint32_t v = m.indices[c];
    if (first[v] < 0) {
      first[v] = int64_t(c);
      m.normals[v] = normal[c];
      continue;
    }
    if (m.normals[v] == normal[c]) continue;
    const auto key = std::make_pair(v, std::array<float, 3>{normal[c].x, normal[c].y, normal[c].z});
    auto it = split.find(key);
    if (it == split.end()) {
      const uint32_t copy = uint32_t(m.positions.size());
      m.positions.push_back(m.positions[v]);
      m.normals.push_back(normal[c]);
      if (m.uvs.size() >= nv) m.uvs.push_back(m.uvs[v]);
      if (m.colors.size() >= nv) m.colors.push_back(m.colors[v]);
      it = split.emplace(key, copy).first;
    }
    m.indices[c] = it->second;
  }
}

}  // namespace xh
