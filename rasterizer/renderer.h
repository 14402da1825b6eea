// The draw entry points: glDrawArrays / glDrawElements for a shader program (program.h)
// into a Framebuffer (raster.h). A draw runs to completion before it returns:
//
//   checks -> vertex stage -> assembly -> [geometry stage] -> clipping, setup, binning -> tiles
//   (assembly.h)  (here)     (assembly.h)      (here)         (setup.h)                (raster.h)
//
// Each phase is parallel over fixed pieces of work (vertex chunks, primitive chunks,
// tiles) on a persistent pool, and merges its results in piece order: the image is the
// same for any thread count, run after run.
//
// Two shading paths: ShadingPath::simd (default) runs the program's stages 16 lanes at
// a time (T = vfloat); ShadingPath::scalar runs them one vertex / fragment at a time
// (T = float), the reference. Everything else is shared, and both give identical bytes.
#pragma once

#include <chrono>
#include <cstring>
#include <optional>
#include <span>
#include <vector>

#include "rasterizer/assembly.h"
#include "rasterizer/error.h"
#include "rasterizer/program.h"
#include "rasterizer/raster.h"
#include "rasterizer/setup.h"
#include "rasterizer/state.h"
#include "rasterizer/thread_pool.h"
#include "rasterizer/trace.h"
#include "rasterizer/vertex_arrays.h"

namespace xh {

enum class ShadingPath : uint8_t { simd, scalar };
// Instruction set of the fast path's compiled code (the results are the same on all).
enum class Isa : uint8_t { automatic, generic, avx512 };

// Counters of the last draw (also summed into Renderer::totals()).
struct DrawStats {
  uint64_t vertices_shaded = 0;
  uint64_t primitives_in = 0;
  uint64_t geometry_invocations = 0;
  uint64_t geometry_vertices = 0;          // emitted (within max_vertices)
  uint64_t geometry_vertices_ignored = 0;  // emitted beyond max_vertices
  uint64_t primitives_out = 0;             // after the geometry stage (= primitives_in without)
  // Clipping and culling (setup.h): primitives dropped whole by clipping, cut into pieces
  // by it, culled by facing, and with no area or no pixel centre to cover in the render
  // area (setup.h: exact for small boxes, by the box otherwise).
  uint64_t primitives_clipped_away = 0;
  uint64_t primitives_clipped = 0;
  uint64_t primitives_culled = 0;
  uint64_t primitives_empty = 0;
  uint64_t primitives_setup = 0;  // records after clipping, culling and empty rejection
  uint64_t blocks = 0;
  uint64_t fragments = 0;            // fragment stage invocations for covered samples
  uint64_t helper_fragments = 0;     // helper lanes of the covered 2x2 quads (raster.h)
  uint64_t early_depth_rejects = 0;  // before the fragment stage
  uint64_t fragments_discarded = 0;
  uint64_t late_depth_rejects = 0;   // after the fragment stage (programs that discard or write depth)
  uint64_t fragments_written = 0;    // passed every test: merged into the framebuffer
  // Wall time of each phase, in seconds (the only numbers here that vary run to run).
  double seconds_vertex = 0, seconds_geometry = 0, seconds_setup = 0, seconds_raster = 0;
};

// Sums b's counters and times into a (a pass drawn in several draws).
DrawStats& operator+=(DrawStats& a, const DrawStats& b);

namespace vertex_detail {
// Where the AVX-512 vertex stage projects the vertices it shades (project_lanes), while
// it still holds their positions: the projection pass read every position back from the
// post-transform buffer, which the stage streams out to memory (stream_run_avx512). Null
// win: setup projects them.
struct Projection {
  const SetupParams* sp = nullptr;
  WinVertex* win = nullptr;
};
}  // namespace vertex_detail

class Renderer {
 public:
  // threads: total workers including the caller; 0 = the machine's hardware threads.
  explicit Renderer(int threads = 0);

  int threads() const { return pool_.size(); }
  void set_shading_path(ShadingPath p) { path_ = p; }
  ShadingPath shading_path() const { return path_; }
  // Throws xh::Error when asked for avx512 on a machine without it.
  void set_isa(Isa isa);
  Isa isa() const { return isa_; }  // never automatic: what runs

  const DrawStats& last_draw() const { return last_; }

  // Runs f(item, worker) for every item in [0, count) on the draws' threads (thread_pool.h),
  // for a frame's own per-vertex work such as filling its vertex buffer.
  template <class F> void parallel_for(size_t count, F&& f) { pool_.parallel_for(count, std::forward<F>(f)); }

  // Traces the draws that follow into *t (trace.h) until set_trace(nullptr). The trace's
  // maps are sized to the first traced draw's framebuffer; later draws into another size
  // are refused (xh::Error). Traced draws shade on the reference path (the same bytes,
  // slower): the fast path carries no trace hooks.
  void set_trace(DrawTrace* t) { trace_ = t; }

  // glClearBuffer* on the pool: bands of rows in parallel (same bytes as Texture::clear).
  void clear(Texture& t, const glm::vec4& color);
  void clear_uint(Texture& t, uint32_t value);
  void clear_depth(Texture& t, float depth);

  // glDrawArrays(mode, first, count)
  template <class P>
  void draw_arrays(const DrawState& state, Framebuffer& fb, const P& program,
                   std::span<const attribs_t<P>> vertices, Topology mode, size_t first,
                   size_t count) {
    draw<P>("draw_arrays", state, fb, program, vertices, mode, nullptr, first, count);
  }

  // A post pass (program.h): the program's fragment stage over the whole viewport, through
  // the same tiles and threads, drawn as one triangle covering it (no seam).
  // state.textures should name the textures it samples, for the feedback-loop check.
  template <class Post>
  void post(const DrawState& state, Framebuffer& fb, const Post& program) {
    using A = typename PostPass<Post>::template Attribs<float>;
    // (-1,-1), (3,-1), (-1,3) in clip space; texCoord is 0 and 1 at the viewport's edges.
    A v[3];
    v[0].position = tvec4<float>(-1.0f, -1.0f, 0.0f, 1.0f);
    v[0].texCoord = tvec2<float>(0.0f, 0.0f);
    v[1].position = tvec4<float>(3.0f, -1.0f, 0.0f, 1.0f);
    v[1].texCoord = tvec2<float>(2.0f, 0.0f);
    v[2].position = tvec4<float>(-1.0f, 3.0f, 0.0f, 1.0f);
    v[2].texCoord = tvec2<float>(0.0f, 2.0f);
    PostPass<Post> pass;
    std::optional<Post> prepared;  // the post program's own prepare(): PostPass has none
    pass.post = &prepared_program(program, prepared);
    DrawState s = state;
    s.cull = CullFace::none;
    draw<PostPass<Post>>("post", s, fb, pass, std::span<const A>(v, 3), Topology::triangles, nullptr, 0, 3);
  }

  // glDrawElements(mode, indices.count, indices.type, indices.data)
  template <class P>
  void draw_elements(const DrawState& state, Framebuffer& fb, const P& program,
                     std::span<const attribs_t<P>> vertices, Topology mode,
                     const IndexBuffer& indices) {
    draw<P>("draw_elements", state, fb, program, vertices, mode, &indices, 0, 0);
  }
  // The same two draws with the attributes in separate arrays or constant (vertex_arrays.h):
  // the same bytes as from an interleaved array of the same values.
  template <class P>
  void draw_arrays(const DrawState& state, Framebuffer& fb, const P& program,
                   const VertexArrays<attribs_t<P>>& vertices, Topology mode, size_t first, size_t count) {
    draw<P>("draw_arrays", state, fb, program, vertices, mode, nullptr, first, count);
  }
  template <class P>
  void draw_elements(const DrawState& state, Framebuffer& fb, const P& program,
                     const VertexArrays<attribs_t<P>>& vertices, Topology mode, const IndexBuffer& indices) {
    draw<P>("draw_elements", state, fb, program, vertices, mode, &indices, 0, 0);
  }

 private:
  // The checks of a draw that do not depend on the program. Throws xh::Error.
  void check_draw(const char* call, const DrawState& state, const Framebuffer& fb,
                  Topology mode, int outputs, int& width, int& height) const;
  // The primitives setup reads: `count` primitives of class `cls`, as vertex ids in
  // `verts` (or, when null, triangles straight from `src`), ids in `ids` (or, when
  // null, the primitive's position).
  struct PrimitiveList {
    PrimitiveClass cls = PrimitiveClass::triangles;
    size_t count = 0;
    const uint32_t* verts = nullptr;
    const VertexSource* src = nullptr;
    const uint32_t* ids = nullptr;
  };
  // Projection of vertices [vlo, vhi) of `pt` (unless the vertex stage did it:
  // `projected`), then clipping, setup and binning into chunks_ (non-template: positions
  // only).
  void setup_phase(const PrimitiveList& prims, const float* pt, size_t vlo, size_t vhi,
                   const SetupParams& sp, bool projected);
  // Geometry output of all chunks, concatenated in chunk order into gpt_, gprims_, gids_.
  void gather_geometry(size_t chunks, int stride, int per_prim);
  void finish_stats(size_t tiles);
  // Primitives per chunk of the geometry stage and of setup.
  size_t primitives_per_chunk(size_t prims) const;

  // Vertices: std::span<const attribs_t<P>> (one interleaved array) or
  // VertexArrays<attribs_t<P>>.
  template <class P, class Vertices>
  void draw(const char* call, const DrawState& state, Framebuffer& fb, const P& program,
            const Vertices& vertices, Topology mode, const IndexBuffer* ib, size_t first, size_t count);
  template <class P, class Vertices>
  void vertex_stage(const P& program, const Vertices& vertices, const VertexSource& src, int stride,
                    const vertex_detail::Projection& proj);
  template <class P> void geometry_stage(const P& program, const uint32_t* ids, size_t prims, int stride);

  ThreadPool pool_;
  ShadingPath path_ = ShadingPath::simd;
  Isa isa_ = Isa::generic;
  std::vector<float, CacheAligned<float>> pt_;  // post-transform vertices (aligned: stream_run_avx512)
  std::vector<WinVertex> win_;     // the same, projected and snapped
  std::vector<uint8_t> referenced_;
  std::vector<uint32_t> prims_;    // assembled primitives (where they are not the indices themselves)
  std::vector<uint32_t> scratch_;
  std::vector<GeometrySink> sinks_;  // geometry stage output per primitive chunk
  std::vector<size_t> sink_vert_offset_, sink_prim_offset_;
  std::vector<float> gpt_;           // geometry stage output vertices
  std::vector<uint32_t> gprims_, gids_;
  std::vector<Chunk> chunks_;
  size_t num_chunks_ = 0;
  std::vector<RasterCounters> counters_;  // per tile
  std::vector<uint64_t> shaded_;          // vertices shaded per vertex chunk
  DrawStats last_;
  DrawTrace* trace_ = nullptr;
  // What a traced draw keeps beyond the tile loop's maps (renderer.cpp).
  void trace_begin(int width, int height, int vertex_stride, size_t vertices, const char* vdecl, const char* fdecl);
  void trace_vertices(const VertexSource& src, int stride);
  void trace_geometry(int stride, int per_prim);
};

namespace vertex_detail {

inline constexpr size_t kVertexChunk = 1024;  // the teapot's 5.4k vertices: six chunks

// VertexArrays' attributes of up to 16 vertices, staged as an interleaved array of 16
// (lane l: vertex ids[l]; idle lanes repeat the first vertex) for shade_vertices to read as
// it reads one. Its constants are written once (first()), and each group copies only the
// arrays, with the float count of each a constant of the copy loop: read attribute by
// attribute and lane by lane with run-time counts, the 1M-triangle torus's vertex stage
// took 2.9 ms instead of 1.5 (2 threads).
template <class A>
struct StagedVertices {
  static constexpr int kFloats = VertexArrays<A>::kFloats;
  alignas(64) float lane[16][kFloats];
  static constexpr uint32_t kLanes[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  XH_INLINE void first(const VertexArrays<A>& va) {
    for (int l = 0; l < 16; ++l) {
      for (int c = 0; c < kFloats; ++c) lane[l][c] = va.current(c);
    }
  }
  // F: the array's float count, or 0 for a count known only at run time (members of more
  // than four floats).
  template <int F>
  XH_INLINE void copy(const typename VertexArrays<A>::Array& ar, const uint32_t* ids, int n) {
    const size_t floats = F ? size_t(F) : static_cast<size_t>(ar.floats);
    for (int l = 0; l < 16; ++l) {
      const float* src = ar.data + static_cast<size_t>(ids[l < n ? l : 0]) * floats;
      float* dst = lane[l] + ar.first;
      for (size_t c = 0; c < floats; ++c) dst[c] = src[c];
    }
  }
  XH_INLINE void stage(const VertexArrays<A>& va, const uint32_t* ids, int n) {
    for (int a = 0; a < va.arrays(); ++a) {
      const typename VertexArrays<A>::Array& ar = va.array_at(a);
      switch (ar.floats) {
        case 1: copy<1>(ar, ids, n); break;
        case 2: copy<2>(ar, ids, n); break;
        case 3: copy<3>(ar, ids, n); break;
        case 4: copy<4>(ar, ids, n); break;
        default: copy<0>(ar, ids, n);
      }
    }
  }
  const A* vertices() const { return reinterpret_cast<const A*>(lane); }
};

// Lane l of the rows r[0 .. 15] as one vector each: out[l] element c = r[c] lane l (a
// 16 x 16 transpose in four rounds of two-source shuffles: pairs of floats, pairs of
// 64-bit pairs, then 128-bit blocks twice).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void transpose16_avx512(const __m512 (&r)[16],
                                                                                            __m512 (&out)[16]) {
  // The masked forms with every lane set: the plain ones' undefined source draws GCC 12's
  // -Wmaybe-uninitialized from inside its header.
#define XH_UNPACKLO(a, b) _mm512_maskz_unpacklo_ps(0xFFFF, a, b)
#define XH_UNPACKHI(a, b) _mm512_maskz_unpackhi_ps(0xFFFF, a, b)
#define XH_BLOCKS(a, b, imm) _mm512_maskz_shuffle_f32x4(0xFFFF, a, b, imm)
  __m512 t[16], u[16];
  for (int i = 0; i < 8; ++i) {  // block q of t[2i]: r2i[4q], r2i+1[4q], r2i[4q+1], r2i+1[4q+1]
    t[2 * i] = XH_UNPACKLO(r[2 * i], r[2 * i + 1]);
    t[2 * i + 1] = XH_UNPACKHI(r[2 * i], r[2 * i + 1]);
  }
  for (int j = 0; j < 4; ++j) {  // block q of u[4j + m]: rows 4j ... 4j + 3 at lane 4q + m
    u[4 * j] = _mm512_shuffle_ps(t[4 * j], t[4 * j + 2], 0x44);
    u[4 * j + 1] = _mm512_shuffle_ps(t[4 * j], t[4 * j + 2], 0xEE);
    u[4 * j + 2] = _mm512_shuffle_ps(t[4 * j + 1], t[4 * j + 3], 0x44);
    u[4 * j + 3] = _mm512_shuffle_ps(t[4 * j + 1], t[4 * j + 3], 0xEE);
  }
  for (int m = 0; m < 4; ++m) {  // lane 4q + m: block q of u[m], u[4 + m], u[8 + m], u[12 + m]
    const __m512 v0 = XH_BLOCKS(u[m], u[4 + m], 0x88), v1 = XH_BLOCKS(u[m], u[4 + m], 0xDD);
    const __m512 w0 = XH_BLOCKS(u[8 + m], u[12 + m], 0x88);
    const __m512 w1 = XH_BLOCKS(u[8 + m], u[12 + m], 0xDD);
    out[m] = XH_BLOCKS(v0, w0, 0x88);
    out[4 + m] = XH_BLOCKS(v1, w1, 0x88);
    out[8 + m] = XH_BLOCKS(v0, w0, 0xDD);
    out[12 + m] = XH_BLOCKS(v1, w1, 0xDD);
  }
#undef XH_BLOCKS
#undef XH_UNPACKHI
#undef XH_UNPACKLO
}

// The first n lanes' records of S floats, from the rows f[0 .. S - 1]: lane l's to
// dst + ids[l] * stride, one masked store per 16 floats (rows 16 b ... 16 b + 15
// transposed at a time). Stored lane by lane, every float was read back from the spilled
// rows and inserted into a vector: 208 loads and inserts per 16 vertices of toon (13
// floats each).
template <int S>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void store_records_avx512(
    const vfloat* f, const uint32_t* ids, int n, float* dst, int stride) {
  for (int b = 0; b < S; b += 16) {
    const int F = S - b < 16 ? S - b : 16;  // the floats of this block
    __m512 r[16], out[16];
    for (int c = 0; c < 16; ++c) r[c] = c < F ? reinterpret_cast<__m512>(f[b + c].v) : _mm512_setzero_ps();
    transpose16_avx512(r, out);
    const __mmask16 keep = static_cast<__mmask16>((1u << F) - 1u);
    for (int l = 0; l < n; ++l) _mm512_mask_storeu_ps(dst + static_cast<size_t>(ids[l]) * stride + b, keep, out[l]);
  }
}

// The records of 16 consecutive vertices v0 ... v0 + 15 (v0 a multiple of 16), S floats
// each, from the rows f[0 .. S - 1]: S whole cache lines from pt + v0 S (pt 64-byte
// aligned), written with streaming stores. A dense mesh's post-transform buffer is far
// larger than the caches (26 MB for the 1M-triangle torus with toon), so every line that
// an ordinary store wrote was first read from memory, and then evicted before setup and
// the tiles read it: streamed, the vertex stage of that torus went 1.86 -> 1.25 ms on 2
// threads, and its frame 11.3 -> 10.8 ms at 512x512. The records are put together in a
// buffer on the stack first (store_records_avx512 into it, then whole lines out of it).
template <int S>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void stream_run_avx512(const vfloat* f,
                                                                                            uint32_t v0, float* pt) {
  static constexpr uint32_t kRun[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  alignas(64) float run[16 * S];
  store_records_avx512<S>(f, kRun, 16, run, S);
  float* dst = pt + static_cast<size_t>(v0) * S;
  for (int i = 0; i < S; ++i) _mm512_stream_ps(dst + 16 * i, _mm512_load_ps(run + 16 * i));
}
// Orders the streaming stores before what follows (they are weakly ordered, x86 SDM vol. 1
// §10.4.6.2): at the end of a vertex chunk, before the pool hands its output on.
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void store_fence_avx512() { _mm_sfence(); }

// Runs the vertex stage on the attributes `in` of up to 16 vertices `ids` (lane l: vertex
// ids[l]) and writes gl_Position and the varyings of the first n to the post-transform
// buffer; the AVX-512 copy (Wide) each vertex's record whole (store_records_avx512), or a
// run of 16 with streaming stores (stream_run_avx512).
template <class P, bool Wide>
XH_INLINE void shade_lanes(const P& prog, const typename P::template Attribs<vfloat>& in, const uint32_t* ids, int n,
                           float* pt, int stride, const Projection& proj) {
  using V = typename P::template Varyings<vfloat>;
  constexpr int K = float_count<P::template Varyings>();
  V out;
  tvec4<vfloat> pos;
  prog.vertex(in, out, pos);
  const vfloat* ov = reinterpret_cast<const vfloat*>(&out);
  if constexpr (Wide) {
    vfloat f[4 + K];  // the record's floats in order: gl_Position, then the varyings
    f[0] = pos.x;
    f[1] = pos.y;
    f[2] = pos.z;
    f[3] = pos.w;
    for (int k = 0; k < K; ++k) f[4 + k] = ov[k];
    if (proj.win) {
      alignas(64) float clip[4][16];
      for (int c = 0; c < 4; ++c) std::memcpy(clip[c], &f[c].v, sizeof(clip[c]));
      project_lanes(clip, ids, n, *proj.sp, proj.win);
    }
    if (n == 16 && ids[15] - ids[0] == 15 && ids[0] % 16 == 0 && stride == 4 + K &&
        (reinterpret_cast<uintptr_t>(pt) & 63) == 0) {
      stream_run_avx512<4 + K>(f, ids[0], pt);
      return;
    }
    store_records_avx512<4 + K>(f, ids, n, pt, stride);
  } else {
    for (int l = 0; l < n; ++l) {
      float* dst = pt + static_cast<size_t>(ids[l]) * stride;
      dst[0] = pos.x[l]; dst[1] = pos.y[l]; dst[2] = pos.z[l]; dst[3] = pos.w[l];
      for (int k = 0; k < K; ++k) dst[4 + k] = ov[k][l];
    }
  }
}

// Lanes of F-float elements: out[j] lane l = src[l F + j] for the 16 elements from src,
// read as F whole vectors and spread with two-source permutes (vpermt2ps), instead of 16 F
// scalar loads and lane inserts. Written with the intrinsics: GCC 12 turned the same
// __builtin_shuffle of three vectors back into 48 scalar loads and inserts, and its first
// load held 16% of the 1M-triangle torus's vertex stage.
template <int F>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void deinterleave_avx512(const float* src,
                                                                                              vfloat* out) {
  static_assert(F >= 1 && F <= 4);
  __m512 a[F];
  for (int i = 0; i < F; ++i) a[i] = _mm512_loadu_ps(src + 16 * i);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int j = 0; j < F; ++j) {
    __m512 v = a[0];
    if constexpr (F > 1) {
      // Element idx = l F + j of the 16 F: below 32 from a[0], a[1]; from 32 on from a[2]
      // and a[3], at idx - 32 (the permutes take the index mod 32).
      const __m512i idx = _mm512_add_epi32(_mm512_mullo_epi32(lane, _mm512_set1_epi32(F)), _mm512_set1_epi32(j));
      v = _mm512_permutex2var_ps(a[0], idx, a[1]);
      if constexpr (F > 2) {
        const __mmask16 high = _mm512_cmpge_epi32_mask(idx, _mm512_set1_epi32(32));
        v = _mm512_mask_blend_ps(high, v, _mm512_permutex2var_ps(a[2], idx, a[F - 1]));
      }
    }
    out[j] = vfloat(reinterpret_cast<simd_detail::v16f>(v));
  }
}

// The attributes of the 16 consecutive vertices v0 ... v0 + 15, as lanes: each array's
// elements read whole (deinterleave), the constants from `konst` (one vector per float,
// with the current value's bits in every lane). A dense mesh's vertices are nearly all
// referenced, so nearly every group is such a run: the per-lane copies into
// StagedVertices and then into lanes were half of the 1M-triangle torus's vertex stage.
// Each array is read kRunsAhead groups ahead too (request_lines): the attributes of a dense
// mesh come from memory (12 MB for the 1M-triangle torus, between frames that move some
// 90 MB), and half of that torus's vertex-stage samples sat on the first load of each
// group. Toon at 512x512, 2 threads: vertex stage 2.09-2.35 -> 1.49-1.54 ms (2 to 12
// groups ahead all alike), frame 11.3-12.0 -> 10.6-11.1 ms.
inline constexpr int kRunsAhead = 6;
template <class A>
XH_INLINE void consecutive_lanes(const VertexArrays<A>& va, const vfloat* konst, uint32_t v0, vfloat* ia) {
  constexpr int KA = VertexArrays<A>::kFloats;
  for (int c = 0; c < KA; ++c) ia[c] = konst[c];
  for (int a = 0; a < va.arrays(); ++a) {
    const typename VertexArrays<A>::Array& ar = va.array_at(a);
    const float* src = ar.data + static_cast<size_t>(v0) * static_cast<size_t>(ar.floats);
    // A group's elements are 64 F bytes (F cache lines); those kRunsAhead groups on are
    // requested now (addresses as integers: past the array's end near its last group).
    const uintptr_t ahead = reinterpret_cast<uintptr_t>(src) + uintptr_t(kRunsAhead) * 64 * uintptr_t(ar.floats);
    raster_detail::request_lines<false>(ahead, ahead + 64 * uintptr_t(ar.floats) - 1);
    switch (ar.floats) {
      case 1: deinterleave_avx512<1>(src, ia + ar.first); break;
      case 2: deinterleave_avx512<2>(src, ia + ar.first); break;
      case 3: deinterleave_avx512<3>(src, ia + ar.first); break;
      case 4: deinterleave_avx512<4>(src, ia + ar.first); break;
      default:
        for (int l = 0; l < 16; ++l) {
          for (int c = 0; c < ar.floats; ++c) ia[ar.first + c].set(l, src[l * ar.floats + c]);
        }
    }
  }
}

// Runs the vertex stage on up to 16 vertices `ids` and writes gl_Position and the
// varyings to the post-transform buffer. Lane l's attributes are verts[in[l]] (in = ids
// for an interleaved array; 0 ... 15 for StagedVertices).
template <class P, bool Scalar, bool Wide>
XH_INLINE void shade_vertices(const P& prog, const attribs_t<P>* verts, const uint32_t* in_ids,
                              const uint32_t* ids, int n, float* pt, int stride, const Projection& proj) {
  using A = typename P::template Attribs<vfloat>;
  using Vs = typename P::template Varyings<float>;
  constexpr int KA = float_count<P::template Attribs>();
  constexpr int K = float_count<P::template Varyings>();
  if constexpr (Scalar) {
    for (int l = 0; l < n; ++l) {
      Vs out;
      tvec4<float> pos;
      prog.vertex(verts[in_ids[l]], out, pos);
      float* dst = pt + static_cast<size_t>(ids[l]) * stride;
      dst[0] = pos.x; dst[1] = pos.y; dst[2] = pos.z; dst[3] = pos.w;
      if constexpr (K > 0) std::memcpy(dst + 4, &out, sizeof(float) * K);
    }
  } else {
    A in;
    if constexpr (KA > 0) {
      vfloat* ia = reinterpret_cast<vfloat*>(&in);
      for (int l = 0; l < 16; ++l) {
        // Idle lanes repeat the first vertex: no garbage reaches the shader.
        const float* src = reinterpret_cast<const float*>(&verts[in_ids[l < n ? l : 0]]);
        for (int c = 0; c < KA; ++c) ia[c].set(l, src[c]);
      }
    }
    shade_lanes<P, Wide>(prog, in, ids, n, pt, stride, proj);
  }
}

// shade_vertices of the group `ids`, from an interleaved array or, staged, from VertexArrays.
template <class P, bool Scalar, bool Wide>
XH_INLINE void shade_group(const P& prog, const attribs_t<P>* verts, StagedVertices<attribs_t<P>>&,
                           const uint32_t* ids, int n, float* pt, int stride, const Projection& proj) {
  shade_vertices<P, Scalar, Wide>(prog, verts, ids, ids, n, pt, stride, proj);
}
template <class P, bool Scalar, bool Wide>
XH_INLINE void shade_group(const P& prog, const VertexArrays<attribs_t<P>>& va, StagedVertices<attribs_t<P>>& stage,
                           const uint32_t* ids, int n, float* pt, int stride, const Projection& proj) {
  stage.stage(va, ids, n);
  shade_vertices<P, Scalar, Wide>(prog, stage.vertices(), StagedVertices<attribs_t<P>>::kLanes, ids, n, pt, stride,
                                  proj);
}

// One chunk of the vertex id range [b, e): the referenced ids, 16 at a time. `Wide`: the
// AVX-512 copy, where a group of 16 consecutive vertices from VertexArrays is read with
// whole-vector loads (consecutive_lanes); the same lane values, so the same bits.
template <class P, bool Scalar, bool Wide, class Src>
XH_INLINE uint64_t vertex_chunk_body(const P& prog, const Src& verts,
                                     const uint8_t* referenced, size_t b, size_t e, float* pt,
                                     int stride, const Projection& proj) {
  using A = attribs_t<P>;
  constexpr bool kRuns = Wide && !Scalar && std::is_same_v<Src, VertexArrays<A>>;
  [[maybe_unused]] StagedVertices<A> stage;  // VertexArrays only
  [[maybe_unused]] vfloat konst[kRuns ? VertexArrays<A>::kFloats : 1];
  if constexpr (std::is_same_v<Src, VertexArrays<A>>) stage.first(verts);
  if constexpr (kRuns) {
    for (int c = 0; c < VertexArrays<A>::kFloats; ++c) {
      for (int l = 0; l < 16; ++l) konst[c].set(l, verts.current(c));  // the bits as they are (no +0)
    }
  }
  uint32_t ids[16];
  int n = 0;
  uint64_t shaded = 0;
  for (size_t v = b; v < e; ++v) {
    if (referenced && !referenced[v]) continue;
    ids[n++] = static_cast<uint32_t>(v);
    if (n == 16) {
      if constexpr (kRuns) {
        if (ids[15] - ids[0] == 15) {  // ascending ids: 16 consecutive vertices
          typename P::template Attribs<vfloat> in;
          consecutive_lanes(verts, konst, ids[0], reinterpret_cast<vfloat*>(&in));
          shade_lanes<P, true>(prog, in, ids, 16, pt, stride, proj);
          shaded += n;
          n = 0;
          continue;
        }
      }
      shade_group<P, Scalar, Wide>(prog, verts, stage, ids, n, pt, stride, proj);
      shaded += n;
      n = 0;
    }
  }
  if (n) shade_group<P, Scalar, Wide>(prog, verts, stage, ids, n, pt, stride, proj);
  if constexpr (Wide) store_fence_avx512();
  return shaded + n;
}

template <class P, bool Scalar, class Src>
XH_FLATTEN uint64_t vertex_chunk_generic(const P& prog, const Src& verts, const uint8_t* referenced, size_t b,
                                         size_t e, float* pt, int stride) {
  return vertex_chunk_body<P, Scalar, false, Src>(prog, verts, referenced, b, e, pt, stride, Projection{});
}
template <class P, bool Scalar, class Src>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN uint64_t
vertex_chunk_avx512(const P& prog, const Src& verts, const uint8_t* referenced, size_t b, size_t e, float* pt,
                    int stride, const Projection& proj) {
  return vertex_chunk_body<P, Scalar, true, Src>(prog, verts, referenced, b, e, pt, stride, proj);
}

}  // namespace vertex_detail

template <class P, class Vertices>
void Renderer::vertex_stage(const P& program, const Vertices& vertices, const VertexSource& src, int stride,
                            const vertex_detail::Projection& proj) {
  using namespace vertex_detail;
  const size_t lo = src.indices ? 0 : src.first;
  const size_t hi = src.indices ? src.vertex_count : src.first + src.count;
  const uint8_t* referenced = src.indices ? referenced_.data() : nullptr;
  const size_t chunks = (hi - lo + kVertexChunk - 1) / kVertexChunk;
  shaded_.assign(chunks, 0);
  float* pt = pt_.data();
  const bool scalar = path_ == ShadingPath::scalar;
  const bool wide = isa_ == Isa::avx512;
  auto run = [&](const auto& in) {  // an interleaved array's pointer, or VertexArrays
    using Src = std::decay_t<decltype(in)>;
    pool_.parallel_for(chunks, [&](size_t c, int) {
      const size_t b = lo + c * kVertexChunk, e = std::min(hi, b + kVertexChunk);
      uint64_t n;
      if (scalar) n = vertex_chunk_generic<P, true, Src>(program, in, referenced, b, e, pt, stride);
      else if (wide) n = vertex_chunk_avx512<P, false, Src>(program, in, referenced, b, e, pt, stride, proj);
      else n = vertex_chunk_generic<P, false, Src>(program, in, referenced, b, e, pt, stride);
      shaded_[c] = n;
    });
  };
  if constexpr (std::is_same_v<Vertices, VertexArrays<attribs_t<P>>>) run(vertices);
  else run(vertices.data());
  last_.vertices_shaded = 0;
  for (uint64_t n : shaded_) last_.vertices_shaded += n;
}

template <class P>
void Renderer::geometry_stage(const P& program, const uint32_t* ids, size_t prims, int stride) {
  constexpr int NI = geometry_in_vertices(P::geometry_in);
  constexpr int KG = float_count<fragment_in<P>::template type>();
  using V = typename P::template Varyings<float>;
  using GV = fragment_varyings_t<P, float>;
  constexpr int K = float_count<P::template Varyings>();
  static_assert(P::max_vertices >= 1 && P::max_vertices <= kMaxGeometryOutputVertices,
                "max_vertices must be 1..GL_MAX_GEOMETRY_OUTPUT_VERTICES");
  const size_t per_chunk = primitives_per_chunk(prims);
  const size_t chunks = (prims + per_chunk - 1) / per_chunk;
  if (sinks_.size() < chunks) sinks_.resize(chunks);
  const float* pt = pt_.data();
  pool_.parallel_for(chunks, [&](size_t c, int) {
    GeometrySink& sink = sinks_[c];
    sink.clear();
    const size_t b = c * per_chunk, e = std::min(prims, b + per_chunk);
    GeometryInputs<V, NI> in;
    for (size_t p = b; p < e; ++p) {
      for (int i = 0; i < NI; ++i) {
        const float* v = pt + static_cast<size_t>(ids[p * NI + i]) * stride;
        in.gl_in[i].gl_Position = tvec4<float>(v[0], v[1], v[2], v[3]);
        if constexpr (K > 0) std::memcpy(static_cast<void*>(&in.v[i]), v + 4, sizeof(float) * K);
      }
      in.gl_PrimitiveIDIn = static_cast<int>(p);
      GeometryOutputs<GV> out(sink, P::geometry_out, P::max_vertices, static_cast<int>(p));
      ++sink.invocations;
      program.geometry(in, out);
    }
  });
  gather_geometry(chunks, 4 + KG, geometry_out_vertices(P::geometry_out));
}

template <class P, class Vertices>
void Renderer::draw(const char* call, const DrawState& state, Framebuffer& fb, const P& given,
                    const Vertices& vertices, Topology mode, const IndexBuffer* ib, size_t first, size_t count) {
  static_assert(check_float_struct<P::template Attribs>());
  static_assert(check_float_struct<P::template Varyings>());
  static_assert(check_float_struct<fragment_in<P>::template type>());
  constexpr int K = float_count<P::template Varyings>();
  constexpr int KF = float_count<fragment_in<P>::template type>();
  constexpr int N = program_outputs<P>();
  static_assert(N >= 1 && N <= kMaxDrawBuffers, "outputs must be 1..8 (GL_MAX_DRAW_BUFFERS)");
  static_assert(program_varying_decl<P>()[0] == 0 || glsl_decl_floats(program_varying_decl<P>()) == K,
                "varying_decl must declare the Varyings' floats, in order");
  static_assert(program_fragment_decl<P>()[0] == 0 || glsl_decl_floats(program_fragment_decl<P>()) == KF,
                "geom_varying_decl must declare the GeomVaryings' floats, in order");
  constexpr bool gs = program_has_geometry<P>();
  last_ = DrawStats{};

  int width = 0, height = 0;
  check_draw(call, state, fb, mode, N, width, height);
  if constexpr (gs) {
    // GL 4.5 §11.3.4.1: the draw's mode must supply the geometry stage's input primitive.
    if (vertices_per_primitive(mode, true) != geometry_in_vertices(P::geometry_in)) {
      throw Error(std::string(call) + ": primitive mode " + std::to_string(static_cast<int>(mode)) +
                  " does not match the geometry stage's input primitive (GL_INVALID_OPERATION)");
    }
  }
  const VertexSource src =
      make_vertex_source(call, state, ib, first, count, vertices.size(), pool_, referenced_);
  if (src.size() == 0) return;
  // The program's uniform expressions (its optional prepare()), evaluated once, on the
  // draw's own copy: every stage below reads that copy.
  std::optional<P> prepared;
  const P& program = prepared_program(given, prepared);

  const int stride = 4 + K;
  if (pt_.size() < vertices.size() * stride) pt_.resize(vertices.size() * stride);
  size_t vlo = src.indices ? 0 : src.first;
  size_t vhi = src.indices ? src.vertex_count : src.first + src.count;
  SetupParams sp = make_setup_params(state, width, height, stride);
  sp.wide = isa_ == Isa::avx512;
  // Without a geometry stage, the AVX-512 vertex stage projects what it shades (Projection).
  const bool projected = !gs && sp.wide && path_ != ShadingPath::scalar;
  if (projected && win_.size() < vhi) win_.resize(vhi);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  vertex_stage(program, vertices, src, stride,
               projected ? vertex_detail::Projection{&sp, win_.data()} : vertex_detail::Projection{});
  const auto t1 = clock::now();
  if (trace_) {
    trace_begin(width, height, stride, vertices.size(), program_varying_decl<P>(), program_fragment_decl<P>());
    trace_vertices(src, stride);
  }

  PrimitiveList list;
  const float* pt = pt_.data();
  int out_stride = stride;
  if constexpr (gs) {
    const std::span<const uint32_t> in = assemble_primitives(mode, true, src, prims_, scratch_);
    const size_t n = in.size() / geometry_in_vertices(P::geometry_in);
    last_.primitives_in = n;
    geometry_stage(program, in.data(), n, stride);
    if (trace_) trace_geometry(4 + KF, geometry_out_vertices(P::geometry_out));
    list.cls = P::geometry_out == GeometryOut::points       ? PrimitiveClass::points
               : P::geometry_out == GeometryOut::line_strip ? PrimitiveClass::lines
                                                            : PrimitiveClass::triangles;
    list.count = gids_.size();
    list.verts = gprims_.data();
    list.ids = gids_.data();
    pt = gpt_.data();
    out_stride = 4 + KF;
    vlo = 0;
    vhi = gpt_.size() / out_stride;
  } else {
    list.cls = primitive_class(mode);
    if (mode == Topology::triangles && !src.restart) {
      list.count = src.size() / 3;  // read straight from the source
      list.src = &src;
    } else {
      const std::span<const uint32_t> in = assemble_primitives(mode, false, src, prims_, scratch_);
      list.count = in.size() / vertices_per_primitive(mode, false);
      list.verts = in.data();
    }
    last_.primitives_in = list.count;
  }
  last_.primitives_out = list.count;
  const auto t2 = clock::now();

  if constexpr (gs) {
    sp = make_setup_params(state, width, height, out_stride);
    sp.wide = isa_ == Isa::avx512;
  }
  setup_phase(list, pt, vlo, vhi, sp, projected);
  const auto t3 = clock::now();

  RasterJob job;
  job.state = &state;
  job.sp = &sp;
  job.fb = fb;
  job.depth_test = state.depth_test && fb.depth != nullptr;
  job.chunks = chunks_.data();
  job.num_chunks = num_chunks_;
  job.pt = pt;
  const size_t tiles = static_cast<size_t>(sp.tiles_x) * sp.tiles_y;
  counters_.assign(tiles, RasterCounters{});
  job.counters = counters_.data();
  job.trace = trace_;
  if (trace_) job.trace_draw = trace_->draws++;
  // A traced draw shades on the reference path, the one with the trace hooks (raster.h).
  const bool scalar = path_ == ShadingPath::scalar || trace_;
  const bool wide = isa_ == Isa::avx512;
  pool_.parallel_for(tiles, [&](size_t tile, int) {
    using namespace raster_detail;
    if (scalar) raster_tile_generic<P, true>(job, program, static_cast<int>(tile));
    else if (wide) raster_tile_avx512<P, false>(job, program, static_cast<int>(tile));
    else raster_tile_generic<P, false>(job, program, static_cast<int>(tile));
  });
  const auto t4 = clock::now();
  last_.seconds_vertex = std::chrono::duration<double>(t1 - t0).count();
  last_.seconds_geometry = std::chrono::duration<double>(t2 - t1).count();
  last_.seconds_setup = std::chrono::duration<double>(t3 - t2).count();
  last_.seconds_raster = std::chrono::duration<double>(t4 - t3).count();
  finish_stats(tiles);
}

}  // namespace xh
