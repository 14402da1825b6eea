// Textures as a fragment stage samples them (GL 4.5 §8.14 "Texture Minification",
// §8.15 "Texture Magnification"), GLSL's texture / textureLod / textureGrad / texelFetch /
// textureSize.
//
// - A MipTexture is a Texture with its mipmap chain: level l+1 is max(1, floor(w / 2)) x
//   max(1, floor(h / 2)) (§8.14.3), each texel the box-filtered average of the 2x2
//   texels of level l it covers (an odd last row or column is folded into the texels
//   beside it with weight 1/2, so every texel of level l counts and tone is kept).
//   sRGB textures are averaged in linear space and stored encoded again.
// - Level of detail: lambda = log2(rho) + bias, rho = max(|d(s w, t h)/dx|, |../dy|)
//   (§8.14.1 eq. 8.7, the "maximum of the lengths" form), clamped to [min_lod, max_lod].
//   lambda > 0 minifies (min filter), else magnifies (mag filter). The derivatives are
//   the caller's: textureGrad takes them; in the fragment stage they are the fine 2x2-quad
//   derivatives of the coordinate's varying (gl.dFdx / gl.dFdy), which is what GL's
//   implicit texture() uses when the coordinate is a varying. Both shading paths pass the
//   same derivative bits, so they sample the same bits.
// - Filters: nearest, linear (bilinear, weights from the texel-centre offsets, §8.14.2);
//   mipmap none / nearest (§8.14.3: level ceil(lambda + 1/2) - 1) / linear (trilinear:
//   the two levels around lambda, blended by its fraction).
// - Wrap: repeat, clamp_to_edge, mirrored_repeat (§8.14.2, table 8.20), per texel index.
// - Formats: rgba8 (unorm), srgb8_alpha8 (decoded to linear on every texel fetch, before
//   filtering, §8.24), rgba32f, r32f and depth32f (as (r, 0, 0, 1)). An empty (incomplete)
//   texture samples as (0, 0, 0, 1), as GL's incomplete textures do (§8.17).
// - Everything is done one lane at a time in float with our own log2, so the SIMD and
//   scalar paths give identical results.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "rasterizer/glsl.h"
#include "rasterizer/texture.h"

namespace xh {

enum class Filter : uint8_t { nearest, linear };
enum class MipFilter : uint8_t { none, nearest, linear };
enum class Wrap : uint8_t { repeat, clamp_to_edge, mirrored_repeat };

struct SamplerState {
  Filter mag_filter = Filter::linear;
  Filter min_filter = Filter::linear;
  MipFilter mip_filter = MipFilter::none;
  Wrap wrap_s = Wrap::repeat, wrap_t = Wrap::repeat;
  float lod_bias = 0.0f;
  float min_lod = -1000.0f, max_lod = 1000.0f;  // GL's defaults
};

class MipTexture {
 public:
  MipTexture() = default;
  // Level 0 is a copy of `base`; with `mipmaps` the whole chain is generated.
  // Throws xh::Error for formats that cannot be filtered (r32ui).
  explicit MipTexture(const Texture& base, bool mipmaps = true);
  // A single-level view of a texture owned elsewhere (a render target a later pass
  // reads): no copy; the target must outlive the view. Integer targets are viewed too,
  // for texelFetch.
  static MipTexture view(const Texture& target);
  // A chain made by the caller (e.g. tonal art maps, whose levels are drawn, not
  // filtered): level l+1 must be max(1, floor(w / 2)) x max(1, floor(h / 2)) of level l
  // and all levels one filterable format. Throws xh::Error otherwise.
  static MipTexture from_levels(std::vector<Texture> levels);

  int levels() const { return external_ ? 1 : static_cast<int>(levels_.size()); }
  const Texture& level(int l) const { return external_ ? *external_ : levels_[static_cast<size_t>(l)]; }
  bool empty() const { return levels() == 0 || level(0).empty(); }
  // The texture a pass reads through this object (for the feedback-loop check).
  const Texture* base() const { return empty() ? nullptr : &level(0); }

 private:
  std::vector<Texture> levels_;
  const Texture* external_ = nullptr;
};

// GLSL `uniform sampler2D`: a texture and how to sample it.
struct Sampler2D {
  const MipTexture* texture = nullptr;
  SamplerState state;
};

// sRGB <-> linear (GL 4.5 eq. 8.17 and 17.1), on [0, 1].
float srgb_to_linear(float c);
float linear_to_srgb(float c);

// One sample, in float: the reference every lane of every path uses.
glm::vec4 sample_lod(const Sampler2D& s, float u, float v, float lambda);
// lambda for coordinates with derivatives (du/dx, dv/dx), (du/dy, dv/dy), bias and
// clamps included; -inf where the derivatives are 0 (pure magnification).
float compute_lod(const Sampler2D& s, float dudx, float dvdx, float dudy, float dvdy);
glm::vec4 texel_fetch(const MipTexture& t, int x, int y, int lod);  // (0,0,0,1) outside
// texel_fetch on 16 lanes (t may be null: incomplete, (0,0,0,1)).
tvec4<vfloat> texel_fetch_lanes(const MipTexture* t, const vint& x, const vint& y, int lod);
// The RGBA8 texels (x0, y0), (x1, y0), (x0, y1), (x1, y1) of each lane's level d (all in
// range): a bilinear footprint, as t[0..3]. Out of line, per machine (sampler.cpp).
void bilinear_texels(const MipTexture& m, const vint& d, const vint& x0, const vint& x1, const vint& y0,
                     const vint& y1, vint t[4]);
// 16 packed RGBA8 texels as floats, each channel c / 255 as Texture::read converts it.
XH_INLINE tvec4<vfloat> unpack_rgba8(vint v) {
  const vint m(255);
  return tvec4<vfloat>(unorm8_to_float(v & m), unorm8_to_float((v >> 8) & m), unorm8_to_float((v >> 16) & m),
                       unorm8_to_float((v >> 24) & m));
}

// ---- GLSL built-ins, for T = float or vfloat ----

// A vec4 built from one glm::vec4 per lane (lane() from simd.h reads lane i): how every
// built-in below runs the float reference sample on each lane.
template <class T, class F>
XH_INLINE tvec4<T> per_lane(F f) {
  if constexpr (std::is_same_v<T, float>) {
    const glm::vec4 c = f(0);
    return tvec4<float>(c.r, c.g, c.b, c.a);
  } else {
    tvec4<T> r;
    for (int i = 0; i < 16; ++i) {
      const glm::vec4 c = f(i);
      r.x.set(i, c.r);
      r.y.set(i, c.g);
      r.z.set(i, c.b);
      r.w.set(i, c.a);
    }
    return r;
  }
}

// ---- 16 lanes at once: the common case (sampler_detail) ----
// RGBA8 textures of power-of-two sizes, linear filtering, no or linear mipmaps, repeat or
// clamp-to-edge: what the tonal art maps and most glTF textures are. Each step is the one
// sample_lod and compute_lod (sampler.cpp) take for one lane, in the same order and
// precision, so every lane gives the reference's bits (Sampler.LanesMatchTheReference
// checks it); anything else goes lane by lane through the reference itself.
namespace sampler_detail {

XH_INLINE bool pow2(int n) { return n > 0 && (n & (n - 1)) == 0; }

inline bool fast(const Sampler2D& s) {
  if (!s.texture || s.texture->empty()) return false;
  const Texture& t = s.texture->level(0);
  const SamplerState& st = s.state;
  auto wrap_ok = [](Wrap w) { return w == Wrap::repeat || w == Wrap::clamp_to_edge; };
  return t.format() == Format::rgba8 && pow2(t.width()) && pow2(t.height()) && st.min_filter == Filter::linear &&
         st.mag_filter == Filter::linear && st.mip_filter != MipFilter::nearest && wrap_ok(st.wrap_s) && wrap_ok(st.wrap_t);
}

// The texel index under the wrap mode, for a level of n texels (n a power of two).
XH_INLINE vint wrap(vint i, vint n, Wrap w) {
  return w == Wrap::repeat ? (i & (n - vint(1))) : select(i < vint(0), vint(0), select(n - vint(1) < i, n - vint(1), i));
}

// sampler.cpp's ifloor: floor as an int, saturated at +-1e9.
XH_INLINE vint ifloor(vfloat x) {
  return select(x > vfloat(-1e9f), select(x < vfloat(1e9f), to_int(floor(x)), vint(1000000000)), vint(-1000000000));
}

// A NaN level of detail is the base level's; then GL's min/max LOD clamp.
XH_INLINE vfloat clamp_lod(vfloat lambda, const SamplerState& st) {
  lambda = select(lambda != lambda, vfloat(0.0f), lambda);
  return select(lambda < vfloat(st.min_lod), vfloat(st.min_lod), select(vfloat(st.max_lod) < lambda, vfloat(st.max_lod), lambda));
}

// Where each lane's bilinear footprint lies at its level d (sample_level's first half):
// the four texel indices and the weights.
struct Footprint {
  vint d, x0, x1, y0, y1;
  vfloat a, b;
};
XH_INLINE Footprint footprint(const MipTexture& m, const SamplerState& st, vfloat u, vfloat v, vint d) {
  const vmask fu = (u - u) == vfloat(0.0f), fv = (v - v) == vfloat(0.0f);  // finite
  u = select(fu, u, vfloat(0.0f));
  v = select(fv, v, vfloat(0.0f));
  const int w0 = m.level(0).width(), h0 = m.level(0).height();
  // max(1, size >> d) per lane (§8.14.3), with the shifts on the lanes.
  const vint ws(vint(w0).v >> d.v), hs(vint(h0).v >> d.v);
  const vint w = select(ws < vint(1), vint(1), ws), h = select(hs < vint(1), vint(1), hs);
  const vfloat xs = u * to_float(w) - vfloat(0.5f), ys = v * to_float(h) - vfloat(0.5f);
  const vint i0 = ifloor(xs), j0 = ifloor(ys);
  Footprint f;
  f.d = d;
  f.a = xs - floor(xs);
  f.b = ys - floor(ys);
  f.x0 = wrap(i0, w, st.wrap_s);
  f.x1 = wrap(i0 + vint(1), w, st.wrap_s);
  f.y0 = wrap(j0, h, st.wrap_t);
  f.y1 = wrap(j0 + vint(1), h, st.wrap_t);
  return f;
}

// The RGBA8 texels (x0, y0), (x1, y0), (x0, y1), (x1, y1) of footprint f in each of N
// textures of the same level sizes, as t[k][0..3].
//
// On AVX-512 (cpu_has_avx512: the tile loops are compiled for it and inline this), where
// the 16 lanes share one level and their footprints lie in one 8x8 window of texels
// inside it (a block sampled near its level's scale spans 3 pixel steps of under 2
// texels, plus the bilinear neighbour: at most 7 texels a side), each texture's window is
// read as four pairs of 8-texel rows (64 texels in four registers) and every corner is
// picked from them by its index in the window: two vpermt2d and a blend, against a gather
// (vpgatherdd cost a quarter of hatching's frame) or, without AVX-512, 64 scalar loads.
// A footprint that wraps across the texture's edge, or a block spread wider (a grazing
// angle), or lanes on two levels, go out of line (bilinear_texels). The window's index
// work is done once for all N textures. Textures k whose bit is clear in `used` are not
// read (their t[k] is 0): no lane takes a channel of them (sample_chosen).
template <int N>
XH_INLINE void footprint_texels(const MipTexture* const (&m)[N], const Footprint& f, vint (&t)[N][4],
                                unsigned used = (1u << N) - 1) {
  using simd_detail::v16i;
  XH_UNROLL
  for (int k = 0; k < N; ++k) {
    if (used >> k & 1u) continue;
    XH_UNROLL
    for (int c = 0; c < 4; ++c) t[k][c] = vint(0);
  }
  if (cpu_has_avx512()) {
    const int level = f.d[0];
    const Texture& l = m[0]->level(level);
    if (is_zero(f.d - vint(level)) && l.width() >= 8 && l.height() >= 8) {
      const int wx = std::min(lane_min(f.x0), l.width() - 8), wy = std::min(lane_min(f.y0), l.height() - 8);
      const v16i dxa = f.x0.v - wx, dxb = f.x1.v - wx, dya = f.y0.v - wy, dyb = f.y1.v - wy;
      // Every offset in 0..7 (a negative one has its high bits set): their OR is too.
      if (is_zero(vint((dxa | dxb | dya | dyb) & ~7))) {
        const v16i idx[4] = {(dya << 3) + dxa, (dya << 3) + dxb, (dyb << 3) + dxa, (dyb << 3) + dxb};  // 0..63
        vmask high[4];
        XH_UNROLL
        for (int c = 0; c < 4; ++c) high[c] = vmask((idx[c] & 32) != 0);
        XH_UNROLL
        for (int k = 0; k < N; ++k) {
          if (!(used >> k & 1u)) continue;
          typedef int32_t v8i __attribute__((vector_size(32)));
          const Texture& lk = m[k]->level(level);
          const int32_t* w = reinterpret_cast<const int32_t*>(lk.texels<uint32_t>()) + ptrdiff_t(wy) * lk.pitch() + wx;
          v16i rows[4];
          XH_UNROLL
          for (int r = 0; r < 4; ++r) {
            v8i r0, r1;
            std::memcpy(&r0, w + ptrdiff_t(2 * r) * lk.pitch(), sizeof(r0));
            std::memcpy(&r1, w + ptrdiff_t(2 * r + 1) * lk.pitch(), sizeof(r1));
            rows[r] = __builtin_shufflevector(r0, r1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
          }
          // __builtin_shuffle takes the index modulo 32: one vpermt2d per half window.
          XH_UNROLL
          for (int c = 0; c < 4; ++c) {
            t[k][c] = select(high[c], vint(__builtin_shuffle(rows[2], rows[3], idx[c])),
                             vint(__builtin_shuffle(rows[0], rows[1], idx[c])));
          }
        }
        return;
      }
    }
  }
  for (int k = 0; k < N; ++k) {
    if (used >> k & 1u) bilinear_texels(*m[k], f.d, f.x0, f.x1, f.y0, f.y1, t[k]);
  }
}

// Bilinear filtering of one channel of footprint f's texels t (sample_level's second
// half): the byte at bit `shift` of each texel (one shift, or one per lane).
template <class Shift>
XH_INLINE vfloat filter_channel(const vint (&t)[4], const Footprint& f, Shift shift) {
  const vint k(255);
  const vfloat a0 = vfloat(1.0f) - f.a, b0 = vfloat(1.0f) - f.b;
  const vfloat c00 = unorm8_to_float((t[0] >> shift) & k), c10 = unorm8_to_float((t[1] >> shift) & k);
  const vfloat c01 = unorm8_to_float((t[2] >> shift) & k), c11 = unorm8_to_float((t[3] >> shift) & k);
  return (c00 * a0 + c10 * f.a) * b0 + (c01 * a0 + c11 * f.a) * f.b;
}

// A level of detail on 16 lanes: lambda (compute_lod's bits, or textureLod's argument)
// and a quick estimate of it that the footprints can start from before lambda is known
// (lod: log2's division and series make lambda the longest step before them).
struct Lod {
  vfloat lambda, guess;
};
XH_INLINE Lod exact_lod(vfloat lambda) { return Lod{lambda, lambda}; }

// sample_lod on 16 lanes, for N samplers that share one state and one level chain size
// (same_footprints): the level of detail, the levels, footprints and window are worked
// out once. `filter(t, f, c)` filters the C channels wanted of the N textures' texels t
// at footprint f; each channel on its own, with the same bits as N separate samples.
// Only the textures in `used` are read (footprint_texels).
template <int N, int C, class Filter>
XH_INLINE void sample_channels(const Sampler2D* const (&s)[N], vfloat u, vfloat v, Lod lod, vfloat (&out)[C],
                               Filter filter, unsigned used = (1u << N) - 1) {
  const SamplerState& st = s[0]->state;
  const MipTexture& m0 = *s[0]->texture;
  const MipTexture* m[N];
  XH_UNROLL
  for (int k = 0; k < N; ++k) m[k] = s[k]->texture;
  const int q = m0.levels() - 1;
  const bool mipmapped = st.mip_filter == MipFilter::linear;
  // The levels d1 (and d2) a level of detail l samples, and the lanes that mix both
  // (without mipmaps l = 0: the base level alone).
  struct Levels {
    vint d1, d2;
    vmask two;
  };
  auto levels = [&](vfloat l) {
    Levels r;
    const vfloat fl = floor(l);
    // l <= 0 magnifies (the base level); the selects take each compare once.
    r.d1 = select(l <= vfloat(0.0f), vint(0), select(vint(q) < to_int(fl), vint(q), to_int(fl)));
    r.d2 = select(vint(q) < r.d1 + vint(1), vint(q), r.d1 + vint(1));
    r.two = !(l <= vfloat(0.0f)) && !(r.d1 == r.d2) && !(l >= vfloat(float(q)));
    return r;
  };
  // The footprints at lv's levels, filtered into out and (both) c2. Two levels are worked
  // out side by side, not the second after the first's filtering: each is a long chain of
  // dependent steps (coordinates, window, texel loads, filter), and one after the other
  // the second waited behind the first in the schedulers.
  vfloat c2[C];
  auto at_levels = [&](const Levels& lv, bool both) {
    const Footprint f1 = footprint(m0, st, u, v, lv.d1);
    if (!both) {
      vint t[N][4];
      footprint_texels<N>(m, f1, t, used);
      filter(t, f1, out);
      return;
    }
    const Footprint f2 = footprint(m0, st, u, v, lv.d2);
    vint t1[N][4], t2[N][4];
    footprint_texels<N>(m, f1, t1, used);
    footprint_texels<N>(m, f2, t2, used);
    filter(t1, f1, out);
    filter(t2, f2, c2);
  };
  // The footprints start from the guessed levels while lambda is being worked out; where
  // the guess picked other levels (lambda within about 0.004 of an integer), they are
  // taken again from lambda's. Either way every lane filters lambda's levels.
  if (!mipmapped) {  // the base level alone, whatever lambda is
    at_levels(levels(vfloat(0.0f)), false);
    return;
  }
  const Levels guessed = levels(clamp_lod(lod.guess, st));
  bool both = any(guessed.two);
  at_levels(guessed, both);
  const vfloat lambda = clamp_lod(lod.lambda, st);
  const Levels exact = levels(lambda);
  if (!is_zero(exact.d1 - guessed.d1) || (!both && any(exact.two))) {
    both = any(exact.two);
    at_levels(exact, both);
  }
  if (!both) return;
  const vfloat f = lambda - floor(lambda);
  XH_UNROLL
  for (int c = 0; c < C; ++c) out[c] = select(exact.two, out[c] * (vfloat(1.0f) - f) + c2[c] * f, out[c]);
}

// Every channel of the N samples.
template <int N>
XH_INLINE void sample(const Sampler2D* const (&s)[N], vfloat u, vfloat v, Lod lambda, tvec4<vfloat> (&out)[N]) {
  vfloat c[4 * N];
  sample_channels<N, 4 * N>(s, u, v, lambda, c, [](const vint (&t)[N][4], const Footprint& f, vfloat (&o)[4 * N]) {
    XH_UNROLL
    for (int k = 0; k < N; ++k)
      XH_UNROLL
      for (int ch = 0; ch < 4; ++ch) o[4 * k + ch] = filter_channel(t[k], f, 8 * ch);
  });
  XH_UNROLL
  for (int k = 0; k < N; ++k) out[k] = tvec4<vfloat>(c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]);
}

// M channels chosen per lane: out[j] is channel which[j] & 3 of sampler which[j] >> 2's
// sample. The chosen byte of each texel is picked before filtering, so only M channels
// are converted and filtered instead of 4 N.
template <int N, int M>
XH_INLINE void sample_chosen(const Sampler2D* const (&s)[N], vfloat u, vfloat v, Lod lambda, const vint (&which)[M],
                             vfloat (&out)[M]) {
  vint tex[M], shift[M];
  unsigned used = 0;  // the textures some lane takes a channel of
  XH_UNROLL
  for (int j = 0; j < M; ++j) {
    tex[j] = which[j] >> 2;
    shift[j] = (which[j] & vint(3)) << 3;
  }
  XH_UNROLL
  for (int k = 0; k < N; ++k) {
    vmask takes(false);
    XH_UNROLL
    for (int j = 0; j < M; ++j) takes = takes || tex[j] == vint(k);
    if (any(takes)) used |= 1u << k;  // one fold of the lanes per texture
  }
  sample_channels<N, M>(s, u, v, lambda, out, [&](const vint (&t)[N][4], const Footprint& f, vfloat (&o)[M]) {
    // Each corner picked by value (a copy loop into `picked` first became a rep movsq).
    auto pick = [&](int j, int c) {
      vint p = t[N - 1][c];
      XH_UNROLL
      for (int k = N - 2; k >= 0; --k) p = select(tex[j] == vint(k), t[k][c], p);
      return p;
    };
    XH_UNROLL
    for (int j = 0; j < M; ++j) {
      const vint picked[4] = {pick(j, 0), pick(j, 1), pick(j, 2), pick(j, 3)};
      o[j] = filter_channel(picked, f, shift[j]);
    }
  }, used);
}

XH_INLINE tvec4<vfloat> sample_one(const Sampler2D& s, vfloat u, vfloat v, Lod lambda) {
  const Sampler2D* const one[1] = {&s};
  tvec4<vfloat> out[1];
  sample<1>(one, u, v, lambda, out);
  return out[0];
}

// Whether two samplers take the same footprints for every coordinate: both on the fast
// path, one state, level chains of one length and base size (so every level's size).
inline bool same_footprints(const Sampler2D& a, const Sampler2D& b) {
  if (!fast(a) || !fast(b)) return false;
  const SamplerState &p = a.state, &q = b.state;
  const Texture &ta = a.texture->level(0), &tb = b.texture->level(0);
  return a.texture->levels() == b.texture->levels() && ta.width() == tb.width() && ta.height() == tb.height() &&
         p.mag_filter == q.mag_filter && p.min_filter == q.min_filter && p.mip_filter == q.mip_filter &&
         p.wrap_s == q.wrap_s && p.wrap_t == q.wrap_t && float_bits_to_int(p.lod_bias) == float_bits_to_int(q.lod_bias) &&
         float_bits_to_int(p.min_lod) == float_bits_to_int(q.min_lod) &&
         float_bits_to_int(p.max_lod) == float_bits_to_int(q.max_lod);
}

// compute_lod on 16 lanes, and its guess (Lod): log2(rho2) from rho2's bits, exponent e
// and t = mantissa - 1 in [0, 1), with log2(1 + t) ~ t (1.3466 - 0.3466 t) (within
// 0.0077), so the guess is within about 0.004 of lambda (and equal to it where rho2 is a
// power of two).
XH_INLINE Lod lod(const Sampler2D& s, vfloat dudx, vfloat dvdx, vfloat dudy, vfloat dvdy) {
  const float w = float(s.texture->level(0).width()), h = float(s.texture->level(0).height());
  const vfloat ax = dudx * w, ay = dvdx * h, bx = dudy * w, by = dvdy * h;
  const vfloat rho2 = max(ax * ax + ay * ay, bx * bx + by * by);
  const vint bits = float_bits_to_int(rho2);
  const vfloat t = int_bits_to_float((bits & vint(0x007fffff)) | vint(0x3f800000)) - vfloat(1.0f);
  const vfloat e = to_float((bits >> 23) - vint(127));
  const vfloat guess = (e + t * (vfloat(1.3466f) - t * 0.3466f)) * 0.5f + vfloat(s.state.lod_bias);
  return Lod{clamp_lod(log2(rho2) * 0.5f + vfloat(s.state.lod_bias), s.state), guess};
}

}  // namespace sampler_detail

template <class T>
XH_INLINE tvec4<T> textureLod(const Sampler2D& s, const tvec2<T>& uv, T lod) {
  if constexpr (std::is_same_v<T, vfloat>) {
    if (sampler_detail::fast(s)) return sampler_detail::sample_one(s, uv.x, uv.y, sampler_detail::exact_lod(lod + vfloat(s.state.lod_bias)));
  }
  return per_lane<T>([&](int i) { return sample_lod(s, lane(uv.x, i), lane(uv.y, i), lane(lod, i) + s.state.lod_bias); });
}

template <class T>
XH_INLINE tvec4<T> textureGrad(const Sampler2D& s, const tvec2<T>& uv, const tvec2<T>& dPdx, const tvec2<T>& dPdy) {
  if constexpr (std::is_same_v<T, vfloat>) {
    if (sampler_detail::fast(s)) {
      return sampler_detail::sample_one(s, uv.x, uv.y, sampler_detail::lod(s, dPdx.x, dPdx.y, dPdy.x, dPdy.y));
    }
  }
  return per_lane<T>([&](int i) {
    const float lambda = compute_lod(s, lane(dPdx.x, i), lane(dPdx.y, i), lane(dPdy.x, i), lane(dPdy.y, i));
    return sample_lod(s, lane(uv.x, i), lane(uv.y, i), lambda);
  });
}

// texture(sampler, uv) in a fragment stage: uv a varying (or a function of varyings whose
// derivatives the caller passes), derivatives from the 2x2 quad.
template <class T>
XH_INLINE tvec4<T> texture(const Sampler2D& s, const tvec2<T>& uv, const tvec2<T>& dPdx, const tvec2<T>& dPdy) {
  return textureGrad(s, uv, dPdx, dPdy);
}

// One channel per lane of texture(a, uv) or texture(b, uv), for each of M choices:
// out[j] is channel which[j] & 3 (0..3: r, g, b, a) of a's sample where which[j] >> 2 is
// 0, of b's where it is 1. GLSL would index the samples: (k == 0 ? texture(a, uv) :
// texture(b, uv))[c]. Where the two samplers take the same footprints (same_footprints:
// hatching's two tone textures), the level of detail, levels, weights and texel indices are
// worked out once for both, and each lane's chosen byte of its texels is picked before
// filtering: M channels are converted and filtered instead of eight. Each has the bits of
// the whole sample's channel (every channel is filtered on its own).
template <class T, int M>
XH_INLINE void texture_channels(const Sampler2D& a, const Sampler2D& b, const tvec2<T>& uv, const tvec2<T>& dPdx,
                                const tvec2<T>& dPdy, const int_t<T> (&which)[M], T (&out)[M]) {
  if constexpr (std::is_same_v<T, vfloat>) {
    if (sampler_detail::same_footprints(a, b)) {
      const Sampler2D* const both[2] = {&a, &b};
      sampler_detail::sample_chosen<2, M>(both, uv.x, uv.y, sampler_detail::lod(a, dPdx.x, dPdx.y, dPdy.x, dPdy.y), which,
                                          out);
      return;
    }
  }
  const tvec4<T> ca = texture(a, uv, dPdx, dPdy), cb = texture(b, uv, dPdx, dPdy);
  for (int j = 0; j < M; ++j) {
    const int_t<T> c = which[j] & int_t<T>(3);
    const mask_t<T> in_b = (which[j] >> 2) == int_t<T>(1);
    auto pick = [&](const tvec4<T>& v) {
      return select(c == int_t<T>(0), v.x, select(c == int_t<T>(1), v.y, select(c == int_t<T>(2), v.z, v.w)));
    };
    out[j] = select(in_b, pick(cb), pick(ca));
  }
}

namespace sampler_detail {

// Whether the 16 lanes (x, y) are the 4x4 block of texels with lower-left corner (x0, y0),
// or with `stride` > 1 the corners of a 4x4 grid of stride x stride cells (texelCells).
XH_INLINE bool is_block(const vint& x, const vint& y, int x0, int y0, int stride = 1) {
  return is_zero((x - vint(x0) - vint(kBlockX) * stride) | (y - vint(y0) - vint(kBlockY) * stride));
}

// The formats a post pass reads as whole 4x4 blocks (fetch_block).
inline bool block_readable(Format f) {
  return f == Format::rgba8 || f == Format::r32f || f == Format::depth32f || f == Format::rgba32f;
}

// The 4x4 block of texels at storage offset `at` of t (a block_readable format), as 16
// lanes, with texel_fetch's conversions.
XH_INLINE tvec4<vfloat> fetch_block(const Texture& t, ptrdiff_t at) {
  if (t.format() == Format::rgba8) {
    return unpack_rgba8(load_rows<vint>(reinterpret_cast<const int32_t*>(t.texels<uint32_t>()) + at, t.pitch()));
  }
  if (t.format() == Format::rgba32f) {
    tvec4<vfloat> out;
    const float* p = t.texels<float>() + at * 4;
    for (int i = 0; i < kLanes; ++i) {
      const float* q = p + (ptrdiff_t(i >> 2) * t.pitch() + (i & 3)) * 4;
      out.x.set(i, q[0]);
      out.y.set(i, q[1]);
      out.z.set(i, q[2]);
      out.w.set(i, q[3]);
    }
    return out;
  }
  return tvec4<vfloat>(load_rows<vfloat>(t.texels<float>() + at, t.pitch()), vfloat(0.0f), vfloat(0.0f), vfloat(1.0f));
}

// Lane i of v for each lane's index idx[i] in 0..15 (one vpermd / vpermps with AVX-512).
XH_INLINE vint permute(const vint& v, const vint& idx) { return vint(__builtin_shuffle(v.v, idx.v)); }
XH_INLINE vfloat permute(const vfloat& v, const vint& idx) { return vfloat(__builtin_shuffle(v.v, idx.v)); }

// Whether the 16 lanes (x, y) all lie in one 4x4 window of texels inside the level,
// anchored at lane 0's texel (moved in from the right and top edges); then the window's
// storage offset and each lane's place in it. Pixelation's upscale is the case: a 4x4
// fragment block reads at most 2x2 block means.
XH_INLINE bool in_window(const Texture& t, const vint& x, const vint& y, ptrdiff_t& at, vint& idx) {
  const int x0 = std::min(lane(x, 0), t.width() - 4), y0 = std::min(lane(y, 0), t.height() - 4);
  if (x0 < 0 || y0 < 0) return false;
  const vint dx = x - vint(x0), dy = y - vint(y0);
  if (!is_zero((dx | dy) & vint(~3))) return false;
  at = ptrdiff_t(y0) * t.pitch() + x0;
  idx = (dy << 2) | dx;
  return true;
}

// fetch_block's texels at the lanes' places idx: rgba8 shuffled while packed (one shuffle,
// then the same conversion), the other formats per channel.
XH_INLINE tvec4<vfloat> fetch_window(const Texture& t, ptrdiff_t at, const vint& idx) {
  if (t.format() == Format::rgba8) {
    return unpack_rgba8(permute(load_rows<vint>(reinterpret_cast<const int32_t*>(t.texels<uint32_t>()) + at, t.pitch()), idx));
  }
  const tvec4<vfloat> b = fetch_block(t, at);
  return tvec4<vfloat>(permute(b.x, idx), permute(b.y, idx), permute(b.z, idx), permute(b.w, idx));
}

}  // namespace sampler_detail

// texelFetch(sampler, ivec2(x, y), lod): one texel, no filtering, no wrapping; (0,0,0,1)
// outside the level (GL leaves it undefined). Integer (r32ui) texels read as their value.
template <class T>
XH_INLINE tvec4<T> texelFetch(const Sampler2D& s, const int_t<T>& x, const int_t<T>& y, int lod) {
  auto one = [&](int i) {
    return s.texture ? texel_fetch(*s.texture, lane(x, i), lane(y, i), lod) : glm::vec4(0, 0, 0, 1);
  };
  if constexpr (std::is_same_v<T, float>) {
    return per_lane<T>(one);
  } else {
    // 16 lanes. The common cases of a post pass are inline: the lanes are one 4x4 block of
    // texels inside the level (a fragment block reading at a constant offset), so four
    // row loads replace the gather; or they all lie in one 4x4 window (an upscale), so the
    // window's rows and one lane shuffle do; or they are RGBA8 texels inside the level, read
    // one by one. Everything else (edges, other formats) goes out of line to
    // texel_fetch_lanes. All compute each lane with the
    // same float operations as texel_fetch (c / 255 per unorm channel), so every path
    // agrees bit for bit.
    if (s.texture && !s.texture->empty() && lod >= 0 && lod < s.texture->levels()) {
      const Texture& t = s.texture->level(lod);
      if (sampler_detail::block_readable(t.format())) {
        // Lanes 0 and 15 first: a block's are 3 texels apart each way, a window's at most
        // 3, so most other fetches (pixelation's block means: lanes 9 texels apart) go on
        // without testing all 16 lanes once for each case.
        const int x0 = lane(x, 0), y0 = lane(y, 0);
        const int dx = lane(x, kLanes - 1) - x0, dy = lane(y, kLanes - 1) - y0;
        if (dx == 3 && dy == 3 && x0 >= 0 && y0 >= 0 && x0 + 3 < t.width() && y0 + 3 < t.height() &&
            sampler_detail::is_block(x, y, x0, y0)) {
          return sampler_detail::fetch_block(t, ptrdiff_t(y0) * t.pitch() + x0);
        }
        ptrdiff_t at;
        vint idx;
        if (dx >= -3 && dx <= 3 && dy >= -3 && dy <= 3 && sampler_detail::in_window(t, x, y, at, idx)) {
          return sampler_detail::fetch_window(t, at, idx);
        }
        // RGBA8 lanes anywhere inside the level (pixelation's block means, 9 texels apart):
        // 16 loads in line. Out of line, the call spilled every live vector of the
        // caller's loop around each fetch (the means' 81 fetches a block: 2.04 -> 1.69 ms
        // at 1080p on 2 threads, bench_post). Outside lanes still go out of line.
        if (t.format() == Format::rgba8 &&
            is_zero((x | y | (vint(t.width() - 1) - x) | (vint(t.height() - 1) - y)) & vint(INT32_MIN))) {
          const vint a = y * vint(t.pitch()) + x;
          const uint32_t* p = t.texels<uint32_t>();
          vint v;
          XH_UNROLL
          for (int l = 0; l < kLanes; ++l) v.set(l, static_cast<int32_t>(p[lane(a, l)]));
          return unpack_rgba8(v);
        }
      }
    }
    return texel_fetch_lanes(s.texture, x, y, lod);
  }
}

// texelFetch(s, ivec2(x + i, y + j), lod) for the texels (i, j) of every lane's cell, where
// the lanes are the lower-left corners of a 4x4 grid of n x n cells: lane 4 * row + col at
// (x0 + n col, y0 + n row). Pixelation's block means read every texel of each lane's cell so.
// Where the grid lies inside an RGBA8 level and n <= 10, fetch(i, j) reads each lane row's
// texels with two 16-texel loads from (x0 + i, y0 + n row + j) and takes its four lanes, n
// apart, with one two-register permute: 8 loads and 7 shuffles, where texelFetch's
// scattered case took each lane's address out of the vectors and loaded it alone (81 such
// fetches a block of means). That is on AVX-512 (cpu_has_avx512, as footprint_texels);
// elsewhere a permute by a variable index is 16 lane moves, and the 16 texels are loaded
// one by one at addresses from the grid's corner, which costs less. The same texels
// through the same conversion: the same bits. Every other case is texelFetch itself.
template <class T>
struct TexelCells {
  const Sampler2D* s = nullptr;
  int_t<T> x, y;
  int lod = 0;
  const int32_t* base = nullptr;  // the grid's texel (x0, y0), when the fast case holds
  int pitch = 0;
  int n = 0;
  bool permute = false;           // AVX-512: rows picked by vpermt2d (see fetch)
  // kBlockX * n, the lane (col) of each row: texel n col of its 32. Kept, not formed in
  // fetch: GCC left that vector multiply in the means' loop (5% of the pass).
  simd_detail::v16i pick = {};

  XH_INLINE tvec4<T> fetch(int i, int j) const {
    if constexpr (!std::is_same_v<T, float>) {
      if (base) {
        using simd_detail::v16i;
        const int32_t* p = base + ptrdiff_t(j) * pitch + i;
        const ptrdiff_t row_step = ptrdiff_t(n) * pitch;  // from one lane row to the next
        if (!permute) {
          vint v;
          XH_UNROLL
          for (int l = 0; l < kLanes; ++l) v.set(l, p[(l >> 2) * row_step + (l & 3) * n]);
          return unpack_rgba8(v);
        }
        v16i r[4];
        for (int k = 0; k < 4; ++k, p += row_step) {
          v16i a, b;
          std::memcpy(&a, p, sizeof(a));
          std::memcpy(&b, p + kLanes, sizeof(b));
          r[k] = __builtin_shuffle(a, b, pick);
        }
        // Lanes 4k ... 4k + 3 from row k.
        const v16i lo = __builtin_shufflevector(r[0], r[1], 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 12, 13, 14, 15);
        const v16i hi = __builtin_shufflevector(r[2], r[3], 0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 16, 17, 18, 19);
        return unpack_rgba8(vint(__builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 24, 25, 26, 27, 28, 29, 30, 31)));
      }
    }
    return texelFetch<T>(*s, x + int_t<T>(i), y + int_t<T>(j), lod);
  }
};
template <class T>
XH_INLINE TexelCells<T> texelCells(const Sampler2D& s, const int_t<T>& x, const int_t<T>& y, int n, int lod) {
  TexelCells<T> c;
  c.s = &s;
  c.x = x;
  c.y = y;
  c.lod = lod;
  if constexpr (!std::is_same_v<T, float>) {
    if (n >= 1 && n <= 10 && s.texture && !s.texture->empty() && lod >= 0 && lod < s.texture->levels()) {
      const Texture& t = s.texture->level(lod);
      const int x0 = lane(x, 0), y0 = lane(y, 0);
      // Every cell inside the level, and the last row's 32 texels inside the storage
      // (the loads run up to 31 - 3n texels past a row's last cell, into the padding or
      // the next row, and those lanes are never taken).
      const int64_t last = (int64_t(y0) + 4 * n - 1) * t.pitch() + x0 + n - 1 + 2 * kLanes;
      if (t.format() == Format::rgba8 && x0 >= 0 && y0 >= 0 && x0 + 4 * n <= t.width() && y0 + 4 * n <= t.height() &&
          last <= int64_t(t.pitch()) * t.storage_rows() &&
          sampler_detail::is_block(x, y, x0, y0, n)) {
        c.base = reinterpret_cast<const int32_t*>(t.texels<uint32_t>()) + ptrdiff_t(y0) * t.pitch() + x0;
        c.pitch = t.pitch();
        c.n = n;
        c.permute = cpu_has_avx512();
        c.pick = kBlockX * n;
      }
    }
  }
  return c;
}

// textureSize(sampler, lod); (0, 0) for an incomplete texture or a missing level.
inline glm::ivec2 textureSize(const Sampler2D& s, int lod) {
  if (!s.texture || s.texture->empty() || lod < 0 || lod >= s.texture->levels()) return glm::ivec2(0);
  return glm::ivec2(s.texture->level(lod).width(), s.texture->level(lod).height());
}

// The 3x3 neighbourhood of texel (x, y) at clamp-to-edge coordinates, bottom row first
// (n[4] is the texel itself), as the GLSL twins write it:
//   for (int j = 0; j < 3; ++j) for (int i = 0; i < 3; ++i)
//     n[3 * j + i] = texelFetch(s, clamp(ivec2(x + i - 1, y + j - 1), ivec2(0), textureSize(s, lod) - 1), lod);
// The common case of a 3x3 post pass (16 lanes that are one 4x4 block of texels whose 6x6
// window lies inside the level: every fragment block away from the border) is checked once
// and read as 36 rows, instead of nine fetches each checking its own lanes. The same texels,
// the same conversions: the same bits.
template <class T>
XH_INLINE void texelFetch3x3(const Sampler2D& s, const int_t<T>& x, const int_t<T>& y, int lod, tvec4<T> n[9]) {
  const glm::ivec2 size = textureSize(s, lod);
  if constexpr (!std::is_same_v<T, float>) {
    if (size.x > 0) {
      const Texture& t = s.texture->level(lod);
      const int x0 = lane(x, 0), y0 = lane(y, 0);
      if (sampler_detail::block_readable(t.format()) && x0 >= 1 && y0 >= 1 && x0 + 4 < size.x && y0 + 4 < size.y &&
          sampler_detail::is_block(x, y, x0, y0)) {
        const ptrdiff_t at = ptrdiff_t(y0 - 1) * t.pitch() + (x0 - 1);
        for (int j = 0; j < 3; ++j)
          for (int i = 0; i < 3; ++i) n[3 * j + i] = sampler_detail::fetch_block(t, at + ptrdiff_t(j) * t.pitch() + i);
        return;
      }
    }
  }
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      n[3 * j + i] = texelFetch<T>(s, clamp(x + int_t<T>(i - 1), 0, size.x - 1), clamp(y + int_t<T>(j - 1), 0, size.y - 1), lod);
    }
}

// The 6x6 texels that the 3x3 neighbourhoods of a 4x4 block of texels read, each read
// once: for 16 lanes that are the block with lower-left corner (x0, y0), the texels from
// (x0 - 1, y0 - 1) at texelFetch3x3's clamp-to-edge coordinates, as three vectors of
// two window rows: vector k holds window row 2k in lanes 0-7 and row 2k + 1 in lanes
// 8-15, columns x0 - 1 ... x0 + 6 (columns 6 and 7 are read but lie outside the
// neighbourhoods). `use(window)` is called with the window, whose `rows(c, r)` gives
// channel c (0-3) of the three vectors, each texel with texelFetch's value, bit for bit.
// An RGBA8 window inside the level stays packed and converts only the channels asked
// for; other cases fetch every channel. `uniform(one)` says whether the 36 texels the
// neighbourhoods read are all one RGBA8 value, and gives it (in every lane of `one`): a
// kernel over such a window sums the same finite values on both sides and may skip its
// sums (a rendered image's background is most of its blocks). Only a packed window says
// yes. False (use not called) when the lanes are not such a block; a kernel then reads
// texelFetch3x3.
namespace sampler_detail {
// The lanes of a window vector that the neighbourhoods read: columns 0-5 of both rows.
inline constexpr simd_detail::v16i kWindowRead = {-1, -1, -1, -1, -1, -1, 0, 0, -1, -1, -1, -1, -1, -1, 0, 0};
struct PackedWindow3x3 {  // RGBA8 texels, inside the level
  vint p[3];
  XH_INLINE void rows(int c, vfloat r[3]) const {
    for (int k = 0; k < 3; ++k) r[k] = unorm8_to_float((p[k] >> (8 * c)) & vint(255));
  }
  XH_INLINE bool uniform(vint& one) const {
    one = vint(__builtin_shufflevector(p[0].v, p[0].v, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0));
    return is_zero(((p[0] ^ one) | (p[1] ^ one) | (p[2] ^ one)) & vint(kWindowRead));
  }
};
struct Window3x3 {  // any format, at clamped coordinates
  tvec4<vfloat> w[3];
  XH_INLINE void rows(int c, vfloat r[3]) const {
    for (int k = 0; k < 3; ++k) r[k] = c == 0 ? w[k].x : c == 1 ? w[k].y : c == 2 ? w[k].z : w[k].w;
  }
  XH_INLINE bool uniform(vint&) const { return false; }
};
}  // namespace sampler_detail
template <class F>
XH_INLINE bool texelWindow3x3(const Sampler2D& s, const vint& x, const vint& y, int lod, F&& use) {
  const glm::ivec2 size = textureSize(s, lod);
  if (size.x <= 0) return false;
  const int x0 = lane(x, 0), y0 = lane(y, 0);
  if (!sampler_detail::is_block(x, y, x0, y0)) return false;
  const Texture& t = s.texture->level(lod);
  if (t.format() == Format::rgba8 && x0 >= 1 && y0 >= 1 && x0 + 4 < size.x && y0 + 4 < size.y && x0 + 6 < t.pitch()) {
    // Inside the level: two 8-texel rows (32 bytes each) per vector.
    const int32_t* p = reinterpret_cast<const int32_t*>(t.texels<uint32_t>()) + ptrdiff_t(y0 - 1) * t.pitch() + (x0 - 1);
    sampler_detail::PackedWindow3x3 win;
    for (int k = 0; k < 3; ++k) win.p[k] = load_row_pair<vint>(p + ptrdiff_t(2 * k) * t.pitch(), t.pitch());
    use(win);
    return true;
  }
  const vint col = clamp(vint(x0 - 1) + vint(kWindowX), 0, size.x - 1);
  sampler_detail::Window3x3 win;
  for (int k = 0; k < 3; ++k) {
    win.w[k] = texelFetch<vfloat>(s, col, clamp(vint(y0 - 1 + 2 * k) + vint(kWindowY), 0, size.y - 1), lod);
  }
  use(win);
  return true;
}

// From texelWindow3x3's vectors to the block's lanes: lane 4 * row + col of the block
// takes window column col + k of window row row + 1 - (from the pair w[row / 2],
// w[row / 2 + 1] with permute2): k = 0, 1, 2 are the left, middle and right columns
// of its neighbourhood.
constexpr simd_detail::v16i window_to_block(int k) {
  return simd_detail::v16i{k,      k + 1,  k + 2,  k + 3,  k + 8,  k + 9,  k + 10, k + 11,
                           k + 16, k + 17, k + 18, k + 19, k + 24, k + 25, k + 26, k + 27};
}
inline constexpr simd_detail::v16i kWindowCol0 = window_to_block(0), kWindowCol1 = window_to_block(1),
                                   kWindowCol2 = window_to_block(2);

// ivec2(gl_FragCoord.xy): the pixel a fragment is in. GLSL's int() of a float drops the
// fractional part (GLSL 4.50 §5.4.1), as the GLSL twins compute it; for a fragment's window
// coordinates, which are >= 0, that is the floor. (The floor, written out, was 6% of
// Sobel's pass: bench_post.)
template <class T> XH_INLINE int_t<T> pixel_index(T coord) {
  if constexpr (std::is_same_v<T, float>) return static_cast<int>(coord);
  else return to_int(coord);
}

}  // namespace xh
