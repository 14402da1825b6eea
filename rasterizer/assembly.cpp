// Draw input checks and primitive assembly (see assembly.h).
#include "rasterizer/assembly.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <string>

#include "rasterizer/error.h"
#include "rasterizer/simd.h"
#include "rasterizer/thread_pool.h"

namespace xh {

uint32_t VertexSource::at(size_t i) const {
  if (!indices) return static_cast<uint32_t>(first + i);
  return indices->visit([i](auto idx) { return static_cast<uint32_t>(idx[i]); });
}

namespace {

// The largest of idx[b, e). The generic build has no unsigned vector maximum (SSE2: it
// emulates one in four instructions per four indices, 40% of the marking): where the
// processor has AVX-512 the same loop is compiled for it.
template <class I> XH_INLINE I max_index_body(const I* idx, size_t b, size_t e) {
  I top = 0;
  for (size_t i = b; i < e; ++i) top = std::max(top, idx[i]);
  return top;
}
template <class I> I max_index_generic(const I* idx, size_t b, size_t e) { return max_index_body(idx, b, e); }
template <class I>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) I max_index_avx512(const I* idx, size_t b, size_t e) {
  return max_index_body(idx, b, e);
}

template <class I>
void mark_indices(const I* idx, size_t count, const VertexSource& src, ThreadPool& pool,
                  std::vector<uint8_t>& referenced) {
  // Chunks check and mark in parallel; marks are relaxed byte stores of the same value.
  // Small enough that the teapot's 27k indices (55k with adjacency) are several chunks:
  // one chunk runs on the calling thread alone.
  constexpr size_t kChunk = 1 << 13;
  const size_t chunks = (count + kChunk - 1) / kChunk;
  std::atomic<size_t> first_bad{std::numeric_limits<size_t>::max()};
  uint8_t* marks = referenced.data();
  pool.parallel_for(chunks, [&](size_t c, int) {
    const size_t b = c * kChunk, e = std::min(count, b + kChunk);
    if (!src.restart) {
      // Without restart: the chunk's largest index first (a vectorized pass), then the
      // marks without a test per index (the checking loop was 3% of the 1M-triangle
      // torus's frame). A chunk with a bad index finds it in the loop below.
      const I top = cpu_has_avx512() ? max_index_avx512(idx, b, e) : max_index_generic(idx, b, e);
      if (top < src.vertex_count) {
        // Local copies of the pointers: a byte store may alias the captured ones, which
        // were reloaded after every mark.
        uint8_t* const m = marks;
        const I* const ix = idx;
        // Four marks an iteration: one a loop iteration, the loop's branch held it to about
        // one mark a cycle, below the two stores a cycle the core can issue (the marking
        // 2.9% -> 1.9% of the 1M-triangle torus's frame on one thread).
        const auto mark = [m](I v) { std::atomic_ref<uint8_t>(m[v]).store(1, std::memory_order_relaxed); };
        size_t i = b;
        for (; i + 4 <= e; i += 4) {
          mark(ix[i]);
          mark(ix[i + 1]);
          mark(ix[i + 2]);
          mark(ix[i + 3]);
        }
        for (; i < e; ++i) mark(ix[i]);
        return;
      }
    }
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
    ib->visit([&](auto idx) { mark_indices(idx, ib->count, src, pool, referenced); });
  } catch (const Error& e) {
    throw Error(std::string(call) + ": " + e.what());
  }
  return src;
}

PrimitiveClass primitive_class(Topology mode) {
  switch (mode) {
    case Topology::points: return PrimitiveClass::points;
    case Topology::lines:
    case Topology::line_strip:
    case Topology::line_loop:
    case Topology::lines_adjacency:
    case Topology::line_strip_adjacency: return PrimitiveClass::lines;
    default: return PrimitiveClass::triangles;
  }
}

int vertices_per_primitive(Topology mode, bool adjacency) {
  if (adjacency && (mode == Topology::lines_adjacency || mode == Topology::line_strip_adjacency)) return 4;
  if (adjacency && (mode == Topology::triangles_adjacency || mode == Topology::triangle_strip_adjacency)) return 6;
  switch (primitive_class(mode)) {
    case PrimitiveClass::points: return 1;
    case PrimitiveClass::lines: return 2;
    default: return 3;
  }
}

namespace {

// Primitives of one run of vertices (between restarts), appended to `out`. `r` holds the
// run's vertex ids, n of them.
void assemble_run(Topology mode, bool adj, const uint32_t* r, size_t n, std::vector<uint32_t>& out) {
  auto put = [&](std::initializer_list<uint32_t> v) { out.insert(out.end(), v); };
  switch (mode) {
    case Topology::points:
      out.insert(out.end(), r, r + n);
      break;
    case Topology::lines:
      for (size_t i = 0; i + 1 < n; i += 2) put({r[i], r[i + 1]});
      break;
    case Topology::line_strip:
      for (size_t i = 0; i + 1 < n; ++i) put({r[i], r[i + 1]});
      break;
    case Topology::line_loop:
      for (size_t i = 0; i + 1 < n; ++i) put({r[i], r[i + 1]});
      if (n >= 2) put({r[n - 1], r[0]});
      break;
    case Topology::triangles:
      for (size_t i = 0; i + 2 < n; i += 3) put({r[i], r[i + 1], r[i + 2]});
      break;
    case Topology::triangle_strip:
      // Triangle k uses k, k+1, k+2; odd k swaps the first two (GL 4.5 §10.1.9).
      for (size_t k = 0; k + 2 < n; ++k) {
        if (k % 2 == 0) put({r[k], r[k + 1], r[k + 2]});
        else put({r[k + 1], r[k], r[k + 2]});
      }
      break;
    case Topology::triangle_fan:
      for (size_t k = 1; k + 1 < n; ++k) put({r[0], r[k], r[k + 1]});
      break;
    case Topology::lines_adjacency:
      // §10.1.12: segment 4i+1 -> 4i+2 (0-based), adjacent 4i and 4i+3.
      for (size_t i = 0; i + 3 < n; i += 4) {
        if (adj) put({r[i], r[i + 1], r[i + 2], r[i + 3]});
        else put({r[i + 1], r[i + 2]});
      }
      break;
    case Topology::line_strip_adjacency:
      // §10.1.11: n vertices give n - 3 segments i+1 -> i+2, adjacent i and i+3.
      for (size_t i = 0; i + 3 < n; ++i) {
        if (adj) put({r[i], r[i + 1], r[i + 2], r[i + 3]});
        else put({r[i + 1], r[i + 2]});
      }
      break;
    case Topology::triangles_adjacency:
      // §10.1.13: triangle 6i, 6i+2, 6i+4; 6i+1, 6i+3, 6i+5 opposite its edges.
      for (size_t i = 0; i + 5 < n; i += 6) {
        if (adj) out.insert(out.end(), r + i, r + i + 6);
        else put({r[i], r[i + 2], r[i + 4]});
      }
      break;
    case Topology::triangle_strip_adjacency: {
      // §10.1.14 (table 10.2, 1-based vertex numbers there, 0-based here): 2(m+2)+k
      // vertices, k in {0, 1}, make m triangles from the even vertices; odd vertices are
      // adjacent. Delivered as (1st, adj 1-2, 2nd, adj 2-3, 3rd, adj 3-1).
      if (n < 6) break;
      const size_t m = (n - 4) / 2;
      for (size_t i = 0; i < m; ++i) {
        size_t t0, t1, t2, a0, a1, a2;  // 1-based as in the table
        if (m == 1) {
          t0 = 1; t1 = 3; t2 = 5; a0 = 2; a1 = 6; a2 = 4;
        } else if (i == 0) {
          t0 = 1; t1 = 3; t2 = 5; a0 = 2; a1 = 7; a2 = 4;
        } else if (i == m - 1) {
          if (i % 2) { t0 = 2 * i + 3; t1 = 2 * i + 1; t2 = 2 * i + 5; a0 = 2 * i - 1; a1 = 2 * i + 4; a2 = 2 * i + 6; }
          else       { t0 = 2 * i + 1; t1 = 2 * i + 3; t2 = 2 * i + 5; a0 = 2 * i - 1; a1 = 2 * i + 6; a2 = 2 * i + 4; }
        } else {
          if (i % 2) { t0 = 2 * i + 3; t1 = 2 * i + 1; t2 = 2 * i + 5; a0 = 2 * i - 1; a1 = 2 * i + 4; a2 = 2 * i + 7; }
          else       { t0 = 2 * i + 1; t1 = 2 * i + 3; t2 = 2 * i + 5; a0 = 2 * i - 1; a1 = 2 * i + 7; a2 = 2 * i + 4; }
        }
        if (adj) put({r[t0 - 1], r[a0 - 1], r[t1 - 1], r[a1 - 1], r[t2 - 1], r[a2 - 1]});
        else put({r[t0 - 1], r[t1 - 1], r[t2 - 1]});
      }
      break;
    }
  }
}

// Whether the primitives are the index buffer as it stands (assemble_primitives).
bool in_place(Topology mode, bool adjacency, const VertexSource& src) {
  if (!src.indices || src.restart || src.indices->type != IndexType::u32) return false;
  switch (mode) {
    case Topology::points:
    case Topology::lines:
    case Topology::triangles: return true;
    case Topology::lines_adjacency:
    case Topology::triangles_adjacency: return adjacency;
    default: return false;
  }
}

}  // namespace

std::span<const uint32_t> assemble_primitives(Topology mode, bool adjacency, const VertexSource& src,
                                              std::vector<uint32_t>& out, std::vector<uint32_t>& scratch) {
  if (in_place(mode, adjacency, src)) {
    const size_t n = src.size();  // less the indices of an incomplete primitive
    return {static_cast<const uint32_t*>(src.indices->data), n - n % vertices_per_primitive(mode, adjacency)};
  }
  out.clear();
  const size_t n = src.size();
  if (!src.indices) {
    // No index buffer, no restart: one run, read without copying.
    scratch.resize(n);
    for (size_t i = 0; i < n; ++i) scratch[i] = static_cast<uint32_t>(src.first + i);
    assemble_run(mode, adjacency, scratch.data(), n, out);
    return out;
  }
  scratch.clear();
  for (size_t i = 0; i < n; ++i) {
    const uint32_t v = src.at(i);
    if (src.restart && v == src.restart_value) {
      assemble_run(mode, adjacency, scratch.data(), scratch.size(), out);
      scratch.clear();
      continue;
    }
    scratch.push_back(v);
  }
  assemble_run(mode, adjacency, scratch.data(), scratch.size(), out);
  return out;
}

}  // namespace xh
