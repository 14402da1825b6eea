// The program-independent parts of a draw (see renderer.h): checks, assembly, setup.
#include "rasterizer/renderer.h"

#include <cmath>
#include <cstdlib>
#include <string>

namespace xh {

bool cpu_has_avx512() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
  }();
  return has;
}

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
  if (static_cast<unsigned>(mode) > static_cast<unsigned>(Topology::triangle_fan)) {
    throw Error(where() + ": unknown primitive mode " + std::to_string(static_cast<int>(mode)));
  }
  if (mode == Topology::points || mode == Topology::lines || mode == Topology::line_strip) {
    throw Error(where() + ": points and lines are not rasterized by this version (triangles only)");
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

void Renderer::setup_phase(const DrawState& state, Topology mode, const VertexSource& src,
                           const SetupParams& sp) {
  // Plain triangle lists are read straight from the source; other topologies (and
  // restart) are assembled first, in order, into triangles of three vertex ids.
  const bool direct = mode == Topology::triangles && !src.restart;
  size_t prims;
  if (direct) {
    prims = src.size() / 3;
  } else {
    assemble_triangles(mode, src, tris_);
    prims = tris_.size() / 3;
  }
  (void)state;
  last_.primitives_in = prims;
  const size_t tiles = static_cast<size_t>(sp.tiles_x) * sp.tiles_y;
  const size_t per_chunk =
      std::max<size_t>(1024, (prims + 8 * pool_.size() - 1) / (8 * pool_.size()));
  num_chunks_ = (prims + per_chunk - 1) / per_chunk;
  if (chunks_.size() < num_chunks_) chunks_.resize(num_chunks_);
  const float* pt = pt_.data();
  // Project every vertex the draw shades, once.
  const size_t lo = src.indices ? 0 : src.first;
  const size_t hi = src.indices ? src.vertex_count : src.first + src.count;
  if (win_.size() < hi) win_.resize(hi);
  WinVertex* win = win_.data();
  constexpr size_t kProjectChunk = 4096;
  pool_.parallel_for((hi - lo + kProjectChunk - 1) / kProjectChunk, [&](size_t c, int) {
    const size_t b = lo + c * kProjectChunk;
    project_vertices(pt, b, std::min(hi, b + kProjectChunk), sp, win);
  });
  pool_.parallel_for(num_chunks_, [&](size_t c, int) {
    Chunk& chunk = chunks_[c];
    reset_chunk(chunk, static_cast<int>(tiles));
    const size_t b = c * per_chunk, e = std::min(prims, b + per_chunk);
    for (size_t p = b; p < e; ++p) {
      uint32_t v0, v1, v2;
      if (direct) {
        v0 = src.at(3 * p);
        v1 = src.at(3 * p + 1);
        v2 = src.at(3 * p + 2);
      } else {
        v0 = tris_[3 * p];
        v1 = tris_[3 * p + 1];
        v2 = tris_[3 * p + 2];
      }
      setup_triangle(pt, win, v0, v1, v2, static_cast<uint32_t>(p), sp, chunk);
    }
  });
}

void Renderer::finish_stats(size_t tiles) {
  for (size_t c = 0; c < num_chunks_; ++c) last_.triangles_setup += chunks_[c].tris.size();
  for (size_t t = 0; t < tiles; ++t) {
    last_.blocks += counters_[t].blocks;
    last_.fragments += counters_[t].fragments;
    last_.early_depth_rejects += counters_[t].early_depth_rejects;
  }
}

}  // namespace xh
