// Draw input checks and primitive assembly (see assembly.h).
#include "rasterizer/assembly.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <string>

#include "rasterizer/error.h"
#include "rasterizer/thread_pool.h"

namespace xh {

uint32_t VertexSource::at(size_t i) const {
  if (!indices) return static_cast<uint32_t>(first + i);
  switch (indices->type) {
    case IndexType::u8: return static_cast<const uint8_t*>(indices->data)[i];
    case IndexType::u16: return static_cast<const uint16_t*>(indices->data)[i];
    case IndexType::u32: return static_cast<const uint32_t*>(indices->data)[i];
  }
  return 0;
}

namespace {

template <class I>
void mark_indices(const I* idx, size_t count, const VertexSource& src, ThreadPool& pool,
                  std::vector<uint8_t>& referenced) {
  // Chunks check and mark in parallel; marks are relaxed byte stores of the same value.
  constexpr size_t kChunk = 1 << 16;
  const size_t chunks = (count + kChunk - 1) / kChunk;
  std::atomic<size_t> first_bad{std::numeric_limits<size_t>::max()};
  uint8_t* marks = referenced.data();
  pool.parallel_for(chunks, [&](size_t c, int) {
    const size_t b = c * kChunk, e = std::min(count, b + kChunk);
    for (size_t i = b; i < e; ++i) {
      const uint32_t v = idx[i];
      if (src.restart && v == src.restart_value) continue;
      if (v >= src.vertex_count) {
        size_t cur = first_bad.load(std::memory_order_relaxed);
        while (i < cur && !first_bad.compare_exchange_weak(cur, i)) {
        }
        return;
      }
      std::atomic_ref<uint8_t>(marks[v]).store(1, std::memory_order_relaxed);
    }
  });
  const size_t bad = first_bad.load();
  if (bad != std::numeric_limits<size_t>::max()) {
    throw Error("index " + std::to_string(idx[bad]) + " at position " + std::to_string(bad) +
                " is out of range for " + std::to_string(src.vertex_count) + " vertices");
  }
}

}  // namespace

VertexSource make_vertex_source(const char* call, const DrawState& s, const IndexBuffer* ib,
                                size_t first, size_t count, size_t vertex_count,
                                ThreadPool& pool, std::vector<uint8_t>& referenced) {
  VertexSource src;
  src.vertex_count = vertex_count;
  if (vertex_count > 0x7fffffffu) {
    throw Error(std::string(call) + ": " + std::to_string(vertex_count) +
                " vertices is over the limit of 2^31 - 1");
  }
  if (!ib) {
    if (first > vertex_count || count > vertex_count - first) {
      throw Error(std::string(call) + ": vertices " + std::to_string(first) + ".." +
                  std::to_string(first + count) + " are out of range for " +
                  std::to_string(vertex_count) + " vertices");
    }
    src.first = first;
    src.count = count;
    return src;
  }
  if (ib->count > 0 && !ib->data) throw Error(std::string(call) + ": index buffer has no data");
  if (static_cast<unsigned>(ib->type) > static_cast<unsigned>(IndexType::u32)) {
    throw Error(std::string(call) + ": unsupported index type");
  }
  src.indices = ib;
  const uint32_t type_max = ib->type == IndexType::u8 ? 0xFFu
                            : ib->type == IndexType::u16 ? 0xFFFFu
                                                         : 0xFFFFFFFFu;
  if (s.restart == PrimitiveRestart::fixed_index) {
    src.restart = true;
    src.restart_value = type_max;
  } else if (s.restart == PrimitiveRestart::user_index) {
    // An index can only equal the restart value if the value fits the type.
    src.restart = s.restart_index <= type_max;
    src.restart_value = s.restart_index;
  }
  referenced.assign(vertex_count, 0);
  try {
    switch (ib->type) {
      case IndexType::u8:
        mark_indices(static_cast<const uint8_t*>(ib->data), ib->count, src, pool, referenced);
        break;
      case IndexType::u16:
        mark_indices(static_cast<const uint16_t*>(ib->data), ib->count, src, pool, referenced);
        break;
      case IndexType::u32:
        mark_indices(static_cast<const uint32_t*>(ib->data), ib->count, src, pool, referenced);
        break;
    }
  } catch (const Error& e) {
    throw Error(std::string(call) + ": " + e.what());
  }
  return src;
}

void assemble_triangles(Topology mode, const VertexSource& src, std::vector<uint32_t>& tris) {
  tris.clear();
  const size_t n = src.size();
  // Vertices of the current strip/fan/list run since the last restart.
  size_t run = 0;
  uint32_t a = 0, b = 0;  // the two previous vertices of the run (fan: a is the pivot)
  for (size_t i = 0; i < n; ++i) {
    const uint32_t v = src.at(i);
    if (src.restart && v == src.restart_value) {
      run = 0;  // an incomplete primitive before a restart is dropped
      continue;
    }
    switch (mode) {
      case Topology::triangles:
        if (run % 3 == 2) tris.insert(tris.end(), {a, b, v});
        if (run % 3 == 0) a = v;
        else if (run % 3 == 1) b = v;
        break;
      case Topology::triangle_strip:
        if (run >= 2) {
          // Triangle k = run - 2 uses k, k+1, k+2; odd k swaps the first two (GL 4.5 §10.1.9).
          if ((run - 2) % 2 == 0) tris.insert(tris.end(), {a, b, v});
          else tris.insert(tris.end(), {b, a, v});
        }
        a = b;
        b = v;
        if (run == 0) a = v;
        break;
      case Topology::triangle_fan:
        if (run == 0) a = v;
        else if (run >= 2) tris.insert(tris.end(), {a, b, v});
        b = v;
        break;
      default: break;
    }
    ++run;
  }
}

}  // namespace xh
