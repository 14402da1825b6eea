// The program-independent parts of a draw (see renderer.h): checks, assembly, setup.
#include "rasterizer/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

namespace xh {

Renderer::Renderer(int threads) : pool_(threads) {
  isa_ = cpu_has_avx512() ? Isa::avx512 : Isa::generic;
}

void Renderer::set_isa(Isa isa) {
  if (isa == Isa::automatic) {
    isa_ = cpu_has_avx512() ? Isa::avx512 : Isa::generic;
  } else if (isa == Isa::avx512 && !cpu_has_avx512()) {
    throw Error("renderer: this processor has no AVX-512 (F, BW, DQ, VL)");
  } else {
    isa_ = isa;
  }
}

namespace {
constexpr int kClearBand = 64;  // rows per work item
template <class F> void clear_bands(ThreadPool& pool, const Texture& t, F f) {
  const int rows = t.storage_rows();
  pool.parallel_for((rows + kClearBand - 1) / kClearBand, [&](size_t i, int) {
    const int b = static_cast<int>(i) * kClearBand;
    f(b, std::min(rows, b + kClearBand));
  });
}

// 16 elements of an index list from idx, widened to 32 bits.
template <class I>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline __m512i load16_avx512(const I* idx) {
  // The masked forms with every lane set: the plain ones' undefined source draws GCC 12's
  // -Wuninitialized from inside its header.
  if constexpr (sizeof(I) == 4) return _mm512_loadu_si512(idx);
  else if constexpr (sizeof(I) == 2) return _mm512_maskz_cvtepu16_epi32(0xFFFF, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx)));
  else return _mm512_maskz_cvtepu8_epi32(0xFFFF, _mm_loadu_si128(reinterpret_cast<const __m128i*>(idx)));
}
constexpr size_t kGroupsAhead = 8;  // how far ahead corners_avx512 requests its indices
// The group of the 16 triangles p0 ... p0 + 15 of a list of separate triangles, corner k of
// triangle p at idx[3 p + k], gl_PrimitiveID p: its 48 indices read as three vectors and
// spread with two-source permutes (as the vertex stage's deinterleave_avx512), instead of
// 48 loads and stores one by one. The 1M-triangle torus (toon), setup on one thread at
// 512x512 10.5-11.1 -> 9.4-9.9 ms; on two 5.26-5.49 -> 4.74-4.98 ms, and 7.71-7.89 ->
// 7.22-7.40 ms at 1080p.
template <class I>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) void corners_avx512(const I* idx, size_t p0,
                                                                                  TriangleGroup& g) {
  const I* src = idx + 3 * p0;
  // The indices come from memory (those of the 1M-triangle torus, 12 MB, were last read
  // before the vertex stage): the group kGroupsAhead on is requested now (addresses as
  // integers: past the list's end near its last group). This function's share of that
  // torus's frame at 512x512 on one thread 2.5% -> 1.0%.
  const uintptr_t ahead = reinterpret_cast<uintptr_t>(src) + uintptr_t(kGroupsAhead) * 48 * sizeof(I);
  raster_detail::request_lines<false>(ahead, ahead + 48 * sizeof(I) - 1);
  const __m512i a0 = load16_avx512(src), a1 = load16_avx512(src + 16), a2 = load16_avx512(src + 32);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int k = 0; k < 3; ++k) {
    // Element 3 l + k of the 48: below 32 in a0, a1; from 32 on in a2, at 3 l + k - 32
    // (the permutes take the index mod 32).
    const __m512i at = _mm512_add_epi32(_mm512_mullo_epi32(lane, _mm512_set1_epi32(3)), _mm512_set1_epi32(k));
    const __mmask16 high = _mm512_cmpge_epi32_mask(at, _mm512_set1_epi32(32));
    const __m512i v = _mm512_mask_blend_epi32(high, _mm512_permutex2var_epi32(a0, at, a1),
                                              _mm512_permutex2var_epi32(a2, at, a2));
    _mm512_storeu_si512(g.r[k], v);
  }
  _mm512_storeu_si512(g.id, _mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int>(static_cast<uint32_t>(p0)))));
  g.n = kSetupGroup;
}
}  // namespace

void Renderer::clear(Texture& t, const glm::vec4& color) {
  t.clear(color, 0, 0);  // checks the format before any work
  clear_bands(pool_, t, [&](int b, int e) { t.clear(color, b, e); });
}
void Renderer::clear_uint(Texture& t, uint32_t value) {
  t.clear_uint(value, 0, 0);
  clear_bands(pool_, t, [&](int b, int e) { t.clear_uint(value, b, e); });
}
void Renderer::clear_depth(Texture& t, float depth) {
  t.clear_depth(depth, 0, 0);
  clear_bands(pool_, t, [&](int b, int e) { t.clear_depth(depth, b, e); });
}

void Renderer::check_draw(const char* call, const DrawState& s, const Framebuffer& fb,
                          Topology mode, int outputs, int& width, int& height) const {
  // Messages are only built on failure: a valid draw allocates nothing here.
  auto where = [&] { return std::string(call); };
  auto name = [](int i) {
    return i < 0 ? std::string("depth attachment") : "colour attachment " + std::to_string(i);
  };
  if (static_cast<unsigned>(mode) > static_cast<unsigned>(kLastTopology)) {
    throw Error(where() + ": unknown primitive mode " + std::to_string(static_cast<int>(mode)));
  }
  // glLineWidth / glPointSize refuse sizes <= 0 (GL_INVALID_VALUE); above the supported
  // range (ALIASED_LINE_WIDTH_RANGE, POINT_SIZE_RANGE) GL would clamp: we refuse, so a
  // reference image never silently differs from what was asked.
  if (!(s.line_width > 0.0f && s.line_width <= kMaxLineWidth)) {
    throw Error(where() + ": line width " + std::to_string(s.line_width) + " is outside (0, " +
                std::to_string(static_cast<int>(kMaxLineWidth)) + "]");
  }
  if (!(s.point_size > 0.0f && s.point_size <= kMaxPointSize)) {
    throw Error(where() + ": point size " + std::to_string(s.point_size) + " is outside (0, " +
                std::to_string(static_cast<int>(kMaxPointSize)) + "]");
  }
  width = height = 0;
  auto attach = [&](const Texture* t, int i) {
    if (t->empty()) throw Error(where() + ": " + name(i) + " is an empty texture");
    if (width == 0) {
      width = t->width();
      height = t->height();
    } else if (t->width() != width || t->height() != height) {
      throw Error(where() + ": " + name(i) + " is " + std::to_string(t->width()) + "x" +
                  std::to_string(t->height()) + ", other attachments are " +
                  std::to_string(width) + "x" + std::to_string(height));
    }
  };
  for (int i = 0; i < kMaxDrawBuffers; ++i) {
    const Texture* t = fb.color[i];
    if (!t) continue;
    if (is_depth(t->format())) {
      throw Error(where() + ": " + name(i) + " has the depth format " + format_name(t->format()));
    }
    attach(t, i);
  }
  if (fb.depth) {
    if (fb.depth->format() != Format::depth32f) {
      throw Error(where() + ": depth attachment has the colour format " +
                  format_name(fb.depth->format()));
    }
    attach(fb.depth, -1);
  }
  if (width == 0) throw Error(where() + ": the framebuffer has no attachment");
  for (size_t u = 0; u < s.textures.size(); ++u) {
    const Texture* t = s.textures[u];
    if (!t) continue;
    for (int i = -1; i < kMaxDrawBuffers; ++i) {
      if (t == (i < 0 ? fb.depth : fb.color[i])) {
        throw Error(where() + ": texture unit " + std::to_string(u) + " is also " + name(i) +
                    ": a pass cannot read the texture it writes (feedback loop)");
      }
    }
  }
  (void)outputs;  // attachments beyond the program's outputs are left untouched, as in GL
  if (s.viewport.width <= 0 || s.viewport.height <= 0 || s.viewport.width > kMaxTextureSize ||
      s.viewport.height > kMaxTextureSize) {
    throw Error(where() + ": viewport size " + std::to_string(s.viewport.width) + "x" +
                std::to_string(s.viewport.height) + " is outside 1.." +
                std::to_string(kMaxTextureSize));
  }
  if (std::abs(s.viewport.x) > kMaxTextureSize || std::abs(s.viewport.y) > kMaxTextureSize) {
    throw Error(where() + ": viewport origin " + std::to_string(s.viewport.x) + "," +
                std::to_string(s.viewport.y) + " is outside +-" + std::to_string(kMaxTextureSize));
  }
  if (s.scissor.enable && (s.scissor.width < 0 || s.scissor.height < 0)) {
    throw Error(where() + ": negative scissor size");
  }
  if (!std::isfinite(s.depth_near) || !std::isfinite(s.depth_far)) {
    throw Error(where() + ": depth range is not finite");
  }
  if (s.polygon_offset && (!std::isfinite(s.offset_factor) || !std::isfinite(s.offset_units))) {
    throw Error(where() + ": polygon offset is not finite");
  }
}

size_t Renderer::primitives_per_chunk(size_t prims) const {
  // About eight chunks a thread, of 256 primitives at least (each setup chunk's bin costs
  // every tile a look; each geometry chunk is a sink to gather) and at most 32768: the
  // chunk done last may run while the other threads have nothing left to take, and a
  // sixteenth of the 1M-triangle torus (62.5k triangles) kept one of two threads waiting
  // 0.9 ms a frame in setup.
  const size_t n = static_cast<size_t>(pool_.size());
  return std::clamp<size_t>((prims + 8 * n - 1) / (8 * n), 256, 32768);
}

void Renderer::setup_phase(const PrimitiveList& list, const float* pt, size_t vlo, size_t vhi,
                           const SetupParams& sp, bool projected) {
  const size_t prims = list.count;
  const size_t tiles = static_cast<size_t>(sp.tiles_x) * sp.tiles_y;
  const size_t per_chunk = primitives_per_chunk(prims);
  num_chunks_ = (prims + per_chunk - 1) / per_chunk;
  if (chunks_.size() < num_chunks_) chunks_.resize(num_chunks_);
  // Project every vertex the draw shades, once.
  if (win_.size() < vhi) win_.resize(vhi);
  WinVertex* win = win_.data();
  constexpr size_t kProjectChunk = 1024;  // a few thousand vertices still split across threads
  if (!projected) {
    pool_.parallel_for((vhi - vlo + kProjectChunk - 1) / kProjectChunk, [&](size_t c, int) {
      const size_t b = vlo + c * kProjectChunk;
      project_vertices(pt, b, std::min(vhi, b + kProjectChunk), sp, win);
    });
  }
  pool_.parallel_for(num_chunks_, [&](size_t c, int) {
    Chunk& chunk = chunks_[c];
    reset_chunk(chunk, static_cast<int>(tiles));
    const size_t b = c * per_chunk, e = std::min(prims, b + per_chunk);
    // Vertex ids of the primitives' corners: read through a loop per form of the list (and
    // per index type), not through VertexSource::at's switch per corner (4% of the
    // 1M-triangle torus's frame).
    auto each = [&](auto&& setup, size_t from) {  // setup(p, gl_PrimitiveID) for primitives [from, e)
      for (size_t p = from; p < e; ++p) setup(p, list.ids ? list.ids[p] : static_cast<uint32_t>(p));
    };
    auto triangles = [&](auto vertex, size_t from) {  // in groups (setup_triangles)
      TriangleGroup g;
      each([&](size_t p, uint32_t id) {
        for (int k = 0; k < 3; ++k) g.r[k][g.n] = vertex(3 * p + k);
        g.id[g.n] = id;
        if (++g.n == kSetupGroup) {
          setup_triangles(pt, win, g, sp, chunk);
          g.n = 0;
        }
      }, from);
      if (g.n > 0) setup_triangles(pt, win, g, sp, chunk);
    };
    switch (list.cls) {
      case PrimitiveClass::triangles:
        if (list.verts) {
          triangles([v = list.verts](size_t i) { return v[i]; }, b);
        } else if (!list.src->indices) {
          triangles([f = list.src->first](size_t i) { return static_cast<uint32_t>(f + i); }, b);
        } else {
          list.src->indices->visit([&](auto idx) {
            size_t from = b;
            // Whole groups of 16 at once (corners_avx512), the rest below. gl_PrimitiveID is
            // the triangle's number: only the geometry stage's list has ids, and it has verts.
            if (sp.wide) {
              TriangleGroup g;
              for (; from + kSetupGroup <= e; from += kSetupGroup) {
                corners_avx512(idx, from, g);
                setup_triangles(pt, win, g, sp, chunk);
              }
            }
            triangles([idx](size_t i) { return static_cast<uint32_t>(idx[i]); }, from);
          });
        }
        break;
      case PrimitiveClass::lines:
        each([&](size_t p, uint32_t id) { setup_line(pt, win, list.verts[2 * p], list.verts[2 * p + 1], id, sp, chunk); }, b);
        break;
      case PrimitiveClass::points:
        each([&](size_t p, uint32_t id) { setup_point(pt, win, list.verts[p], id, sp, chunk); }, b);
        break;
    }
    finish_chunk(sp, chunk);
  });
}

void Renderer::gather_geometry(size_t chunks, int stride, int per_prim) {
  // Offsets of each chunk's vertices and primitives in the concatenation (input order).
  sink_vert_offset_.assign(chunks + 1, 0);
  sink_prim_offset_.assign(chunks + 1, 0);
  for (size_t c = 0; c < chunks; ++c) {
    const GeometrySink& k = sinks_[c];
    sink_vert_offset_[c + 1] = sink_vert_offset_[c] + k.verts.size() / stride;
    sink_prim_offset_[c + 1] = sink_prim_offset_[c] + k.prim_ids.size();
    last_.geometry_invocations += k.invocations;
    last_.geometry_vertices += k.emitted;
    last_.geometry_vertices_ignored += k.ignored;
  }
  const size_t verts = sink_vert_offset_[chunks], prims = sink_prim_offset_[chunks];
  if (verts > 0x7fffffffu) {
    throw Error("geometry stage: " + std::to_string(verts) + " emitted vertices is over the limit of 2^31 - 1");
  }
  gpt_.resize(verts * stride);
  gprims_.resize(prims * per_prim);
  gids_.resize(prims);
  pool_.parallel_for(chunks, [&](size_t c, int) {
    const GeometrySink& k = sinks_[c];
    std::copy(k.verts.begin(), k.verts.end(), gpt_.begin() + sink_vert_offset_[c] * stride);
    const uint32_t vo = static_cast<uint32_t>(sink_vert_offset_[c]);
    uint32_t* dst = gprims_.data() + sink_prim_offset_[c] * per_prim;
    for (size_t i = 0; i < k.prims.size(); ++i) dst[i] = k.prims[i] + vo;
    std::copy(k.prim_ids.begin(), k.prim_ids.end(), gids_.begin() + sink_prim_offset_[c]);
  });
}

DrawStats& operator+=(DrawStats& a, const DrawStats& b) {
  a.vertices_shaded += b.vertices_shaded;
  a.primitives_in += b.primitives_in;
  a.geometry_invocations += b.geometry_invocations;
  a.geometry_vertices += b.geometry_vertices;
  a.geometry_vertices_ignored += b.geometry_vertices_ignored;
  a.primitives_out += b.primitives_out;
  a.primitives_clipped_away += b.primitives_clipped_away;
  a.primitives_clipped += b.primitives_clipped;
  a.primitives_culled += b.primitives_culled;
  a.primitives_empty += b.primitives_empty;
  a.primitives_setup += b.primitives_setup;
  a.blocks += b.blocks;
  a.fragments += b.fragments;
  a.helper_fragments += b.helper_fragments;
  a.early_depth_rejects += b.early_depth_rejects;
  a.fragments_discarded += b.fragments_discarded;
  a.late_depth_rejects += b.late_depth_rejects;
  a.fragments_written += b.fragments_written;
  a.seconds_vertex += b.seconds_vertex;
  a.seconds_geometry += b.seconds_geometry;
  a.seconds_setup += b.seconds_setup;
  a.seconds_raster += b.seconds_raster;
  return a;
}

void Renderer::finish_stats(size_t tiles) {
  for (size_t c = 0; c < num_chunks_; ++c) {
    const SetupCounters& k = chunks_[c].counters;
    last_.primitives_setup += chunks_[c].tris.size();
    last_.primitives_clipped_away += k.clipped_away;
    last_.primitives_clipped += k.clipped;
    last_.primitives_culled += k.culled;
    last_.primitives_empty += k.empty;
  }
  for (size_t t = 0; t < tiles; ++t) {
    const RasterCounters& k = counters_[t];
    last_.blocks += k.blocks;
    last_.fragments += k.fragments;
    last_.helper_fragments += k.helpers;
    last_.early_depth_rejects += k.early_depth_rejects;
    last_.fragments_discarded += k.discarded;
    last_.late_depth_rejects += k.late_depth_rejects;
    last_.fragments_written += k.written;
  }
}

void Renderer::trace_begin(int width, int height, int vertex_stride, size_t vertices, const char* vdecl,
                           const char* fdecl) {
  DrawTrace& t = *trace_;
  if (t.width == 0) {
    t.width = width;
    t.height = height;
    const size_t n = static_cast<size_t>(width) * height;
    for (std::vector<uint32_t>* m : {&t.rasterized, &t.shaded, &t.helpers, &t.written, &t.primitive, &t.draw}) m->assign(n, 0);
  } else if (t.width != width || t.height != height) {
    throw Error("trace: a draw into " + std::to_string(width) + "x" + std::to_string(height) + " after draws into " +
                std::to_string(t.width) + "x" + std::to_string(t.height) + " (one trace per framebuffer size)");
  }
  if (t.vertex_stride != vertex_stride || t.vertex_out.size() != vertices * vertex_stride) {
    t.vertex_stride = vertex_stride;
    t.vertex_out.assign(vertices * vertex_stride, 0.0f);
    t.vertex_shaded.assign(vertices, 0);
  }
  t.vertex_decl = vdecl;
  t.fragment_decl = fdecl;
}

void Renderer::trace_vertices(const VertexSource& src, int stride) {
  DrawTrace& t = *trace_;
  const size_t lo = src.indices ? 0 : src.first;
  const size_t hi = src.indices ? src.vertex_count : src.first + src.count;
  for (size_t v = lo; v < hi && v < t.vertex_shaded.size(); ++v) {
    if (src.indices && !referenced_[v]) continue;
    t.vertex_shaded[v] = 1;
    std::copy_n(pt_.data() + v * stride, stride, t.vertex_out.data() + v * stride);
  }
}

void Renderer::trace_geometry(int stride, int per_prim) {
  DrawTrace& t = *trace_;
  const uint32_t base = static_cast<uint32_t>(t.geometry_out.size() / std::max(stride, 1));
  if (t.geometry_stride != 0 && (t.geometry_stride != stride || t.geometry_per_prim != per_prim)) {
    throw Error("trace: geometry stages with different outputs in one trace");
  }
  t.geometry_stride = stride;
  t.geometry_per_prim = per_prim;
  t.geometry_inputs += last_.geometry_invocations;
  t.geometry_out.insert(t.geometry_out.end(), gpt_.begin(), gpt_.end());
  for (uint32_t v : gprims_) t.geometry_prims.push_back(base + v);
  t.geometry_source.insert(t.geometry_source.end(), gids_.begin(), gids_.end());
}

}  // namespace xh
