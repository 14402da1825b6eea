// Building GL_TRIANGLES_ADJACENCY index buffers from indexed triangle meshes (the input
// of a silhouette geometry stage; GL 4.5 §10.1.13 gives the layout).
//
// For triangle t = (i0, i1, i2) the output holds, at 6t .. 6t+5,
//   i0, a01, i1, a12, i2, a20
// where a_jk is the vertex of the neighbouring triangle across edge (j, k) that is not on
// that edge. Slots 0, 2, 4 keep the mesh's own indices (normals, UVs stay as they were).
//
// Weld policy: neighbours are found by position, not by index, so that the seams a mesh
// has for its UVs or hard normals are not mistaken for borders. Two vertices are the same
// point when their positions are bitwise equal (+0 = -0), or, with weld_epsilon > 0, when
// no coordinate differs by more than weld_epsilon. Positions with a NaN never weld.
//
// Border and non-manifold rule: an edge used by one triangle only (a border) or by more
// than two (non-manifold), and every edge of a degenerate triangle (two corners welded
// to one point), gets the triangle's own third corner as its adjacent vertex: a_jk = the
// corner opposite that edge. The "neighbour" is then the triangle itself, mirrored, so a
// geometry stage detects it as gl_in[2k+1] == gl_in[(2k+4) % 6] (same position), and any
// normal it computes for it is the triangle's own, negated: finite, never NaN.
// Edges shared by exactly two triangles are paired whatever their winding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace xh {

struct AdjacencyOptions {
  float weld_epsilon = 0.0f;  // 0: weld bitwise-equal positions only
};

struct AdjacencyReport {
  size_t triangles = 0;
  size_t vertices = 0;          // in the vertex buffer
  size_t unique_positions = 0;  // after welding
  size_t welded_vertices = 0;   // vertices merged into an earlier one with the same position
  size_t interior_edges = 0;    // shared by exactly two triangles
  size_t seam_edges = 0;        // of those, the ones whose triangles name different vertices
                                // at the same positions (welded: UV or normal seams)
  size_t border_edges = 0;      // used by one triangle
  size_t nonmanifold_edges = 0; // used by three or more (counted once per edge)
  size_t degenerate_triangles = 0;  // two or three corners at one welded position
};

// One edge of the mesh, classified (the adjacency audit): a and b are the vertex indices
// of its first half-edge, in triangle order.
enum class EdgeKind : uint8_t { interior, seam, border, nonmanifold, degenerate };
struct AdjacencyEdge {
  uint32_t a = 0, b = 0;
  EdgeKind kind = EdgeKind::interior;
};

// The weld policy alone: weld[v] = the first vertex (in index order) at v's position.
std::vector<uint32_t> weld_positions(std::span<const glm::vec3> positions, float weld_epsilon = 0.0f);

// Throws xh::Error when the index count is not a multiple of 3 or an index is out of
// range (naming the first bad one). `adjacency` gets 2 * indices.size() indices. With
// `edges`, every edge once: first the three of each degenerate triangle (as degenerate)
// in triangle order, then the others in the order of their welded end points.
AdjacencyReport build_adjacency(std::span<const uint32_t> indices, std::span<const glm::vec3> positions,
                                std::vector<uint32_t>& adjacency, const AdjacencyOptions& options = {},
                                std::vector<AdjacencyEdge>* edges = nullptr);

}  // namespace xh
