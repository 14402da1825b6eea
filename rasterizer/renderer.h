// The draw entry points: glDrawArrays / glDrawElements for a shader program (program.h)
// into a Framebuffer (raster.h). A draw runs to completion before it returns:
//
//   checks -> vertex stage -> primitive assembly, clipping, setup, binning -> tiles
//   (assembly.h)  (here)        (assembly.h, setup.h)                       (raster.h)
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
#include <span>
#include <vector>

#include "rasterizer/assembly.h"
#include "rasterizer/error.h"
#include "rasterizer/program.h"
#include "rasterizer/raster.h"
#include "rasterizer/setup.h"
#include "rasterizer/state.h"
#include "rasterizer/thread_pool.h"

namespace xh {

enum class ShadingPath : uint8_t { simd, scalar };
// Instruction set of the fast path's compiled code (the results are the same on all).
enum class Isa : uint8_t { automatic, generic, avx512 };

bool cpu_has_avx512();

// Counters of the last draw (also summed into Renderer::totals()).
struct DrawStats {
  uint64_t vertices_shaded = 0;
  uint64_t primitives_in = 0;
  uint64_t triangles_setup = 0;  // after clipping, culling and empty-box rejection
  uint64_t blocks = 0;
  uint64_t fragments = 0;
  uint64_t early_depth_rejects = 0;
  // Wall time of each phase, in seconds (the only numbers here that vary run to run).
  double seconds_vertex = 0, seconds_setup = 0, seconds_raster = 0;
};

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

  // glDrawElements(mode, indices.count, indices.type, indices.data)
  template <class P>
  void draw_elements(const DrawState& state, Framebuffer& fb, const P& program,
                     std::span<const attribs_t<P>> vertices, Topology mode,
                     const IndexBuffer& indices) {
    draw<P>("draw_elements", state, fb, program, vertices, mode, &indices, 0, 0);
  }

 private:
  // The checks of a draw that do not depend on the program. Throws xh::Error.
  void check_draw(const char* call, const DrawState& state, const Framebuffer& fb,
                  Topology mode, int outputs, int& width, int& height) const;
  // Assembly, clipping, setup and binning into chunks_ (non-template: positions only).
  void setup_phase(const DrawState& state, Topology mode, const VertexSource& src,
                   const SetupParams& sp);
  void finish_stats(size_t tiles);

  template <class P>
  void draw(const char* call, const DrawState& state, Framebuffer& fb, const P& program,
            std::span<const attribs_t<P>> vertices, Topology mode, const IndexBuffer* ib,
            size_t first, size_t count);
  template <class P> void vertex_stage(const P& program, const attribs_t<P>* vertices,
                                       const VertexSource& src, int stride);

  ThreadPool pool_;
  ShadingPath path_ = ShadingPath::simd;
  Isa isa_ = Isa::generic;
  std::vector<float> pt_;          // post-transform vertices
  std::vector<WinVertex> win_;     // the same, projected and snapped
  std::vector<uint8_t> referenced_;
  std::vector<uint32_t> tris_;     // assembled triangles (strips, fans, restart)
  std::vector<Chunk> chunks_;
  size_t num_chunks_ = 0;
  std::vector<RasterCounters> counters_;  // per tile
  std::vector<uint64_t> shaded_;          // vertices shaded per vertex chunk
  DrawStats last_;
};

namespace vertex_detail {

inline constexpr size_t kVertexChunk = 2048;

// Runs the vertex stage on up to 16 vertices `ids` and writes gl_Position and the
// varyings to the post-transform buffer.
template <class P, bool Scalar>
XH_INLINE void shade_vertices(const P& prog, const attribs_t<P>* verts, const uint32_t* ids,
                              int n, float* pt, int stride) {
  using A = typename P::template Attribs<vfloat>;
  using V = typename P::template Varyings<vfloat>;
  using Vs = typename P::template Varyings<float>;
  constexpr int KA = float_count<P::template Attribs>();
  constexpr int K = float_count<P::template Varyings>();
  if constexpr (Scalar) {
    for (int l = 0; l < n; ++l) {
      Vs out;
      tvec4<float> pos;
      prog.vertex(verts[ids[l]], out, pos);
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
        const float* src = reinterpret_cast<const float*>(&verts[ids[l < n ? l : 0]]);
        for (int c = 0; c < KA; ++c) ia[c].set(l, src[c]);
      }
    }
    V out;
    tvec4<vfloat> pos;
    prog.vertex(in, out, pos);
    const vfloat* ov = reinterpret_cast<const vfloat*>(&out);
    for (int l = 0; l < n; ++l) {
      float* dst = pt + static_cast<size_t>(ids[l]) * stride;
      dst[0] = pos.x[l]; dst[1] = pos.y[l]; dst[2] = pos.z[l]; dst[3] = pos.w[l];
      for (int k = 0; k < K; ++k) dst[4 + k] = ov[k][l];
    }
  }
}

// One chunk of the vertex id range [b, e): the referenced ids, 16 at a time.
template <class P, bool Scalar>
XH_INLINE uint64_t vertex_chunk_body(const P& prog, const attribs_t<P>* verts,
                                     const uint8_t* referenced, size_t b, size_t e, float* pt,
                                     int stride) {
  uint32_t ids[16];
  int n = 0;
  uint64_t shaded = 0;
  for (size_t v = b; v < e; ++v) {
    if (referenced && !referenced[v]) continue;
    ids[n++] = static_cast<uint32_t>(v);
    if (n == 16) {
      shade_vertices<P, Scalar>(prog, verts, ids, n, pt, stride);
      shaded += n;
      n = 0;
    }
  }
  if (n) shade_vertices<P, Scalar>(prog, verts, ids, n, pt, stride);
  return shaded + n;
}

template <class P, bool Scalar>
__attribute__((flatten)) uint64_t vertex_chunk_generic(const P& prog, const attribs_t<P>* verts,
                                                       const uint8_t* referenced, size_t b,
                                                       size_t e, float* pt, int stride) {
  return vertex_chunk_body<P, Scalar>(prog, verts, referenced, b, e, pt, stride);
}
template <class P, bool Scalar>
__attribute__((flatten, target("avx512f,avx512bw,avx512dq,avx512vl"))) uint64_t
vertex_chunk_avx512(const P& prog, const attribs_t<P>* verts, const uint8_t* referenced,
                    size_t b, size_t e, float* pt, int stride) {
  return vertex_chunk_body<P, Scalar>(prog, verts, referenced, b, e, pt, stride);
}

}  // namespace vertex_detail

template <class P>
void Renderer::vertex_stage(const P& program, const attribs_t<P>* vertices,
                            const VertexSource& src, int stride) {
  using namespace vertex_detail;
  const size_t lo = src.indices ? 0 : src.first;
  const size_t hi = src.indices ? src.vertex_count : src.first + src.count;
  const uint8_t* referenced = src.indices ? referenced_.data() : nullptr;
  const size_t chunks = (hi - lo + kVertexChunk - 1) / kVertexChunk;
  shaded_.assign(chunks, 0);
  float* pt = pt_.data();
  const bool scalar = path_ == ShadingPath::scalar;
  const bool wide = isa_ == Isa::avx512;
  pool_.parallel_for(chunks, [&](size_t c, int) {
    const size_t b = lo + c * kVertexChunk, e = std::min(hi, b + kVertexChunk);
    uint64_t n;
    if (scalar) n = vertex_chunk_generic<P, true>(program, vertices, referenced, b, e, pt, stride);
    else if (wide) n = vertex_chunk_avx512<P, false>(program, vertices, referenced, b, e, pt, stride);
    else n = vertex_chunk_generic<P, false>(program, vertices, referenced, b, e, pt, stride);
    shaded_[c] = n;
  });
  last_.vertices_shaded = 0;
  for (uint64_t n : shaded_) last_.vertices_shaded += n;
}

template <class P>
void Renderer::draw(const char* call, const DrawState& state, Framebuffer& fb, const P& program,
                    std::span<const attribs_t<P>> vertices, Topology mode, const IndexBuffer* ib,
                    size_t first, size_t count) {
  static_assert(check_float_struct<P::template Attribs>());
  static_assert(check_float_struct<P::template Varyings>());
  constexpr int K = float_count<P::template Varyings>();
  constexpr int N = program_outputs<P>();
  static_assert(N >= 1 && N <= kMaxDrawBuffers, "outputs must be 1..8 (GL_MAX_DRAW_BUFFERS)");
  last_ = DrawStats{};

  int width = 0, height = 0;
  check_draw(call, state, fb, mode, N, width, height);
  const VertexSource src =
      make_vertex_source(call, state, ib, first, count, vertices.size(), pool_, referenced_);
  if (src.size() == 0) return;

  const int stride = 4 + K;
  if (pt_.size() < vertices.size() * stride) pt_.resize(vertices.size() * stride);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  vertex_stage(program, vertices.data(), src, stride);
  const auto t1 = clock::now();

  const SetupParams sp = make_setup_params(state, width, height, stride);
  setup_phase(state, mode, src, sp);
  const auto t2 = clock::now();

  RasterJob job;
  job.state = &state;
  job.sp = &sp;
  job.fb = fb;
  job.depth_test = state.depth_test && fb.depth != nullptr;
  job.chunks = chunks_.data();
  job.num_chunks = num_chunks_;
  job.pt = pt_.data();
  const size_t tiles = static_cast<size_t>(sp.tiles_x) * sp.tiles_y;
  counters_.assign(tiles, RasterCounters{});
  job.counters = counters_.data();
  const bool scalar = path_ == ShadingPath::scalar;
  const bool wide = isa_ == Isa::avx512;
  pool_.parallel_for(tiles, [&](size_t tile, int) {
    using namespace raster_detail;
    if (scalar) raster_tile_generic<P, true>(job, program, static_cast<int>(tile));
    else if (wide) raster_tile_avx512<P, false>(job, program, static_cast<int>(tile));
    else raster_tile_generic<P, false>(job, program, static_cast<int>(tile));
  });
  const auto t3 = clock::now();
  last_.seconds_vertex = std::chrono::duration<double>(t1 - t0).count();
  last_.seconds_setup = std::chrono::duration<double>(t2 - t1).count();
  last_.seconds_raster = std::chrono::duration<double>(t3 - t2).count();
  finish_stats(tiles);
}

}  // namespace xh
