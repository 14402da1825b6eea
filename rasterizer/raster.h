// Tile side of the setup/tile hand-off (see setup.h): one call rasterizes one 64x64
// tile, owned by one worker, walking every chunk's bin for the tile in chunk order and
// each bin in order, so a pixel sees its fragments in submission order on any number of
// threads. Per triangle, 4x4 blocks are accepted or rejected whole at their corners by
// the integer edge functions, partial blocks get a 16-bit coverage mask, and each
// covered block is shaded at once: 16 lanes of the fragment functor (fast path) or the
// covered lanes one by one (reference path), then depth-tested and merged. On the fast
// path, the few covered pixels of partial blocks are gathered across triangles into
// groups of 16 (PixelPack, programs without derivatives) or of four 2x2 quads of one
// triangle (QuadBatch, programs with them) first.
//
// Fragment pipeline per block (GL 4.5 chapters 14-17, in order): coverage ->
// interpolation -> [early depth test] -> fragment stage -> [late depth test] ->
// blending -> colour write masks.
#pragma once

#include <algorithm>
#include <cstring>

#include "rasterizer/program.h"
#include "rasterizer/sampler.h"
#include "rasterizer/setup.h"
#include "rasterizer/texture.h"
#include "rasterizer/trace.h"

namespace xh {

// The colour and depth attachments of a pass. Colour attachment i receives fragment
// output i (GL's draw buffers in their default order); null attachments are not written.
struct Framebuffer {
  Texture* color[kMaxDrawBuffers] = {};
  Texture* depth = nullptr;
};

// Counters of one draw, summed over tiles (every tile adds its own; totals do not
// depend on the thread count).
struct RasterCounters {
  uint64_t blocks = 0;              // groups of 16 lanes shaded: 4x4 blocks with coverage, or
                                    // (fast path) packs of pixels or batches of quads from
                                    // partly covered blocks
  uint64_t fragments = 0;           // covered samples that reached the fragment stage
  uint64_t early_depth_rejects = 0;  // samples rejected before shading
  uint64_t helpers = 0;             // helper invocations: uncovered lanes of shaded 2x2 quads
  uint64_t discarded = 0;           // fragments the fragment stage discarded
  uint64_t late_depth_rejects = 0;  // fragments rejected by the depth test after shading
  uint64_t written = 0;             // fragments merged into the framebuffer
};

// What the tile workers read for one draw; set up by the Renderer.
struct RasterJob {
  const DrawState* state = nullptr;
  const SetupParams* sp = nullptr;
  Framebuffer fb;
  bool depth_test = false;  // state->depth_test with a depth attachment present
  const Chunk* chunks = nullptr;
  size_t num_chunks = 0;
  const float* pt = nullptr;  // post-transform vertices, sp->stride floats each
  RasterCounters* counters = nullptr;  // one per tile
  DrawTrace* trace = nullptr;          // trace.h: null unless the draw is traced
  int trace_draw = 0;
};

// Bits lo * unit ... hi * unit - 1, with lo and hi clamped to 0..4 (none if hi <= lo).
XH_INLINE uint32_t bit_span(int lo, int hi, int unit) {
  lo = std::clamp(lo, 0, 4) * unit;
  hi = std::clamp(hi, 0, 4) * unit;
  return ((1u << hi) - 1u) & ~((1u << lo) - 1u);
}
// Lanes of a block whose pixel lies in [x0, x1] x [y0, y1]: columns x0 - bx ... x1 - bx
// in every row, rows y0 - by ... y1 - by, as bit ranges. (A loop over the lanes was 6% of
// rim's tile samples at 512x512: in a dense mesh most blocks a triangle touches straddle
// its box.)
// The two halves: the lanes of a block at column bx whose pixel column is in [x0, x1], and
// of one at row by whose pixel row is in [y0, y1].
XH_INLINE uint32_t column_mask(int bx, int x0, int x1) { return bit_span(x0 - bx, x1 - bx + 1, 1) * 0x1111u; }
XH_INLINE uint32_t row_mask(int by, int y0, int y1) { return bit_span(y0 - by, y1 - by + 1, 4); }
XH_INLINE uint32_t rect_mask(int bx, int by, int x0, int y0, int x1, int y1) {
  if (bx >= x0 && by >= y0 && bx + 3 <= x1 && by + 3 <= y1) return 0xFFFFu;  // most blocks
  return column_mask(bx, x0, x1) & row_mask(by, y0, y1);
}

// Helper lanes (GLSL 4.50 §7.1 gl_HelperInvocation): the fragment stage runs on whole 2x2
// quads so that derivatives exist; a quad with any covered lane runs its uncovered ones
// too, as helpers whose results are thrown away.
// The 2x2 quads of a block with any lane in `cov`: each quad's lanes folded onto its
// lower-left lane (bit 0, 2, 8 or 10).
XH_INLINE uint32_t covered_quads(uint32_t cov) { return (cov | cov >> 1 | cov >> 4 | cov >> 5) & 0x0505u; }
XH_INLINE uint32_t helper_lanes(uint32_t cov) {
  const uint32_t any = covered_quads(cov);  // spread back over each quad's four lanes
  return (any | any << 1 | any << 4 | any << 5) & ~cov;
}

namespace raster_detail {

inline const simd_detail::v16f kLaneX = {0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3};
inline const simd_detail::v16f kLaneY = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3};

// A 4x4 block of 32-bit texels <-> 16 lanes (row-major, bottom row first). Rows are
// loaded as four 16-byte vectors and joined in registers (a 64-byte load of four 16-byte
// stores would stall on store forwarding). Whole rows are written back: a block never
// straddles a tile, and every tile is owned by one worker, so rewriting a texel with its
// own value races with nobody.
template <class E, class W>
XH_INLINE void store_rows(E* p, int pitch, W v) {
  typedef E v4 __attribute__((vector_size(16)));
  const v4 r0 = __builtin_shufflevector(v, v, 0, 1, 2, 3);
  const v4 r1 = __builtin_shufflevector(v, v, 4, 5, 6, 7);
  const v4 r2 = __builtin_shufflevector(v, v, 8, 9, 10, 11);
  const v4 r3 = __builtin_shufflevector(v, v, 12, 13, 14, 15);
  std::memcpy(p, &r0, 16);
  std::memcpy(p + pitch, &r1, 16);
  std::memcpy(p + 2 * pitch, &r2, 16);
  std::memcpy(p + 3 * pitch, &r3, 16);
}
XH_INLINE vfloat load_block(const float* p, int pitch) { return load_rows<vfloat>(p, pitch); }
XH_INLINE vint load_block(const uint32_t* p, int pitch) {
  return load_rows<vint>(reinterpret_cast<const int32_t*>(p), pitch);
}
XH_INLINE void store_block(float* p, int pitch, vfloat v, uint32_t cov) {
  if (cov != 0xFFFFu) v = select(vmask::from_bits(cov), v, load_block(p, pitch));
  store_rows(p, pitch, v.v);
}
XH_INLINE void store_block(uint32_t* p, int pitch, vint v, uint32_t cov) {
  if (cov != 0xFFFFu) v = select(vmask::from_bits(cov), v, load_block(p, pitch));
  store_rows(reinterpret_cast<int32_t*>(p), pitch, v.v);
}

// Where the 16 lanes of a shaded group lie (shade_block): a 4x4 block, lane 4 * row +
// column, or a QuadBatch.
struct BlockPlace {
  static constexpr bool batch = false;
  static constexpr bool packed = false;
  int bx, by;  // lower-left pixel
  XH_INLINE vfloat fx() const { return vfloat(static_cast<float>(bx) + 0.5f) + vfloat(kLaneX); }
  XH_INLINE vfloat fy() const { return vfloat(static_cast<float>(by) + 0.5f) + vfloat(kLaneY); }
  // Lanes inside the render area (only blocks on its border lose any).
  XH_INLINE uint32_t area(const SetupParams& sp) const {
    return rect_mask(bx, by, sp.area_x0, sp.area_y0, sp.area_x1, sp.area_y1);
  }
  // Offset of lane i's texel in an image of row pitch `pitch`.
  XH_INLINE size_t texel(int i, int pitch) const {
    return static_cast<size_t>(by + (i >> 2)) * pitch + static_cast<size_t>(bx + (i & 3));
  }
  template <class E> XH_INLINE auto load(const E* img, int pitch) const {
    return load_block(img + static_cast<size_t>(by) * pitch + bx, pitch);
  }
  template <class E, class W> XH_INLINE void store(E* img, int pitch, W v, uint32_t cov) const {
    store_block(img + static_cast<size_t>(by) * pitch + bx, pitch, v, cov);
  }
  // store, where `old` is what the block holds now (loaded already): not loaded again.
  template <class E, class W> XH_INLINE void store(E* img, int pitch, W v, uint32_t cov, W old) const {
    store_rows(img + static_cast<size_t>(by) * pitch + bx, pitch, select(vmask::from_bits(cov), v, old).v);
  }
};

// Up to four 2x2 quads of one triangle, from blocks it covers only in part (an edge's
// blocks, or all of a small triangle's), shaded as one group instead of a mostly idle
// block each: slot s holds its quad in the lanes quad s of a block would (lanes
// 2 (s & 1) + 8 (s >> 1) + {0, 1, 4, 5}), so quad_swap and the fine derivatives see the
// same neighbours. A triangle's quads never overlap, and a batch is shaded before the
// next triangle's first block, so every pixel still sees its fragments in order; every
// lane gets the inputs it would in its block, so the same bits.
struct QuadBatch {
  static constexpr bool batch = true;
  static constexpr bool packed = false;
  int qx[4] = {}, qy[4] = {};  // lower-left pixel of slot s's quad; unused slots repeat slot 0
  int n = 0;                   // slots in use
  uint32_t covered = 0;        // coverage of the slots, in their lanes
  bool tested = false;         // its quads pass the early depth test before they are added (raster_block)
  XH_INLINE static int first_lane(int s) { return 2 * (s & 1) + 8 * (s >> 1); }
  // Adds the quad whose lower-left lane is `lane` (covered_quads) of the block at
  // (bx, by) with coverage block_cov; true when the batch is full.
  XH_INLINE bool add(int bx, int by, int lane, uint32_t block_cov) {
    qx[n] = bx + (lane & 3);
    qy[n] = by + (lane >> 2);
    covered |= (block_cov >> lane & 0x33u) << first_lane(n);
    return ++n == 4;
  }
  // Before shading a batch that is not full: unused slots alias slot 0, so that their
  // loads stay inside the image (store never writes them).
  XH_INLINE void pad() {
    for (int s = n; s < 4; ++s) {
      qx[s] = qx[0];
      qy[s] = qy[0];
    }
  }
  XH_INLINE void clear() {
    n = 0;
    covered = 0;
  }
  // v[s] in slot s's lanes. Slot 0's value broadcast, then each other slot's merged into
  // its lanes: one masked broadcast each with AVX-512. GCC 12 built the shuffle of
  // {v[0], v[1], v[2], v[3]} through the stack instead (four 16-byte stores, then a
  // 64-byte load that cannot be forwarded from them), 2% of hatching's samples on the
  // teapot at 512x512.
  XH_INLINE simd_detail::v16i per_lane(const int (&v)[4]) const {
    const simd_detail::v16i slot = {0, 0, 1, 1, 0, 0, 1, 1, 2, 2, 3, 3, 2, 2, 3, 3};
    simd_detail::v16i r = simd_detail::v16i{} + v[0];
    for (int s = 1; s < 4; ++s) r = slot == s ? simd_detail::v16i{} + v[s] : r;
    return r;
  }
  XH_INLINE vfloat fx() const {
    const simd_detail::v16i dx = {0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1};
    return to_float(vint(per_lane(qx) + dx)) + vfloat(0.5f);
  }
  XH_INLINE vfloat fy() const {
    const simd_detail::v16i dy = {0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1};
    return to_float(vint(per_lane(qy) + dy)) + vfloat(0.5f);
  }
  XH_INLINE uint32_t area(const SetupParams& sp) const {
    uint32_t m = 0;
    for (int s = 0; s < n; ++s) {
      const uint32_t q = rect_mask(qx[s], qy[s], sp.area_x0, sp.area_y0, sp.area_x1, sp.area_y1) & 0x33u;
      m |= q << first_lane(s);
    }
    return m;
  }
  XH_INLINE size_t texel(int i, int pitch) const {
    const int s = (i >> 1 & 1) | (i >> 2 & 2);
    return static_cast<size_t>(qy[s] + (i >> 2 & 1)) * pitch + static_cast<size_t>(qx[s] + (i & 1));
  }
  // Rows of two texels, two per slot, joined as a block's rows would be (load_rows).
  template <class E> XH_INLINE auto load(const E* img, int pitch) const {
    typedef E v2 __attribute__((vector_size(8)));
    typedef E v4 __attribute__((vector_size(16)));
    typedef E v8 __attribute__((vector_size(32)));
    v2 r[4][2];
    for (int s = 0; s < 4; ++s)
      for (int j = 0; j < 2; ++j) std::memcpy(&r[s][j], img + static_cast<size_t>(qy[s] + j) * pitch + qx[s], 8);
    const v4 a = __builtin_shufflevector(r[0][0], r[1][0], 0, 1, 2, 3), b = __builtin_shufflevector(r[0][1], r[1][1], 0, 1, 2, 3);
    const v4 c = __builtin_shufflevector(r[2][0], r[3][0], 0, 1, 2, 3), d = __builtin_shufflevector(r[2][1], r[3][1], 0, 1, 2, 3);
    const v8 lo = __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7), hi = __builtin_shufflevector(c, d, 0, 1, 2, 3, 4, 5, 6, 7);
    if constexpr (std::is_same_v<E, float>) {
      return vfloat(__builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
    } else {
      typedef int32_t i8 __attribute__((vector_size(32)));
      return vint(__builtin_shufflevector(reinterpret_cast<const i8&>(lo), reinterpret_cast<const i8&>(hi), 0, 1, 2, 3, 4,
                                          5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
    }
  }
  // Unused slots are not written: they alias slot 0's texels.
  template <class E, class W> XH_INLINE void store(E* img, int pitch, W v, uint32_t cov) const {
    store(img, pitch, v, cov, cov == 0xFFFFu ? v : load(img, pitch));
  }
  // store, where `old` is what the quads hold now (load): not loaded again.
  template <class E, class W> XH_INLINE void store(E* img, int pitch, W v, uint32_t cov, W old) const {
    v = select(vmask::from_bits(cov), v, old);
    typedef std::remove_reference_t<decltype(v.v[0])> L;
    typedef L v2 __attribute__((vector_size(8)));
    // Each block row's two halves: slot s's row j is half s & 1 of row 2 (s >> 1) + j.
    const v2 h[8] = {__builtin_shufflevector(v.v, v.v, 0, 1),   __builtin_shufflevector(v.v, v.v, 2, 3),
                     __builtin_shufflevector(v.v, v.v, 4, 5),   __builtin_shufflevector(v.v, v.v, 6, 7),
                     __builtin_shufflevector(v.v, v.v, 8, 9),   __builtin_shufflevector(v.v, v.v, 10, 11),
                     __builtin_shufflevector(v.v, v.v, 12, 13), __builtin_shufflevector(v.v, v.v, 14, 15)};
    for (int s = 0; s < n; ++s) {
      const int r = 2 * (s >> 1), half = s & 1;
      std::memcpy(img + static_cast<size_t>(qy[s]) * pitch + qx[s], &h[2 * r + half], 8);
      std::memcpy(img + static_cast<size_t>(qy[s] + 1) * pitch + qx[s], &h[2 * (r + 1) + half], 8);
    }
  }
};

// GL 4.5 §17.3.6 depth comparison: "passes if the incoming value <op> stored".
XH_INLINE vmask depth_compare(CompareFunc f, vfloat z, vfloat d) {
  switch (f) {
    case CompareFunc::never: return vmask(false);
    case CompareFunc::less: return z < d;
    case CompareFunc::equal: return z == d;
    case CompareFunc::lequal: return z <= d;
    case CompareFunc::greater: return z > d;
    case CompareFunc::notequal: return z != d;
    case CompareFunc::gequal: return z >= d;
    case CompareFunc::always: return vmask(true);
  }
  return vmask(true);
}

XH_INLINE vfloat channel(const tvec4<vfloat>& c, int i) {
  return i == 0 ? c.x : i == 1 ? c.y : i == 2 ? c.z : c.w;
}

// Blend factor for channel i (GL 4.5 Table 17.2).
XH_INLINE vfloat blend_factor(BlendFactor f, const tvec4<vfloat>& s, const tvec4<vfloat>& d,
                              const float* k, int i) {
  switch (f) {
    case BlendFactor::zero: return vfloat(0.0f);
    case BlendFactor::one: return vfloat(1.0f);
    case BlendFactor::src_color: return channel(s, i);
    case BlendFactor::one_minus_src_color: return vfloat(1.0f) - channel(s, i);
    case BlendFactor::dst_color: return channel(d, i);
    case BlendFactor::one_minus_dst_color: return vfloat(1.0f) - channel(d, i);
    case BlendFactor::src_alpha: return s.w;
    case BlendFactor::one_minus_src_alpha: return vfloat(1.0f) - s.w;
    case BlendFactor::dst_alpha: return d.w;
    case BlendFactor::one_minus_dst_alpha: return vfloat(1.0f) - d.w;
    case BlendFactor::constant_color: return vfloat(k[i]);
    case BlendFactor::one_minus_constant_color: return vfloat(1.0f - k[i]);
  }
  return vfloat(1.0f);
}

// Blending (GL 4.5 §17.3.8), per channel: the RGB factors and equation for channels 0-2,
// the alpha ones for channel 3.
XH_INLINE tvec4<vfloat> blend(const BlendState& b, const float* k, const tvec4<vfloat>& s,
                              const tvec4<vfloat>& d) {
  vfloat r[4];
  for (int i = 0; i < 4; ++i) {
    const BlendEquation eq = i < 3 ? b.eq_rgb : b.eq_alpha;
    const vfloat sc = channel(s, i), dc = channel(d, i);
    if (eq == BlendEquation::min) { r[i] = min(sc, dc); continue; }
    if (eq == BlendEquation::max) { r[i] = max(sc, dc); continue; }
    const vfloat sf = blend_factor(i < 3 ? b.src_rgb : b.src_alpha, s, d, k, i);
    const vfloat df = blend_factor(i < 3 ? b.dst_rgb : b.dst_alpha, s, d, k, i);
    const vfloat st = sc * sf, dt = dc * df;
    r[i] = eq == BlendEquation::add ? st + dt : eq == BlendEquation::subtract ? st - dt : dt - st;
  }
  return tvec4<vfloat>(r[0], r[1], r[2], r[3]);
}

template <bool Wide> XH_INLINE vint to_unorm8(vfloat c) { return to_int(saturate<Wide>(c) * 255.0f + 0.5f); }

// Output merge of colour output j into one attachment for the covered lanes `cov`.
template <int N, bool Wide, class Place>
XH_INLINE void merge_color(const RasterJob& job, int j, Texture& tex,
                           const FragmentOutputs<vfloat, N>& out, const Place& place, uint32_t cov) {
  const BlendState& bs = job.state->blend[j];
  const ColorMask& cm = job.state->color_mask[j];
  const int pitch = tex.pitch();
  switch (tex.format()) {
    case Format::rgba8:
    case Format::srgb8_alpha8: {
      // sRGB targets blend in linear space: the destination is decoded, the result
      // encoded (GL 4.5 §17.3.8-9), lane by lane with the scalar conversions.
      const bool srgb = tex.format() == Format::srgb8_alpha8;
      uint32_t* p = tex.texels<uint32_t>();
      const uint32_t wm = (cm.r ? 0xFFu : 0u) | (cm.g ? 0xFF00u : 0u) | (cm.b ? 0xFF0000u : 0u) |
                          (cm.a ? 0xFF000000u : 0u);
      // The destination is read only where blending or the write mask keeps some of it: a
      // pack's read is a gather (PackPlace), and store reads what it must keep itself.
      vint dst;
      if (bs.enable || wm != 0xFFFFFFFFu) dst = place.load(p, pitch);
      tvec4<vfloat> src = out.color[j];
      if (bs.enable) {
        // Fixed-point targets: source, destination and factors are clamped to [0, 1].
        src = tvec4<vfloat>(saturate<Wide>(src.x), saturate<Wide>(src.y), saturate<Wide>(src.z), saturate<Wide>(src.w));
        tvec4<vfloat> d = unpack_rgba8(dst);
        if (srgb) {
          for (int i = 0; i < 16; ++i) {
            d.x.set(i, srgb_to_linear(d.x[i]));
            d.y.set(i, srgb_to_linear(d.y[i]));
            d.z.set(i, srgb_to_linear(d.z[i]));
          }
        }
        src = blend(bs, job.state->blend_color, src, d);
      }
      if (srgb) {
        for (int i = 0; i < 16; ++i) {
          src.x.set(i, linear_to_srgb(src.x[i]));
          src.y.set(i, linear_to_srgb(src.y[i]));
          src.z.set(i, linear_to_srgb(src.z[i]));
        }
      }
      vint packed = to_unorm8<Wide>(src.x) | to_unorm8<Wide>(src.y) << 8 | to_unorm8<Wide>(src.z) << 16 |
                    to_unorm8<Wide>(src.w) << 24;
      if (wm != 0xFFFFFFFFu) {
        packed = (packed & vint(static_cast<int32_t>(wm))) | (dst & vint(static_cast<int32_t>(~wm)));
      }
      place.store(p, pitch, packed, cov);
      break;
    }
    case Format::rgba32f: {
      float* p = tex.texels<float>();
      tvec4<vfloat> d;
      for (int i = 0; i < 16; ++i) {
        const float* t = p + place.texel(i, pitch) * 4;
        d.x.set(i, t[0]); d.y.set(i, t[1]); d.z.set(i, t[2]); d.w.set(i, t[3]);
      }
      const tvec4<vfloat> s = bs.enable ? blend(bs, job.state->blend_color, out.color[j], d)
                                        : out.color[j];
      for (int i = 0; i < 16; ++i) {
        if (!(cov >> i & 1u)) continue;
        float* t = p + place.texel(i, pitch) * 4;
        if (cm.r) t[0] = s.x[i];
        if (cm.g) t[1] = s.y[i];
        if (cm.b) t[2] = s.z[i];
        if (cm.a) t[3] = s.w[i];
      }
      break;
    }
    case Format::r32f: {
      if (!cm.r) break;
      float* p = tex.texels<float>();
      vfloat s = out.color[j].x;
      if (bs.enable) {
        const vfloat d = place.load(p, pitch);
        // Missing channels read as (g, b, a) = (0, 0, 1), as GL's texture swizzle of R formats.
        s = blend(bs, job.state->blend_color, out.color[j], tvec4<vfloat>(d, 0.0f, 0.0f, 1.0f)).x;
      }
      place.store(p, pitch, s, cov);
      break;
    }
    case Format::r32ui: {
      // Integer targets are never blended (GL 4.5 §17.3.8).
      if (cm.r) place.store(tex.texels<uint32_t>(), pitch, out.ucolor[j], cov);
      break;
    }
    case Format::depth32f: break;  // refused as a colour attachment by the Renderer
  }
}

// Depth is linear in window space (GL 4.5 §14.6.1 eq. 14.10), clamped to [0, 1]; (dx, dy)
// from the triangle's plane origin.
template <bool Wide, class Tri> XH_INLINE vfloat window_depth(const Tri& tri, vfloat dx, vfloat dy) {
  return saturate<Wide>(tri.z(0) + tri.z(1) * dx + tri.z(2) * dy);
}

// Early depth test (GL 4.5 §14.9.4, §17.3.6) of the lanes `cov` at `place`, with depth
// written where it passes: when the fragment stage can neither discard nor change depth,
// testing first gives the same result and skips hidden fragments. The lanes that pass.
template <bool Wide, class Place>
XH_INLINE uint32_t early_depth_test(const RasterJob& job, const Place& place, vfloat z, uint32_t cov,
                                    RasterCounters& counters) {
  float* depth = job.fb.depth->texels<float>();
  const int dpitch = job.fb.depth->pitch();
  const vfloat d = place.load(depth, dpitch);
  const uint32_t pass = lane_bits<Wide>(depth_compare(job.state->depth_func, z, d)) & cov;
  counters.early_depth_rejects += __builtin_popcount(cov & ~pass);
  if (pass && job.state->depth_write) place.store(depth, dpitch, z, pass, d);  // d: what the texels still hold
  return pass;
}

// One triangle's varyings, ready to interpolate: value at v[0] and the differences to
// v[1] and v[2]; flat components hold the provoking (last) vertex's value in f0. w1 and w2
// weigh the window-space (noperspective) weights: a_k w_k (setup.h).
template <int K>
struct TriVaryings {
  float f0[K > 0 ? K : 1], d1[K > 0 ? K : 1], d2[K > 0 ? K : 1];
  float w1, w2;
};

// What shade_block reads of the triangle it shades, as lanes. OneTri: one triangle, every
// value broadcast (vfloat(float), which adds +0: a -0 becomes +0). PackedTris (below):
// each lane's own triangle.
template <int K>
struct OneTri {
  const SetupTri& t;
  const TriVaryings<K>& tv;
  XH_INLINE vfloat ox() const { return vfloat(t.ox()); }
  XH_INLINE vfloat oy() const { return vfloat(t.oy()); }
  XH_INLINE vfloat z(int i) const { return vfloat(t.z[i]); }
  XH_INLINE vfloat a1(int i) const { return vfloat(t.a1[i]); }
  XH_INLINE vfloat a2(int i) const { return vfloat(t.a2[i]); }
  XH_INLINE vfloat q(int i) const { return vfloat(t.q[i]); }
  XH_INLINE vfloat w1() const { return vfloat(tv.w1); }
  XH_INLINE vfloat w2() const { return vfloat(tv.w2); }
  XH_INLINE vfloat f0(int k) const { return vfloat(tv.f0[k]); }
  XH_INLINE vfloat d1(int k) const { return vfloat(tv.d1[k]); }
  XH_INLINE vfloat d2(int k) const { return vfloat(tv.d2[k]); }
  XH_INLINE vmask front() const { return vmask(t.front); }
  XH_INLINE vint prim_id() const { return vint(static_cast<int32_t>(t.prim_id)); }
};

// OneTri's lanes made once for all the blocks of a large triangle (raster_triangle's loop
// over its blocks) and read from memory by each whole block: OneTri made its 40-odd
// broadcasts (and their +0) for every block again, more than stay in registers across the
// loop. The same values, so the same bits. 6k torus at 1080p, 2 threads: toon 2.98 / 3.02
// -> 2.80 / 2.86 ms, rim 2.62 / 2.65 -> 2.39 / 2.43, Gooch 2.82 / 2.88 -> 2.65 / 2.67; the
// teapot's large triangles are few (0-2%). (Made at a triangle's first whole block
// instead, the check in the loop lost most of that; made only for triangles of large
// boxes, a third inlined copy of shade_block lost all of it.) Not for programs that take
// derivatives (kBatchQuads: hatching), whose costly sampling hides the broadcasts and
// whose frames got 1-4% slower with it.
template <int K>
struct BroadcastTri {
  const SetupTri& t;
  vfloat o[2], zp[3], a1p[3], a2p[3], qp[3], w[2];
  vfloat f[3][K > 0 ? K : 1];  // f0, d1, d2
  vmask front_;
  vint prim_;
  XH_INLINE explicit BroadcastTri(const OneTri<K>& one) : t(one.t) {
    o[0] = one.ox();
    o[1] = one.oy();
    for (int i = 0; i < 3; ++i) {
      zp[i] = one.z(i);
      a1p[i] = one.a1(i);
      a2p[i] = one.a2(i);
      qp[i] = one.q(i);
    }
    w[0] = one.w1();
    w[1] = one.w2();
    for (int k = 0; k < K; ++k) {
      f[0][k] = one.f0(k);
      f[1][k] = one.d1(k);
      f[2][k] = one.d2(k);
    }
    front_ = one.front();
    prim_ = one.prim_id();
  }
  XH_INLINE vfloat ox() const { return o[0]; }
  XH_INLINE vfloat oy() const { return o[1]; }
  XH_INLINE vfloat z(int i) const { return zp[i]; }
  XH_INLINE vfloat a1(int i) const { return a1p[i]; }
  XH_INLINE vfloat a2(int i) const { return a2p[i]; }
  XH_INLINE vfloat q(int i) const { return qp[i]; }
  XH_INLINE vfloat w1() const { return w[0]; }
  XH_INLINE vfloat w2() const { return w[1]; }
  XH_INLINE vfloat f0(int k) const { return f[0][k]; }
  XH_INLINE vfloat d1(int k) const { return f[1][k]; }
  XH_INLINE vfloat d2(int k) const { return f[2][k]; }
  XH_INLINE vmask front() const { return front_; }
  XH_INLINE vint prim_id() const { return prim_; }
};

// Whether the depth test of P's fragments may come first (GL 4.5 §14.9.4): its fragment
// stage neither discards nor writes depth.
template <class P>
inline constexpr bool kEarlyDepth = !program_discards<P>() && !program_writes_depth<P>();

// Shades one group of 16 lanes at `place` (a 4x4 block, a QuadBatch or a PixelPack's
// lanes) with coverage `cov` (bit i = lane i), of the triangle or triangles `tri` (OneTri,
// PackedTris). A PixelPack's lanes have passed the early depth test already, and their
// helper lanes were counted when they were packed; `tested`: the lanes `cov` of a block or
// a QuadBatch have passed it already (raster_block).
template <class P, bool Scalar, bool Wide, class Place, class Tri>
XH_INLINE void shade_block(const RasterJob& job, const P& prog, const Tri& tri, const Place& place, uint32_t cov,
                           RasterCounters& counters, bool tested = false) {
  using V = fragment_varyings_t<P, vfloat>;
  using Vs = fragment_varyings_t<P, float>;
  constexpr int K = float_count<fragment_in<P>::template type>();
  constexpr int N = program_outputs<P>();
  constexpr bool early = kEarlyDepth<P>;
  const DrawState& st = *job.state;

  const vfloat fx = place.fx(), fy = place.fy();
  const vfloat dx = fx - tri.ox(), dy = fy - tri.oy();
  const vfloat z = window_depth<Wide>(tri, dx, dy);

  float* depth = nullptr;
  int dpitch = 0;
  if (job.depth_test) {
    dpitch = job.fb.depth->pitch();
    depth = job.fb.depth->texels<float>();
  }
  // Tracing (trace.h) sees the block at every exit: what was covered, shaded, kept, written.
  // Only the reference path has the hooks (a traced draw takes it: the same bytes), so the
  // fast path pays nothing for them.
  constexpr bool Traced = Scalar && !Place::batch;
  const bool traced = Traced && job.trace;
  BlockTrace bt;
  vfloat trace_depth(0.0f), trace_tested(0.0f);
  uint32_t helpers = 0;  // of the shaded lanes, inside the render area
  if constexpr (Traced) {
    if (traced) {
      bt.tri = &tri.t;
      bt.bx = place.bx;
      bt.by = place.by;
    }
  }
  if (traced) {
    bt.rasterized = cov;
    bt.depth_tested = job.depth_test;
    if (job.depth_test) trace_depth = place.load(depth, dpitch);
    trace_tested = z;
  }
  auto trace = [&](uint32_t shaded, uint32_t kept, uint32_t written, const float* vary, const float* colors) {
    bt.shaded = shaded;
    bt.helpers = helpers;
    bt.kept = kept;
    bt.written = written;
    bt.z = reinterpret_cast<const float*>(&z);
    bt.depth_before = job.depth_test ? reinterpret_cast<const float*>(&trace_depth) : nullptr;
    bt.depth = reinterpret_cast<const float*>(&trace_tested);
    bt.varyings = vary;
    bt.K = vary ? K : 0;
    bt.colors = colors;
    bt.N = colors ? N : 0;
    trace_block(*job.trace, job.trace_draw, bt);
  };
  if constexpr (early && !Place::packed) {
    if (job.depth_test && !tested) {
      cov = early_depth_test<Wide>(job, place, z, cov, counters);
      if (!cov) {
        if (traced) trace(0, 0, 0, nullptr, nullptr);
        return;
      }
    }
  }
  counters.blocks += 1;
  counters.fragments += __builtin_popcount(cov);
  if constexpr (!Place::packed) {
    helpers = helper_lanes(cov) & place.area(*job.sp);
    counters.helpers += __builtin_popcount(helpers);
  }
  const uint32_t shaded = cov;

  // Perspective-correct weights (GL 4.5 §14.6.1 eq. 14.9) from the homogeneous planes
  // (setup.h): a_k = b_k / w, 1/w = sum a_k, so b_k = a_k / (1/w).
  const vfloat a1 = tri.a1(0) + tri.a1(1) * dx + tri.a1(2) * dy;
  const vfloat a2 = tri.a2(0) + tri.a2(1) * dx + tri.a2(2) * dy;
  const vfloat q = tri.q(0) + tri.q(1) * dx + tri.q(2) * dy;
  const vfloat r = vfloat(1.0f) / q;
  const vfloat p1 = a1 * r, p2 = a2 * r;

  V vary;
  FragmentInputs<vfloat, V> gl;
  if constexpr (K > 0) {
    vfloat* vl = reinterpret_cast<vfloat*>(&vary);
    for (int k = 0; k < K; ++k) {
      switch (program_interpolation<P>(k)) {
        case Interp::smooth: vl[k] = tri.f0(k) + p1 * tri.d1(k) + p2 * tri.d2(k); break;
        case Interp::noperspective:  // window-space weights: a_k w_k
          vl[k] = tri.f0(k) + a1 * tri.w1() * tri.d1(k) + a2 * tri.w2() * tri.d2(k);
          break;
        case Interp::flat: vl[k] = tri.f0(k); break;
      }
    }
    if constexpr (program_uses_derivatives<P>()) {
      // Fine derivatives (GLSL 4.50 §8.14.1): differences within the 2x2 quad, helper
      // lanes included; the left/bottom pixel of a pair gets the same value as its neighbour.
      vfloat* ddx = reinterpret_cast<vfloat*>(&gl.dFdx);
      vfloat* ddy = reinterpret_cast<vfloat*>(&gl.dFdy);
      const simd_detail::v16i xi = __builtin_convertvector(kLaneX, simd_detail::v16i);
      const simd_detail::v16i yi = __builtin_convertvector(kLaneY, simd_detail::v16i);
      const vmask right = vmask((xi & 1) != 0), top = vmask((yi & 1) != 0);
      for (int k = 0; k < K; ++k) {
        const vfloat sx = quad_swap_x(vl[k]), sy = quad_swap_y(vl[k]);
        ddx[k] = select(right, vl[k] - sx, sx - vl[k]);
        ddy[k] = select(top, vl[k] - sy, sy - vl[k]);
      }
    }
  }
  gl.gl_FragCoord = tvec4<vfloat>(fx, fy, z, q);
  if (traced) bt.frag_w = reinterpret_cast<const float*>(&gl.gl_FragCoord.w);
  gl.gl_FrontFacing = tri.front();
  gl.gl_PrimitiveID = tri.prim_id();

  FragmentOutputs<vfloat, N> out;
  out.gl_FragDepth = z;
  if constexpr (!Scalar) {
    prog.fragment(vary, gl, out);
    if constexpr (program_discards<P>()) cov &= ~lane_bits<Wide>(out.discarded);
  } else {
    // Reference path: the same inputs, one covered lane at a time through fragment<float>.
    for (int i = 0; i < 16; ++i) {
      if (!(cov >> i & 1u)) continue;
      Vs vs;
      FragmentInputs<float, Vs> g;
      if constexpr (K > 0) {
        float* vsf = reinterpret_cast<float*>(&vs);
        const vfloat* vl = reinterpret_cast<const vfloat*>(&vary);
        float* gx = reinterpret_cast<float*>(&g.dFdx);
        float* gy = reinterpret_cast<float*>(&g.dFdy);
        const vfloat* ddx = reinterpret_cast<const vfloat*>(&gl.dFdx);
        const vfloat* ddy = reinterpret_cast<const vfloat*>(&gl.dFdy);
        for (int k = 0; k < K; ++k) {
          vsf[k] = vl[k][i];
          gx[k] = ddx[k][i];
          gy[k] = ddy[k][i];
        }
      }
      g.gl_FragCoord = tvec4<float>(fx[i], fy[i], z[i], q[i]);
      g.gl_FrontFacing = gl.gl_FrontFacing[i];
      g.gl_PrimitiveID = gl.gl_PrimitiveID[i];
      FragmentOutputs<float, N> o;
      o.gl_FragDepth = z[i];
      prog.fragment(vs, g, o);
      if (o.discarded) {
        cov &= ~(1u << i);
        continue;
      }
      for (int j = 0; j < N; ++j) {
        out.color[j].x.set(i, o.color[j].x);
        out.color[j].y.set(i, o.color[j].y);
        out.color[j].z.set(i, o.color[j].z);
        out.color[j].w.set(i, o.color[j].w);
        out.ucolor[j].set(i, o.ucolor[j]);
      }
      out.gl_FragDepth.set(i, o.gl_FragDepth);
    }
  }
  const float* trace_vary = nullptr;
  if constexpr (K > 0) trace_vary = reinterpret_cast<const float*>(&vary);
  const float* trace_colors = reinterpret_cast<const float*>(&out.color[0]);
  static_assert(sizeof(tvec4<vfloat>) == 4 * sizeof(vfloat));
  counters.discarded += __builtin_popcount(shaded & ~cov);
  if (!cov) {
    if (traced) trace(shaded, 0, 0, trace_vary, nullptr);
    return;
  }
  const uint32_t kept = cov;

  if constexpr (!early) {
    if (job.depth_test) {
      const vfloat zf = program_writes_depth<P>() ? saturate<Wide>(out.gl_FragDepth) : z;
      const vfloat d = place.load(depth, dpitch);
      cov &= lane_bits<Wide>(depth_compare(st.depth_func, zf, d));
      counters.late_depth_rejects += __builtin_popcount(kept & ~cov);
      if (traced) trace_tested = zf;
      if (!cov) {
        if (traced) trace(shaded, kept, 0, trace_vary, trace_colors);
        return;
      }
      if (st.depth_write) place.store(depth, dpitch, zf, cov);
    }
  }
  counters.written += __builtin_popcount(cov);
  for (int j = 0; j < N; ++j) {
    if (Texture* tex = job.fb.color[j]) merge_color<N, Wide>(job, j, *tex, out, place, cov);
  }
  if (traced) trace(shaded, kept, cov, trace_vary, trace_colors);
}

// f0, d1 and d2 of make_varyings for the n <= 16 varyings of vertices a, b and c, three
// vectors each (AVX-512, masked to the n): `flat` has bit k for each flat varying k (f0 =
// pv[k], the provoking vertex's, d1 = d2 = +0). The same IEEE subtractions as the scalar
// loop, so the same bits. (The scalar loop, 27 loads, subtractions and stores a triangle
// for toon's nine, was 3.5% of the tile function's samples on the 100k torus at 1080p.)
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void vary_planes_avx512(
    const float* a, const float* b, const float* c, const float* pv, int n, uint32_t flat, float* f0, float* d1,
    float* d2) {
  const __mmask16 m = static_cast<__mmask16>((1u << n) - 1u), f = static_cast<__mmask16>(flat);
  const __m512 va = _mm512_maskz_loadu_ps(m, a), vb = _mm512_maskz_loadu_ps(m, b), vc = _mm512_maskz_loadu_ps(m, c);
  const __m512 vp = pv == c ? vc : _mm512_maskz_loadu_ps(m, pv);  // make_varyings' pv is c: folded
  _mm512_mask_storeu_ps(f0, m, _mm512_mask_blend_ps(f, va, vp));
  _mm512_mask_storeu_ps(d1, m, _mm512_maskz_sub_ps(static_cast<__mmask16>(~f), vb, va));
  _mm512_mask_storeu_ps(d2, m, _mm512_maskz_sub_ps(static_cast<__mmask16>(~f), vc, va));
}

// The varyings of t's vertices, ready for shade_block (Wide: the AVX-512 tile function's).
template <class P, bool Wide>
XH_INLINE TriVaryings<float_count<fragment_in<P>::template type>()> make_varyings(const RasterJob& job,
                                                                                  const SetupTri& t) {
  constexpr int K = float_count<fragment_in<P>::template type>();
  TriVaryings<K> tv{};
  if constexpr (K > 0) {
    const size_t stride = static_cast<size_t>(job.sp->stride);
    const float* a = job.pt + t.v[0] * stride + 4;
    const float* b = job.pt + t.v[1] * stride + 4;
    const float* c = job.pt + t.v[2] * stride + 4;
    const float* pv = c;  // the last vertex provokes (GL 4.5 §13.4)
    constexpr bool noperspective = [] {
      for (int k = 0; k < K; ++k) {
        if (program_interpolation<P>(k) == Interp::noperspective) return true;
      }
      return false;
    }();
    if constexpr (noperspective) {
      // The clip w of the original triangle's vertices 1 and 2 (gl_Position.w, just before
      // the varyings). A line's weight of its end B is a1 w_B (exact for an unclipped line),
      // and it has no vertex 2; a point's planes a1 and a2 are zero.
      if (t.kind != PrimKind::point) tv.w1 = b[-1];
      if (t.kind == PrimKind::triangle) tv.w2 = c[-1];
    }
    if constexpr (Wide && K <= kLanes) {
      constexpr uint32_t flat = [] {
        uint32_t bits = 0;
        for (int k = 0; k < K; ++k) bits |= uint32_t(program_interpolation<P>(k) == Interp::flat) << k;
        return bits;
      }();
      vary_planes_avx512(a, b, c, pv, K, flat, tv.f0, tv.d1, tv.d2);
    } else {
      for (int k = 0; k < K; ++k) {
        if (program_interpolation<P>(k) == Interp::flat) {
          tv.f0[k] = pv[k];
          tv.d1[k] = tv.d2[k] = 0.0f;
        } else {
          tv.f0[k] = a[k];
          tv.d1[k] = b[k] - a[k];
          tv.d2[k] = c[k] - a[k];
        }
      }
    }
  }
  return tv;
}

// Requests the cache lines of the bytes at addresses [first, last], for writing if Write.
template <bool Write> XH_INLINE void request_lines(uintptr_t first, uintptr_t last) {
  for (uintptr_t p = first & ~uintptr_t(63); p <= last; p += 64) {
    __builtin_prefetch(reinterpret_cast<const void*>(p), Write ? 1 : 0);
  }
}

// A post pass reads its sources around the pixel it writes, and a 64x64 tile touches
// only four or five cache lines of each 7680-byte row of a 1080p image: too few for the
// hardware prefetchers to follow, so every row came from L3 or memory at full latency
// while the block row before it was shaded. So the next block row's lines are requested
// a block row ahead: rows y0..y1, columns x0..x1 of the target, and one texel more on
// every side (3x3 kernels) of each sampled texture, scaled to its size. What does not
// change from row to row (the textures, their column ranges, bytes per texel) is worked
// out once per tile: per block row, the 16 texture slots, a call for the texel size and
// six divisions cost 6% of a pass that writes a constant, 2.5% of Sobel's.
struct PrefetchRows {
  PrefetchRows() = default;
  struct Rows {  // set by add
    const std::byte* data;
    size_t pitch;        // bytes per row
    uintptr_t lo, hi;    // byte offsets in a row of the first and last texel
    int height;
    bool source;               // a sampled texture (not the target): rows scaled, plus the margin
    int64_t num, den, margin;  // target rows y0..y1 read rows y0 * num / den ... (y1 + 1) * num / den, +- margin
  };
  Rows rows[1 + std::tuple_size_v<decltype(DrawState::textures)>];
  int n = 0;

  // The target's columns x0..x1 and every sampled texture's, scaled to its size.
  PrefetchRows(const RasterJob& job, int x0, int x1) {
    const Texture* target = job.fb.color[0];
    if (!target) return;
    add(*target, x0, x1, false, 1, 1, 0);
    // A source of another size is read at the scaled place (pixelation's block means read
    // a pixelSize times larger image: 81 cache lines a fragment block, all from memory
    // before this), with a margin of one texel per pixel step, and one texel at least.
    const int64_t tw = target->width(), th = target->height();
    for (const Texture* t : job.state->textures) {
      if (!t || t == target || t->empty()) continue;
      const int64_t sw = t->width(), sh = t->height();
      const int64_t mx = (sw + tw - 1) / tw, my = (sh + th - 1) / th;  // at least 1: t is not empty
      add(*t, int(x0 * sw / tw - mx), int((int64_t(x1) + 1) * sw / tw + mx), true, sh, th, my);
    }
  }
  void add(const Texture& t, int x0, int x1, bool source, int64_t num, int64_t den, int64_t margin) {
    const size_t bpp = format_bytes(t.format());
    x0 = std::max(x0, 0);
    x1 = std::min(x1, t.width() - 1);
    if (x0 > x1) return;
    Rows& r = rows[n++];
    r.data = t.data();
    r.pitch = size_t(t.pitch()) * bpp;
    r.lo = x0 * bpp;
    r.hi = x1 * bpp;
    r.height = t.height();
    r.source = source;
    r.num = num;
    r.den = den;
    r.margin = margin;
  }
  // Target rows y0..y1 (and the sources' rows they read).
  XH_INLINE void request(int y0, int y1) const {
    for (int k = 0; k < n; ++k) {
      const Rows& r = rows[k];
      int64_t a = y0, b = y1;
      if (r.source) {  // no division for a source as tall as the target (Sobel's)
        a = r.num == r.den ? a : a * r.num / r.den;
        b = r.num == r.den ? b + 1 : (b + 1) * r.num / r.den;
      }
      a = std::max<int64_t>(a - r.margin, 0);
      b = std::min<int64_t>(b + r.margin, r.height - 1);
      for (int64_t y = a; y <= b; ++y) {
        const std::byte* row = r.data + size_t(y) * r.pitch;
        request_lines<false>(reinterpret_cast<uintptr_t>(row + r.lo), reinterpret_cast<uintptr_t>(row + r.hi));
      }
    }
  }
};

// Lines, points and quad batches shade through one out-of-line copy of shade_block per
// ISA (the triangle loop keeps its own inlined copy for whole blocks): compile time and
// code size stay bounded while every copy is still compiled for its instruction set.
// (Inlining the batch's copy too made toon's tile function 2.4 times larger, spilling
// and slower than before batching.)
template <class P, bool Scalar, class Place>
__attribute__((noinline)) XH_FLATTEN void shade_block_generic(
    const RasterJob& job, const P& prog, const SetupTri& t,
    const TriVaryings<float_count<fragment_in<P>::template type>()>& tv, const Place& place, uint32_t cov,
    RasterCounters& counters, bool tested) {
  shade_block<P, Scalar, false>(job, prog, OneTri<float_count<fragment_in<P>::template type>()>{t, tv}, place, cov,
                                counters, tested);
}
template <class P, bool Scalar, class Place>
__attribute__((noinline, target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN void shade_block_avx512(
    const RasterJob& job, const P& prog, const SetupTri& t,
    const TriVaryings<float_count<fragment_in<P>::template type>()>& tv, const Place& place, uint32_t cov,
    RasterCounters& counters, bool tested) {
  shade_block<P, Scalar, true>(job, prog, OneTri<float_count<fragment_in<P>::template type>()>{t, tv}, place, cov,
                               counters, tested);
}
template <class P, bool Scalar, bool Wide, class Place>
XH_INLINE void shade_block_outlined(const RasterJob& job, const P& prog, const SetupTri& t,
                                    const TriVaryings<float_count<fragment_in<P>::template type>()>& tv,
                                    const Place& place, uint32_t cov, RasterCounters& counters,
                                    bool tested = false) {
  if constexpr (Wide) shade_block_avx512<P, Scalar>(job, prog, t, tv, place, cov, counters, tested);
  else shade_block_generic<P, Scalar>(job, prog, t, tv, place, cov, counters, tested);
}

// ---- Pixel packing (fast path, programs without derivatives) ----
//
// In a dense mesh a triangle covers a pixel or two of each 4x4 block it touches: the
// 1M-triangle torus at 1080p has 1.9 fragments per triangle, and shading each block 16
// lanes wide ran the fragment stage some 450k times for 658k fragments. A program that
// takes no derivatives has no use for a lane's neighbours, so the covered pixels of partly
// covered blocks, of successive triangles, are packed into one group of 16 lanes, each lane
// with its own triangle's parameters (PackedTris), and shaded together.
//
// Same bits: each lane computes with the same operands as in its own block. The table
// holds every value plus +0, as vfloat's broadcast makes it (so a -0 becomes +0 here too),
// and a lane's pixel centre is the same exact float.
//
// Same order (every pixel sees its fragments in submission order, as on one thread): the
// early depth test and depth write are done when a block's pixels are packed, in block
// form, so later triangles test against them at once; only the colours wait. A pixel
// already in the pack flushes it before it is packed again, and so does a whole block that
// is shaded directly over a waiting pixel, a line or a point, and the end of the tile.
// Hence only programs whose depth test may come first (no discard, no depth written).
// Blocks with at most this many pixels covered are packed; fuller ones are shaded as
// blocks, where the lanes the pack would save cost less than packing them (the 6k torus at
// 1080p, whose triangles are some 60 pixels: raster 3.25 -> 3.92 ms when every partly covered
// block was packed).
inline constexpr int kPackMost = 8;
// Tiles with fewer primitives binned than this (a mean of 16 pixels of the tile or more
// per primitive) are not packed: with a cheap fragment stage, packing their few sparse
// blocks cost more than it saved. Diffuse on the 6k torus, 2 threads, AVX-512: 2.34 ms
// unpacked, 2.62 ms with every tile packed, 2.36 ms so (1920x1080; 0.88, 0.99 and 0.90 ms
// at 512x512), while the 1M torus keeps its gain (32.8, 31.7 and 31.9 ms).
inline constexpr size_t kPackTileMin = 256;
// A costly fragment stage (program_costly_fragment) saves more with every lane, and its
// tiles are packed from a mean of 64 pixels per primitive. The 100k torus's tiles at 1080p
// hold mostly 64 to 256 (triangles of some 13 pixels): toon there 7.24 -> 6.80 ms, Gooch
// 7.17 -> 6.81 on 2 threads (256 against 64, two runs each), with no frame of toon or Gooch
// on the teapot or the 6k torus slower by more than 0.01 ms. Diffuse and rim (one
// normalization, no specular term) keep 256: there packing those tiles cost the teapot
// 2.13 -> 2.21 ms (diffuse) and 2.26 -> 2.30 (rim) at 1080p.
inline constexpr size_t kPackTileMinCostly = 64;
template <class P>
inline constexpr size_t kPackTileMinFor = program_costly_fragment<P>() ? kPackTileMinCostly : kPackTileMin;
template <class P, bool Scalar>
inline constexpr bool kPackPixels = !Scalar && !program_uses_derivatives<P>() && kEarlyDepth<P> && !is_post_pass<P>;

// AVX-512 gather and masked scatter of 32-bit texels at offsets idx (in texels; an image
// has fewer than 2^31). Not always_inline, with the target: flatten inlines them into the
// AVX-512 copies (see bits_avx512).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void gather_avx512(
    simd_detail::v16i& out, const void* base, const simd_detail::v16i& idx) {
  // The masked form with a zero source: the plain one's undefined source draws GCC 12's
  // -Wmaybe-uninitialized from inside its header.
  out = reinterpret_cast<simd_detail::v16i>(
      _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), 0xFFFF, reinterpret_cast<__m512i>(idx), base, 4));
}
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void scatter_avx512(
    void* base, uint32_t cov, const simd_detail::v16i& idx, const simd_detail::v16i& v) {
  _mm512_mask_i32scatter_epi32(base, static_cast<__mmask16>(cov), reinterpret_cast<__m512i>(idx),
                               reinterpret_cast<__m512i>(v), 4);
}
// The lanes `cov` of v stored one after another from dst (lowest lane first), and zeros
// after them up to dst[15]: dst must have room for 16. Compressed in a register and
// stored whole: the compressing store (vpcompressd to memory) is microcoded on Zen 4 and 5,
// and the sample right after each of the pack's two was 7% of the tile function's on the
// 100k torus.
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void compress_avx512(
    int32_t* dst, uint32_t cov, const simd_detail::v16i& v) {
  _mm512_storeu_si512(dst, _mm512_maskz_compress_epi32(static_cast<__mmask16>(cov), reinterpret_cast<__m512i>(v)));
}

// Lanes of a pack: pixel (px[i], py[i]); unused lanes repeat lane 0 (loads stay in the
// image; stores never write them).
template <bool Wide>
struct PackPlace {
  static constexpr bool batch = true;
  static constexpr bool packed = true;
  const int32_t* px;
  const int32_t* py;
  XH_INLINE vint lanes(const int32_t* p) const {
    vint r;
    std::memcpy(&r.v, p, sizeof(r.v));
    return r;
  }
  XH_INLINE vfloat fx() const { return to_float(lanes(px)) + vfloat(0.5f); }
  XH_INLINE vfloat fy() const { return to_float(lanes(py)) + vfloat(0.5f); }
  XH_INLINE size_t texel(int i, int pitch) const {
    return static_cast<size_t>(py[i]) * pitch + static_cast<size_t>(px[i]);
  }
  XH_INLINE simd_detail::v16i offsets(int pitch) const { return lanes(py).v * pitch + lanes(px).v; }
  template <class E> XH_INLINE auto load(const E* img, int pitch) const {
    static_assert(sizeof(E) == 4);
    simd_detail::v16i v;
    if constexpr (Wide) {
      gather_avx512(v, img, offsets(pitch));
    } else {
      alignas(64) E t[16];
      for (int i = 0; i < 16; ++i) t[i] = img[texel(i, pitch)];
      std::memcpy(&v, t, sizeof(v));
    }
    if constexpr (std::is_same_v<E, float>) return vfloat(reinterpret_cast<simd_detail::v16f>(v));
    else return vint(v);
  }
  // What the lanes held (`old`) is not needed: only the lanes `cov` are scattered.
  template <class E, class W> XH_INLINE void store(E* img, int pitch, W w, uint32_t cov, W /*old*/) const {
    store(img, pitch, w, cov);
  }
  template <class E, class W> XH_INLINE void store(E* img, int pitch, W w, uint32_t cov) const {
    static_assert(sizeof(E) == 4 && sizeof(w.v) == 64);
    if constexpr (Wide) {
      simd_detail::v16i v;
      std::memcpy(&v, &w.v, sizeof(v));
      scatter_avx512(img, cov, offsets(pitch), v);
    } else {
      for (uint32_t m = cov; m; m &= m - 1) {
        const int i = __builtin_ctz(m);
        img[texel(i, pitch)] = static_cast<E>(w[i]);
      }
    }
  }
};

template <class P, bool Wide> struct PixelPack;
template <class P, bool Wide> XH_INLINE void shade_pack(const PixelPack<P, Wide>& pk, uint32_t cov);

// Up to 16 pixels of up to 16 triangles waiting to be shaded, in one tile.
template <class P, bool Wide>
struct PixelPack {
  static constexpr int K = float_count<fragment_in<P>::template type>();
  // Rows of the table: one value per triangle slot.
  enum : int {
    kOx, kOy, kZ, kA1 = kZ + 3, kA2 = kA1 + 3, kQ = kA2 + 3, kW1 = kQ + 3, kW2, kFront, kPrim,
    kF0, kD1 = kF0 + K, kD2 = kD1 + K, kRows = kD2 + K
  };
  const RasterJob& job;
  const P& prog;
  RasterCounters& counters;
  const int tx0, ty0;  // the tile's lower-left pixel
  alignas(64) float tab[kRows][kLanes] = {};
  // Twice the lanes: add writes whole vectors from lane n.
  alignas(64) int32_t px[2 * kLanes] = {}, py[2 * kLanes] = {}, slot[2 * kLanes] = {};
  // The waiting pixels, per 4x4 block of the tile: bit i is lane i of block (bx - tx0,
  // by - ty0) / 4, as in `cov`. (Kept as a bit row per pixel row, every mark and overlap
  // test took four shifts and read-modify-writes of 64-bit rows: 8% of the tile function's
  // samples on the 100k-triangle torus at 1080p.)
  uint16_t pending[kTileSize / 4][kTileSize / 4] = {};
  // The blocks of `pending` marked since the last flush, which clears them (a few a group:
  // the pixels' 16 blocks, one by one, cost more). One entry per block added (per pixel on
  // the generic path): at most 16 a group, and the rest of a block flush_full carries over.
  uint16_t* marked[2 * kLanes] = {};
  int num_marked = 0;
  int most = kPackMost;              // blocks with at most this many pixels are packed (0: none)
  int n = 0, slots = 0;              // lanes and triangles in use
  const SetupTri* last = nullptr;    // the triangle in slot slots - 1

  PixelPack(const RasterJob& j, const P& p, RasterCounters& c, int x0, int y0)
      : job(j), prog(p), counters(c), tx0(x0), ty0(y0) {}

  // Whether a pixel of `cov` in the block at (bx, by) is waiting.
  XH_INLINE bool overlaps(int bx, int by, uint32_t cov) const {
    return n != 0 && (block_pending(bx, by) & cov) != 0;
  }
  // The pixels `cov` of the block at (bx, by), of triangle t, depth-tested already.
  XH_INLINE void add(const SetupTri& t, const TriVaryings<K>& tv, int bx, int by, uint32_t cov) {
    if (overlaps(bx, by, cov)) flush();
    if constexpr (Wide) {
      // Whole vectors, no loop per lane: the block's lanes go in from lane n (the arrays
      // have room for 32), and a group that fills is shaded at once, the lanes past it
      // moved down to start the next. (Filled lane by lane, the one block of each group
      // that did not fit cost a loop with a branch per pixel.)
      if (last != &t) new_slot(t, tv);
      using simd_detail::v16i;
      const v16i x = vint(bx).v + __builtin_convertvector(kLaneX, v16i);
      const v16i y = vint(by).v + __builtin_convertvector(kLaneY, v16i);
      compress_avx512(px + n, cov, x);
      compress_avx512(py + n, cov, y);
      const v16i s = vint(slots - 1).v;
      std::memcpy(slot + n, &s, sizeof(s));  // lanes past the block's are overwritten or unused
      n += __builtin_popcount(cov);
      mark_pending(bx, by, cov);
      if (n >= kLanes) flush_full(t, tv, bx, by, cov);
      return;
    }
    for (uint32_t m = cov; m; m &= m - 1) {
      if (n == kLanes) flush();
      if (last != &t) new_slot(t, tv);
      const int i = __builtin_ctz(m);
      const int x = bx + (i & 3), y = by + (i >> 2);
      px[n] = x;
      py[n] = y;
      slot[n] = slots - 1;
      ++n;
      mark_pending(bx, by, 1u << i);
    }
  }
  XH_INLINE void new_slot(const SetupTri& t, const TriVaryings<K>& tv) {
    const int s = slots++;
    last = &t;
    auto put = [&](int row, float v) { tab[row][s] = 0.0f + v; };  // vfloat(float): -0 -> +0
    put(kOx, t.ox());
    put(kOy, t.oy());
    for (int i = 0; i < 3; ++i) {
      put(kZ + i, t.z[i]);
      put(kA1 + i, t.a1[i]);
      put(kA2 + i, t.a2[i]);
      put(kQ + i, t.q[i]);
    }
    put(kW1, tv.w1);
    put(kW2, tv.w2);
    tab[kFront][s] = __builtin_bit_cast(float, t.front ? int32_t(-1) : int32_t(0));
    tab[kPrim][s] = __builtin_bit_cast(float, static_cast<int32_t>(t.prim_id));
    for (int k = 0; k < K; ++k) {
      put(kF0 + k, tv.f0[k]);
      put(kD1 + k, tv.d1[k]);
      put(kD2 + k, tv.d2[k]);
    }
  }
  // The pixels `cov` of the block at (bx, by) are waiting.
  XH_INLINE void mark_pending(int bx, int by, uint32_t cov) {
    uint16_t& b = block_pending(bx, by);
    b |= static_cast<uint16_t>(cov);
    marked[num_marked++] = &b;
  }
  // The waiting pixels of the block that holds pixel (x, y).
  XH_INLINE uint16_t& block_pending(int x, int y) { return pending[(y - ty0) >> 2][(x - tx0) >> 2]; }
  XH_INLINE uint16_t block_pending(int x, int y) const { return pending[(y - ty0) >> 2][(x - tx0) >> 2]; }
  // Shades the first 16 waiting pixels, once add has put the pixels `cov` of t's block at
  // (bx, by) in from lane n - popcount(cov): those past lane 15 (the block's last ones)
  // wait on, in the next group.
  XH_INLINE void flush_full(const SetupTri& t, const TriVaryings<K>& tv, int bx, int by, uint32_t cov) {
    const int rest = n - kLanes;
    // The block's lanes are in lane order: those that wait are its pixels from the one in
    // lane 16 up.
    const uint32_t waiting = rest > 0 ? cov & ~((1u << ((py[kLanes] - by) * 4 + (px[kLanes] - bx))) - 1u) : 0u;
    n = kLanes;
    flush();  // clears the pending block of the waiting pixels too: marked again below
    if (rest > 0) {
      new_slot(t, tv);
      std::memcpy(px, px + kLanes, sizeof(int32_t) * kLanes);
      std::memcpy(py, py + kLanes, sizeof(int32_t) * kLanes);
      std::memset(slot, 0, sizeof(int32_t) * kLanes);
      n = rest;
      mark_pending(bx, by, waiting);
    }
  }
  // Shades the waiting pixels.
  XH_INLINE void flush() {
    if (n == 0) return;
    for (int i = n; i < kLanes; ++i) {
      px[i] = px[0];
      py[i] = py[0];
      slot[i] = 0;
    }
    shade_pack<P, Wide>(*this, n == kLanes ? 0xFFFFu : (1u << n) - 1u);
    for (int i = 0; i < num_marked; ++i) *marked[i] = 0;  // the waiting pixels' blocks
    num_marked = 0;
    n = slots = 0;
    last = nullptr;
  }
};

// Each lane's own triangle's values: the table's row, permuted by the lanes' slots.
template <class P, bool Wide>
struct PackedTris {
  using Pack = PixelPack<P, Wide>;
  const Pack& pk;
  simd_detail::v16i slot;
  explicit PackedTris(const Pack& p) : pk(p) { std::memcpy(&slot, p.slot, sizeof(slot)); }
  XH_INLINE simd_detail::v16f row(int r) const {
    simd_detail::v16f v;
    std::memcpy(&v, pk.tab[r], sizeof(v));
    return __builtin_shuffle(v, slot);
  }
  XH_INLINE vfloat ox() const { return vfloat(row(Pack::kOx)); }
  XH_INLINE vfloat oy() const { return vfloat(row(Pack::kOy)); }
  XH_INLINE vfloat z(int i) const { return vfloat(row(Pack::kZ + i)); }
  XH_INLINE vfloat a1(int i) const { return vfloat(row(Pack::kA1 + i)); }
  XH_INLINE vfloat a2(int i) const { return vfloat(row(Pack::kA2 + i)); }
  XH_INLINE vfloat q(int i) const { return vfloat(row(Pack::kQ + i)); }
  XH_INLINE vfloat w1() const { return vfloat(row(Pack::kW1)); }
  XH_INLINE vfloat w2() const { return vfloat(row(Pack::kW2)); }
  XH_INLINE vfloat f0(int k) const { return vfloat(row(Pack::kF0 + k)); }
  XH_INLINE vfloat d1(int k) const { return vfloat(row(Pack::kD1 + k)); }
  XH_INLINE vfloat d2(int k) const { return vfloat(row(Pack::kD2 + k)); }
  XH_INLINE vint bits(int r) const {
    const simd_detail::v16f v = row(r);
    vint i;
    std::memcpy(&i.v, &v, sizeof(v));
    return i;
  }
  XH_INLINE vmask front() const { return vmask(bits(Pack::kFront).v != 0); }
  XH_INLINE vint prim_id() const { return bits(Pack::kPrim); }
};

// A pack is shaded by one out-of-line copy of shade_block per ISA (as lines and batches
// are): it is flushed from several places in the tile loop.
template <class P>
__attribute__((noinline)) XH_FLATTEN void shade_pack_generic(const PixelPack<P, false>& pk, uint32_t cov) {
  shade_block<P, false, false>(pk.job, pk.prog, PackedTris<P, false>(pk), PackPlace<false>{pk.px, pk.py}, cov,
                               pk.counters);
}
template <class P>
__attribute__((noinline, target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN void shade_pack_avx512(
    const PixelPack<P, true>& pk, uint32_t cov) {
  shade_block<P, false, true>(pk.job, pk.prog, PackedTris<P, true>(pk), PackPlace<true>{pk.px, pk.py}, cov,
                              pk.counters);
}
template <class P, bool Wide> XH_INLINE void shade_pack(const PixelPack<P, Wide>& pk, uint32_t cov) {
  if constexpr (Wide) shade_pack_avx512<P>(pk, cov);
  else shade_pack_generic<P>(pk, cov);
}

// What programs that do not pack pass for the pack.
struct NoPack {
  template <class... A> explicit NoPack(const A&...) {}
  void flush() {}
};
template <class P, bool Scalar, bool Wide>
using PackFor = std::conditional_t<kPackPixels<P, Scalar>, PixelPack<P, Wide>, NoPack>;

// Which programs shade the quads of partly covered blocks in batches: those whose fragment
// stage samples textures (it takes derivatives), where a lane is expensive enough for a
// batch's scattered depth and colour accesses (two 8-byte rows per quad) to pay. For the
// cheap surface shaders they did not: the batches cut the groups shaded by 18-37% (the
// 1M and 6k tori, the teapot at 512x512) but toon on the 1M torus went from 60-68 to
// 70-72 ms, while hatching gained 7-15%. The reference path shades whole blocks.
template <class P, bool Scalar>
inline constexpr bool kBatchQuads = !Scalar && program_uses_derivatives<P>();

// The early depth test of the lanes `cov` of triangle t's block at `place`, before it is
// shaded (the pack's and the batches' blocks). The lanes that pass.
template <bool Wide, int K>
XH_INLINE uint32_t early_depth_test_block(const RasterJob& job, const SetupTri& t, const TriVaryings<K>& tv,
                                          const BlockPlace& place, uint32_t cov, RasterCounters& counters) {
  const OneTri<K> one{t, tv};
  const vfloat z = window_depth<Wide>(one, place.fx() - one.ox(), place.fy() - one.oy());
  return early_depth_test<Wide>(job, place, z, cov, counters);
}

// What becomes of a block of triangle t with coverage `cov` (after the edge tests): its
// pixels wait in the pack, its partly covered quads in the batch, or it is shaded.
// `whole`: what a whole block reads of the triangle (OneTri, or a BroadcastTri).
template <class P, bool Scalar, bool Wide, int K, class Whole>
XH_INLINE void raster_block(const RasterJob& job, const P& prog, const SetupTri& t, const TriVaryings<K>& tv,
                            const Whole& whole, int bx, int by, uint32_t cov, RasterCounters& counters,
                            PackFor<P, Scalar, Wide>& pack, QuadBatch& batch) {
  const BlockPlace place{bx, by};
  if constexpr (kPackPixels<P, Scalar>) {
    // A partly covered block's pixels wait in the pack, past the early depth test
    // (PixelPack); a whole block is shaded at once, after the pixels it would cover.
    if (__builtin_popcount(cov) <= pack.most) {
      if (job.depth_test) {
        cov = early_depth_test_block<Wide>(job, t, tv, place, cov, counters);
        if (!cov) return;
      }
      counters.helpers += __builtin_popcount(helper_lanes(cov) & place.area(*job.sp));
      pack.add(t, tv, bx, by, cov);
      return;
    }
    if (pack.overlaps(bx, by, cov)) pack.flush();
  }
  if constexpr (kBatchQuads<P, Scalar>) {
    // In a batch.tested triangle, the block's early depth test comes before its quads are
    // batched, so that a quad none of whose pixels pass takes no slot: hidden surfaces (the
    // teapot's inside, drawn after its outside) are not shaded. The same results as
    // testing the batch: its quads are this triangle's, which never overlap, and it is
    // shaded before the triangle's next block is tested. A quad with some pixels that pass
    // is shaded whole, the others as its helpers, as it would be in its block.
    if constexpr (kEarlyDepth<P>) {
      if (batch.tested) {
        cov = early_depth_test_block<Wide>(job, t, tv, place, cov, counters);
        if (!cov) return;
      }
    }
    const uint32_t quads = covered_quads(cov);
    if (quads != 0x0505u) {
      for (uint32_t m = quads; m; m &= m - 1) {
        if (batch.add(bx, by, __builtin_ctz(m), cov)) {
          shade_block_outlined<P, Scalar, Wide>(job, prog, t, tv, batch, batch.covered, counters, batch.tested);
          batch.clear();
        }
      }
      return;
    }
  }
  // batch.tested: its lanes passed the test above (never set for other programs).
  shade_block<P, Scalar, Wide>(job, prog, whole, place, cov, counters, batch.tested);
}

// A triangle's last, partly filled quad batch (kBatchQuads).
template <class P, bool Scalar, bool Wide, int K>
XH_INLINE void finish_batch(const RasterJob& job, const P& prog, const SetupTri& t, const TriVaryings<K>& tv,
                            QuadBatch& batch, RasterCounters& counters) {
  if constexpr (kBatchQuads<P, Scalar>) {
    if (batch.n > 0) {
      batch.pad();
      // batch.tested: its quads passed the early depth test in raster_block.
      shade_block_outlined<P, Scalar, Wide>(job, prog, t, tv, batch, batch.covered, counters, batch.tested);
    }
  }
}

// Each lane's offset from its block's corner in each edge function of t: A dx + B dy for
// the lane's (dx, dy) in sub-pixels, where the caller knows these fit 32 bits.
XH_INLINE void lane_steps(const SetupTri& t, simd_detail::v16i (&step)[3]) {
  using simd_detail::v16i;
  const v16i lane_x = __builtin_convertvector(kLaneX, v16i) * kSubpixels;
  const v16i lane_y = __builtin_convertvector(kLaneY, v16i) * kSubpixels;
  for (int k = 0; k < 3; ++k) step[k] = lane_x * t.A[k] + lane_y * t.B[k];
}

// Coverage of a triangle whose pixels [x0, x1] x [y0, y1] lie in the 4x4 blocks from
// (bx0, by0) (a box of at most 16 x 16 pixels), where every edge value over those 16x16
// pixel centres fits 32 bits: cov[4 r + c] is the mask of the block in row r and column c
// of the box, and bit 4 r + c of `blocks` says whether it is covered at all (so the caller
// walks the covered blocks in raster order by their bits: a branch per block on its mask
// mispredicted, a 13-pixel triangle touching some four blocks of its box's one to nine).
// False where a value may not fit (a large triangle's corner in this tile). The common
// case of a dense mesh (about 95% of the 100k torus's triangles at 1080p, nearly all of
// the 1M torus's): the block loop's whole-block accept and reject, branches on each edge
// at each block, mispredict there; three edge tests without branches cost less. They give
// the same masks: a sample is inside iff all three values are >= 0, iff their OR is.
// `own_box`: [x0, x1] x [y0, y1] is the triangle's box as setup made it, cut neither by
// the tile nor by the render area (unclipped_box), so no sample outside it passes the
// edge tests and the blocks need no clip to it.
template <bool Wide>
XH_INLINE bool small_coverage(const SetupTri& t, int bx0, int by0, int x0, int y0, int x1, int y1, bool own_box,
                              uint32_t cov[16], uint32_t& blocks) {
  using simd_detail::v16i;
  // A triangle whose whole box is one pixel covers it: setup keeps a triangle with a box
  // of up to kSmallBox centres only if one of them is inside (setup.cpp finish_piece, or
  // the triage's same test). Such triangles are a large part of the 1M torus's at 512x512
  // (frame 11.98 -> 11.61 ms on 2 threads without the edge tests).
  if (t.x0 == t.x1 && t.y0 == t.y1) {
    cov[0] = 1u << ((y0 - by0) * 4 + (x0 - bx0));
    blocks = 1;
    return true;
  }
  const int64_t sx = pixel_centre(bx0), sy = pixel_centre(by0);
  int32_t e[3];
  for (int k = 0; k < 3; ++k) {
    // Values move from e(bx0, by0) by at most (|A| + |B|) 15 kSubpixels over the 16x16
    // centres; below 2^30 each, |value| < 2^31 everywhere, and so every partial sum below.
    const int64_t ek = edge_at(t, k, sx, sy);
    const int64_t span = (std::abs(int64_t(t.A[k])) + std::abs(int64_t(t.B[k]))) * 15 * kSubpixels;
    if (span >= (int64_t(1) << 30) || ek >= (int64_t(1) << 30) || ek <= -(int64_t(1) << 30)) return false;
    e[k] = static_cast<int32_t>(ek);
  }
  v16i step[3];
  lane_steps(t, step);
  // The lanes of each block column and block row inside [x0, x1] x [y0, y1] (rect_mask's
  // halves): once per triangle, not per block (rect_mask in the loop was 5% of the tile
  // function's samples on the 100k torus at 1080p, where a triangle touches four blocks).
  uint32_t column[4], row[4];
  for (int i = 0; i < 4; ++i) {
    column[i] = own_box ? 0xFFFFu : column_mask(bx0 + 4 * i, x0, x1);
    row[i] = own_box ? 0xFFFFu : row_mask(by0 + 4 * i, y0, y1);
  }
  blocks = 0;
  for (int r = 0, by = by0; by <= y1; by += 4, ++r) {
    for (int c = 0, bx = bx0; bx <= x1; bx += 4, ++c) {
      const int32_t ox = (bx - bx0) * kSubpixels, oy = (by - by0) * kSubpixels;
      v16i any_out = v16i{};
      for (int k = 0; k < 3; ++k) any_out |= vint(e[k] + t.A[k] * ox + t.B[k] * oy).v + step[k];
      const int j = 4 * r + c;
      cov[j] = column[c] & row[r] & ~lane_bits<Wide>(vmask(any_out < 0));
      blocks |= uint32_t(cov[j] != 0) << j;
    }
  }
  return true;
}

// Whether the pixel-centre box of triangle t, as setup made it, lies inside the tile's
// rectangle [rx0, rx1] x [ry0, ry1] and was not cut by the render area: setup makes it
// the box of the corners (which holds every centre inside the triangle: the triangle is
// their convex hull) cut by the area, and a side strictly inside the area was not cut.
// Then every centre that passes the edge tests lies in the box.
XH_INLINE bool unclipped_box(const SetupTri& t, const SetupParams& sp, int rx0, int ry0, int rx1, int ry1) {
  return t.x0 >= rx0 && t.x1 <= rx1 && t.y0 >= ry0 && t.y1 <= ry1 && t.x0 > sp.area_x0 && t.x1 < sp.area_x1 &&
         t.y0 > sp.area_y0 && t.y1 < sp.area_y1;
}

template <class P, bool Scalar, bool Wide>
XH_INLINE void raster_triangle(const RasterJob& job, const P& prog, const SetupTri& t, int rx0, int ry0, int rx1, int ry1,
                               RasterCounters& counters, PackFor<P, Scalar, Wide>& pack) {
  constexpr int K = float_count<fragment_in<P>::template type>();
  const int x0 = std::max<int>(t.x0, rx0), x1 = std::min<int>(t.x1, rx1);
  const int y0 = std::max<int>(t.y0, ry0), y1 = std::min<int>(t.y1, ry1);
  if (x0 > x1 || y0 > y1) return;
  // The fast path of a sampling program gathers the quads of blocks the triangle covers
  // only in part, four at a time (kBatchQuads). Their early depth test comes first once the
  // tile has rejected a fragment: where nothing is hidden, testing each block cost more
  // than testing each batch (hatching on the 6k torus at 2 threads, 6.00 / 5.98 -> 6.14 /
  // 6.07 ms at 1080p with every triangle tested first), while the teapot, whose inside is
  // hidden, gained (4.30 / 4.29 -> 4.07 / 4.06 ms). Decided per triangle: a batch is one
  // triangle's.
  [[maybe_unused]] QuadBatch batch;
  if constexpr (kBatchQuads<P, Scalar> && kEarlyDepth<P>) {
    batch.tested = job.depth_test && counters.early_depth_rejects > 0;
  }

  const int bx0 = x0 & ~3, by0 = y0 & ~3;
  uint32_t small[16];
  uint32_t blocks = 0;
  if (x1 - bx0 < 16 && y1 - by0 < 16 &&
      small_coverage<Wide>(t, bx0, by0, x0, y0, x1, y1, unclipped_box(t, *job.sp, rx0, ry0, rx1, ry1), small, blocks)) {
    if (!blocks) return;  // its varyings unread
    const TriVaryings<K> tv = make_varyings<P, Wide>(job, t);
    for (uint32_t m = blocks; m; m &= m - 1) {  // raster order: row by row, lowest bit first
      const int j = __builtin_ctz(m);
      raster_block<P, Scalar, Wide>(job, prog, t, tv, OneTri<K>{t, tv}, bx0 + 4 * (j & 3), by0 + 4 * (j >> 2), small[j],
                                    counters, pack, batch);
    }
    finish_batch<P, Scalar, Wide>(job, prog, t, tv, batch, counters);
    return;
  }

  const TriVaryings<K> tv = make_varyings<P, Wide>(job, t);
  // The reference path keeps OneTri (tracing reads its triangle).
  using Whole = std::conditional_t<Scalar || kBatchQuads<P, Scalar>, OneTri<K>, BroadcastTri<K>>;
  const Whole whole(OneTri<K>{t, tv});

  // Spans of each edge function over a block's 16 samples, for whole-block
  // accept/reject at the corners; `narrow` when every partial block's values fit 32 bits.
  int64_t lo[3], hi[3];
  bool narrow = true;
  for (int k = 0; k < 3; ++k) {
    const int64_t ax = int64_t(t.A[k]) * 3 * kSubpixels, by3 = int64_t(t.B[k]) * 3 * kSubpixels;
    lo[k] = std::min<int64_t>(ax, 0) + std::min<int64_t>(by3, 0);
    hi[k] = std::max<int64_t>(ax, 0) + std::max<int64_t>(by3, 0);
    narrow = narrow && hi[k] - lo[k] < (int64_t(1) << 30);
  }
  // Whether every pixel centre of the rectangle [x0, x1] x [y0, y1] is inside the
  // triangle (each edge's least value over it is >= 0). Then its blocks need no edge test:
  // a post pass's triangle covers every tile, and a large triangle most of its inner
  // tiles. Only for rectangles of more than one block: a dense mesh's triangles are
  // smaller than that.
  bool all_inside = x1 - x0 >= 4 && y1 - y0 >= 4;
  for (int k = 0; k < 3 && all_inside; ++k) all_inside = edge_min(t, k, x0, y0, x1, y1) >= 0;
  // Each lane's offset from the block's corner in each edge function, once per triangle
  // (in narrow triangles, where they fit 32 bits) instead of two multiplies per block.
  simd_detail::v16i step[3] = {};
  if (narrow) lane_steps(t, step);
  [[maybe_unused]] const PrefetchRows prefetch = is_post_pass<P> ? PrefetchRows(job, x0, x1) : PrefetchRows();
  for (int by = y0 & ~3; by <= y1; by += 4) {
    if constexpr (is_post_pass<P>) prefetch.request(by + 4, std::min(by + 7, y1));
    for (int bx = x0 & ~3; bx <= x1; bx += 4) {
      const int64_t sx = pixel_centre(bx), sy = pixel_centre(by);
      uint32_t cov = rect_mask(bx, by, x0, y0, x1, y1);
      simd_detail::v16i inside = simd_detail::v16i{} - 1;
      bool partial = false;
      for (int k = 0; k < 3 && !all_inside; ++k) {
        const int64_t e = edge_at(t, k, sx, sy);
        if (e + hi[k] < 0) { cov = 0; break; }  // whole block outside this edge
        if (e + lo[k] >= 0) continue;          // whole block inside this edge
        partial = true;
        if (narrow) {
          // Here -hi <= e < -lo, so e and every lane's value fit 32 bits.
          const simd_detail::v16i ev = vint(static_cast<int32_t>(e)).v + step[k];
          const simd_detail::v16i ok = ev >= 0;
          inside = inside & ok;
        } else {
          uint32_t m = 0;
          for (int i = 0; i < 16; ++i) {
            const int64_t v = e + int64_t(t.A[k]) * ((i & 3) * kSubpixels) +
                              int64_t(t.B[k]) * ((i >> 2) * kSubpixels);
            m |= (v >= 0 ? 1u : 0u) << i;
          }
          const vmask mm = vmask::from_bits(m);
          inside = inside & mm.m;
        }
      }
      if (cov && partial) cov &= lane_bits<Wide>(vmask(inside));
      if (!cov) continue;
      raster_block<P, Scalar, Wide>(job, prog, t, tv, whole, bx, by, cov, counters, pack, batch);
    }
  }
  finish_batch<P, Scalar, Wide>(job, prog, t, tv, batch, counters);
}

// A point: every pixel of its box (setup.h).
template <class P, bool Scalar, bool Wide>
XH_INLINE void raster_point(const RasterJob& job, const P& prog, const SetupTri& t, int rx0, int ry0,
                            int rx1, int ry1, RasterCounters& counters) {
  constexpr int K = float_count<fragment_in<P>::template type>();
  const int x0 = std::max<int>(t.x0, rx0), x1 = std::min<int>(t.x1, rx1);
  const int y0 = std::max<int>(t.y0, ry0), y1 = std::min<int>(t.y1, ry1);
  if (x0 > x1 || y0 > y1) return;
  const TriVaryings<K> tv = make_varyings<P, Wide>(job, t);
  for (int by = y0 & ~3; by <= y1; by += 4) {
    for (int bx = x0 & ~3; bx <= x1; bx += 4) {
      shade_block_outlined<P, Scalar, Wide>(job, prog, t, tv, BlockPlace{bx, by}, rect_mask(bx, by, x0, y0, x1, y1), counters);
    }
  }
}

// A line (setup.h): per block column (x-major) or row (y-major) of four, the diamond-exit
// pixel of each column or row, widened to the line width across the line; then the
// blocks those runs touch, each shaded once with its mask.
template <class P, bool Scalar, bool Wide>
XH_INLINE void raster_line(const RasterJob& job, const P& prog, const SetupTri& t, int rx0, int ry0,
                           int rx1, int ry1, RasterCounters& counters) {
  constexpr int K = float_count<fragment_in<P>::template type>();
  const int x0 = std::max<int>(t.x0, rx0), x1 = std::min<int>(t.x1, rx1);
  const int y0 = std::max<int>(t.y0, ry0), y1 = std::min<int>(t.y1, ry1);
  if (x0 > x1 || y0 > y1) return;
  const TriVaryings<K> tv = make_varyings<P, Wide>(job, t);
  // Major axis u (x for x-major), minor axis v.
  const bool xm = t.xmajor;
  const int u0 = xm ? x0 : y0, u1 = xm ? x1 : y1;
  const int v0 = xm ? y0 : x0, v1 = xm ? y1 : x1;
  const int64_t au = xm ? t.lx : t.ly, av = xm ? t.ly : t.lx;
  const int64_t du = xm ? t.ldx : t.ldy, dv = xm ? t.ldy : t.ldx;
  // Wide lines (GL 4.5 §14.5.2.1): the segment moved by -(w - 1) / 2 across the line is
  // rasterized, and each fragment it makes is the lowest of a run of w. For an even width
  // that move is a half pixel: it picks the run's first pixel, which rounding the run
  // around the width-1 pixel would not.
  const int64_t off = int64_t(t.lwidth - 1) * (kSubpixels / 2);  // subpixels
  for (int ub = u0 & ~3; ub <= u1; ub += 4) {
    int lo[4], hi[4];
    int vmin = INT32_MAX, vmax = INT32_MIN;
    for (int c = 0; c < 4; ++c) {
      lo[c] = 1;
      hi[c] = 0;  // empty
      const int u = ub + c;
      if (u < u0 || u > u1) continue;
      // The line's minor coordinate at this column's centre picks the one pixel whose
      // diamond it can cross (|slope| <= 1); exact rational floor.
      const int64_t uc = int64_t(u) * kSubpixels + kSubpixels / 2;
      const int64_t den = du * kSubpixels, num = av * du + (uc - au) * dv - off * du;
      int64_t q = num / den;
      if ((num % den != 0) && ((num < 0) != (den < 0))) --q;
      // Exactly on a pixel boundary: GL's perturbation of the endpoints by (-e, -e^2)
      // (diamond_exit) puts the line just below it, in pixel q - 1.
      if (num % den == 0) --q;
      // The moved segment's diamond test at pixel q: the segment's own, off higher.
      const int64_t vc = q * kSubpixels + kSubpixels / 2 + off;
      if (!(xm ? diamond_exit(t, uc, vc) : diamond_exit(t, vc, uc))) continue;
      lo[c] = std::max<int64_t>(q, v0);
      hi[c] = std::min<int64_t>(q + t.lwidth - 1, v1);
      if (lo[c] > hi[c]) continue;
      vmin = std::min(vmin, lo[c]);
      vmax = std::max(vmax, hi[c]);
    }
    if (vmin > vmax) continue;
    for (int vb = vmin & ~3; vb <= vmax; vb += 4) {
      uint32_t cov = 0;
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) {
          const int v = vb + r;
          if (v < lo[c] || v > hi[c]) continue;
          // Lane = row * 4 + column of the block.
          cov |= 1u << (xm ? r * 4 + c : c * 4 + r);
        }
      }
      if (!cov) continue;
      shade_block_outlined<P, Scalar, Wide>(job, prog, t, tv, BlockPlace{xm ? ub : vb, xm ? vb : ub}, cov, counters);
    }
  }
}

// Requests the lines of the pixels [x0, x1] x [y0, y1] of every attachment, for writing.
XH_INLINE void prefetch_tile(const RasterJob& job, int x0, int y0, int x1, int y1) {
  auto rows = [&](const Texture* t) {
    if (!t) return;
    const size_t bpp = format_bytes(t->format());
    const size_t pitch = static_cast<size_t>(t->pitch()) * bpp;
    const uintptr_t base = reinterpret_cast<uintptr_t>(t->data());
    for (int y = y0; y <= y1; ++y) {
      const uintptr_t row = base + size_t(y) * pitch;
      request_lines<true>(row + size_t(x0) * bpp, row + size_t(x1) * bpp + bpp - 1);
    }
  };
  if (job.depth_test) rows(job.fb.depth);
  for (const Texture* t : job.fb.color) rows(t);
}

template <class P, bool Scalar, bool Wide>
XH_INLINE void raster_tile_body(const RasterJob& job, const P& prog, int tile) {
  const SetupParams& sp = *job.sp;
  const int tx = tile % sp.tiles_x, ty = tile / sp.tiles_x;
  const int rx0 = std::max(tx * kTileSize, sp.area_x0);
  const int ry0 = std::max(ty * kTileSize, sp.area_y0);
  const int rx1 = std::min(tx * kTileSize + kTileSize - 1, sp.area_x1);
  const int ry1 = std::min(ty * kTileSize + kTileSize - 1, sp.area_y1);
  if (rx0 > rx1 || ry0 > ry1) return;
  RasterCounters counters;  // local: neighbouring tiles' counters share cache lines
  PackFor<P, Scalar, Wide> pack(job, prog, counters, tx * kTileSize, ty * kTileSize);
  size_t binned = 0;
  for (size_t c = 0; c < job.num_chunks; ++c) binned += job.chunks[c].bins[tile].size();
  if constexpr (kPackPixels<P, Scalar>) {  // kPackTileMin
    if (binned < kPackTileMinFor<P>) pack.most = 0;
  }
  // A tile of many small primitives touches most of its depth and colour lines, each
  // first at some triangle's early depth test or colour write, at a cache miss's full
  // latency: they are all requested here (for writing: every one is written). Done for
  // every tile, the 1M torus with Diffuse on 2 threads went 28.2 -> 27.5 ms at 1080p and
  // 13.9 -> 13.2 ms at 512x512, but the 6k torus, a few larger triangles a tile, 2.40 ->
  // 2.48 ms at 1080p: hence only tiles of many primitives. A post pass requests its rows
  // as it goes (PrefetchRows).
  if (!is_post_pass<P> && binned >= kPackTileMin) prefetch_tile(job, rx0, ry0, rx1, ry1);
  for (size_t c = 0; c < job.num_chunks; ++c) {
    const Chunk& chunk = job.chunks[c];
    const std::vector<uint32_t>& bin = chunk.bins[tile];
    const size_t count = bin.size();
    for (size_t i = 0; i < count; ++i) {
      // The records and vertices were written by setup and the vertex stage on any worker,
      // often the other core: requested ahead, the record four triangles on (its two
      // lines) and the varyings of the one two on, instead of at first use.
      if (i + 4 < count) {
        const char* p = reinterpret_cast<const char*>(&chunk.tris[bin[i + 4]]);
        static_assert(sizeof(SetupTri) == 128 && alignof(SetupTri) == 128);
        __builtin_prefetch(p);
        __builtin_prefetch(p + 64);
      }
      if (i + 2 < count) {
        const SetupTri& u = chunk.tris[bin[i + 2]];
        const size_t stride = static_cast<size_t>(sp.stride);
        for (int k = 0; k < 3; ++k) __builtin_prefetch(job.pt + u.v[k] * stride + 4);
      }
      const SetupTri& t = chunk.tris[bin[i]];
      switch (t.kind) {
        case PrimKind::triangle:
          raster_triangle<P, Scalar, Wide>(job, prog, t, rx0, ry0, rx1, ry1, counters, pack);
          break;
        case PrimKind::line:
          pack.flush();
          raster_line<P, Scalar, Wide>(job, prog, t, rx0, ry0, rx1, ry1, counters);
          break;
        case PrimKind::point:
          pack.flush();
          raster_point<P, Scalar, Wide>(job, prog, t, rx0, ry0, rx1, ry1, counters);
          break;
      }
    }
  }
  pack.flush();
  job.counters[tile] = counters;
}

// The same body compiled twice: for any x86-64, and for AVX-512 machines (chosen at run
// time). `flatten` inlines the program's stages into each, so its lane code is compiled
// for that ISA too. Both give the same bits: every operation is IEEE-exact per lane.
template <class P, bool Scalar>
XH_FLATTEN void raster_tile_generic(const RasterJob& job, const P& prog, int tile) {
  raster_tile_body<P, Scalar, false>(job, prog, tile);
}
template <class P, bool Scalar>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN void raster_tile_avx512(
    const RasterJob& job, const P& prog, int tile) {
  raster_tile_body<P, Scalar, true>(job, prog, tile);
}

}  // namespace raster_detail
}  // namespace xh
