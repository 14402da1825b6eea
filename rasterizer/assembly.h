// Draw input checks and primitive assembly (GL 4.5 §10.1, §10.3.6): which vertices a
// draw references (each is shaded once), and which triangles its topology makes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rasterizer/state.h"

namespace xh {

class ThreadPool;

// glDrawElements' index buffer.
struct IndexBuffer {
  IndexType type = IndexType::u32;
  const void* data = nullptr;
  size_t count = 0;
};

// Where a draw's vertices come from: glDrawArrays (first, count) or glDrawElements.
struct VertexSource {
  const IndexBuffer* indices = nullptr;  // null: consecutive vertices first .. first+count-1
  size_t first = 0, count = 0;           // for arrays
  size_t vertex_count = 0;               // vertices in the bound buffer
  // The restart value, already resolved for the index type; restart = false: none.
  bool restart = false;
  uint32_t restart_value = 0;

  size_t size() const { return indices ? indices->count : count; }
  // The vertex id at position i (the caller has checked i < size()).
  uint32_t at(size_t i) const;
};

// Builds the source for a draw and checks it. Throws xh::Error naming the first bad index
// (position and value) or the bad range; nothing is drawn then.
VertexSource make_vertex_source(const char* call, const DrawState& s, const IndexBuffer* ib,
                                size_t first, size_t count, size_t vertex_count,
                                ThreadPool& pool, std::vector<uint8_t>& referenced);

// Triangles of a triangle topology as vertex-id triples in primitive order, provoking
// vertex last (GL 4.5 Table 10.1, §13.4 "last vertex convention"): strips alternate
// winding as GL does (odd triangles take i+1, i, i+2) so every triangle of a strip keeps
// its facing; fans pivot on the first vertex; restart ends the strip or fan, and an
// incomplete triangle before it is dropped.
void assemble_triangles(Topology mode, const VertexSource& src, std::vector<uint32_t>& tris);

}  // namespace xh
