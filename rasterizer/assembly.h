// Draw input checks and primitive assembly (GL 4.5 §10.1, §10.3.6): which vertices a
// draw references (each is shaded once), and which triangles its topology makes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "rasterizer/state.h"

namespace xh {

class ThreadPool;

// glDrawElements' index buffer.
struct IndexBuffer {
  IndexType type = IndexType::u32;
  const void* data = nullptr;
  size_t count = 0;

  // f(indices) with the indices as a pointer of their type (const uint8_t*, uint16_t* or
  // uint32_t*), the type looked at once: for loops over many indices, which would pay a
  // switch per index through VertexSource::at. The type must be valid (make_vertex_source
  // checks it).
  template <class F> decltype(auto) visit(F&& f) const {
    switch (type) {
      case IndexType::u8: return f(static_cast<const uint8_t*>(data));
      case IndexType::u16: return f(static_cast<const uint16_t*>(data));
      default: return f(static_cast<const uint32_t*>(data));
    }
  }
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

// The class of primitive a mode assembles into, and its vertex count per primitive:
// with `adjacency` (a geometry stage consumes it) the adjacency modes keep their
// neighbours (4 vertices per line, 6 per triangle); without, they are their base mode.
PrimitiveClass primitive_class(Topology mode);
int vertices_per_primitive(Topology mode, bool adjacency);

// Assembles the draw's primitives as vertex ids, `vertices_per_primitive` per primitive,
// in primitive order, following GL 4.5 §10.1:
// - points; lines (2i, 2i+1); line strips (i, i+1); line loops add (last, first);
// - triangles; strips alternate winding (odd triangles take i+1, i, i+2) so every
//   triangle keeps its facing; fans pivot on the first vertex;
// - lines with adjacency (4i..4i+3: adjacent, segment, segment, adjacent); line strips
//   with adjacency (i, i+1, i+2, i+3 for the segment i+1 -> i+2);
// - triangles with adjacency (6i..6i+5, even slots the triangle, odd slots the vertex
//   opposite each edge); triangle strips with adjacency by the table of §10.1.14, whose
//   odd triangles swap their first two vertices like a plain strip's;
// - the provoking vertex is the last of each base primitive (§13.4);
// - restart ends the strip, loop or fan (a loop is closed first); vertices of an
//   incomplete primitive are dropped, and trailing vertices a mode does not use ignored.
// The result is `out`, or, where assembly would only copy the index buffer (32-bit
// indices, no restart, a list mode: points, lines, triangles, and with adjacency
// lines_adjacency and triangles_adjacency), the index buffer itself, read in place: the
// serial copy of the teapot's 55k adjacency indices was a part of its outline frame that
// a second thread could not share.
std::span<const uint32_t> assemble_primitives(Topology mode, bool adjacency, const VertexSource& src,
                                              std::vector<uint32_t>& out, std::vector<uint32_t>& scratch);

}  // namespace xh
