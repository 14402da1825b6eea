// The built-in default model: Martin Newell's teapot, tessellated from its 32 bicubic
// Bezier patches (data in teapot_data.cpp).
//
// - Each patch is an n x n grid of quads (two triangles each), counter-clockwise seen
//   from outside: 32 * n * n * 2 triangles (n = 12: 9216).
// - Positions and normals are evaluated exactly from the Bernstein form in double; where
//   a patch edge collapses to a point (the lid's knob and the bottom's centre) the
//   normal is taken a small step inside the patch, where it is defined.
// - UVs are the patch parameters (u, v) in [0, 1].
// - Newell's z-up coordinates become y-up: (x, y, z) -> (x, z, -y).
// - Vertices on patch seams are welded to one bitwise-equal position (within 1e-5), so
//   the adjacency builder finds neighbours across seams; each patch keeps its own
//   vertices there (its UVs differ).
#pragma once

#include <cstdint>

#include "io/mesh.h"

namespace xh {

inline constexpr int kTeapotDefaultSubdivision = 12;

// Throws xh::Error for a subdivision outside 1..256.
Mesh make_teapot(int subdivision = kTeapotDefaultSubdivision);
// The triangles make_teapot(subdivision) makes: n x n quads per patch, two triangles each.
inline constexpr uint64_t teapot_triangle_count(int subdivision = kTeapotDefaultSubdivision) {
  return uint64_t(32) * 2 * uint64_t(subdivision) * uint64_t(subdivision);
}

namespace newell {
extern const uint16_t kPatches[32][16];  // 1-based control point numbers, 4 rows of 4
extern const float kVertices[306][3];
}  // namespace newell

}  // namespace xh
