// Mesh utilities (see mesh.h).
#include "io/mesh.h"

#include <cmath>

#include "rasterizer/adjacency.h"

namespace xh {

void generate_smooth_normals(Mesh& m) {
  const std::vector<uint32_t> weld = weld_positions(m.positions);
  std::vector<glm::vec3> acc(m.positions.size(), glm::vec3(0.0f));
  for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const glm::vec3 a = m.positions[m.indices[t]], b = m.positions[m.indices[t + 1]], c = m.positions[m.indices[t + 2]];
    const glm::vec3 n = glm::cross(b - a, c - a);  // length = twice the area
    for (int k = 0; k < 3; ++k) acc[weld[m.indices[t + k]]] += n;
  }
  m.normals.resize(m.positions.size());
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const glm::vec3 n = acc[weld[v]];
    const float l = glm::length(n);
    m.normals[v] = l > 0.0f && std::isfinite(l) ? n / l : glm::vec3(0.0f, 1.0f, 0.0f);
  }
}

}  // namespace xh
