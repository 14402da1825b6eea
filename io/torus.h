// The benchmark torus of issue 10, built in so that every backend draws the same work:
// major radius R in the XZ plane, minor radius r, nu x nv quads each split in two
// (60x50 = 6k, 250x200 = 100k, 1000x500 = 1M triangles), smooth analytic normals.
#pragma once

#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "io/mesh.h"

namespace xh {

Mesh make_torus(int nu, int nv, float major_radius = 1.0f, float minor_radius = 0.42f);

// The benchmark scene's model matrix: a rotation of 0.35 rad about x.
inline glm::mat4 torus_benchmark_model() { return glm::rotate(glm::mat4(1.0f), 0.35f, glm::vec3(1.0f, 0.0f, 0.0f)); }

// Parses "NUxNV" (e.g. "60x50"); throws xh::Error for anything else or counts outside
// 3..4096.
void parse_torus_size(const std::string& text, int& nu, int& nv);

}  // namespace xh
