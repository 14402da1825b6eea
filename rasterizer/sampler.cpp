// Texture sampling and mipmap generation (see sampler.h).
#include "rasterizer/sampler.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "rasterizer/error.h"

namespace xh {

float srgb_to_linear(float c) {
  c = c > 0.0f ? (c < 1.0f ? c : 1.0f) : 0.0f;  // NaN -> 0
  return c <= 0.04045f ? c / 12.92f : pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float c) {
  c = c > 0.0f ? (c < 1.0f ? c : 1.0f) : 0.0f;
  return c <= 0.0031308f ? c * 12.92f : 1.055f * pow(c, 1.0f / 2.4f) - 0.055f;
}

namespace {

// A texel of level t as linear RGBA: Texture::read's value (R formats as (r, 0, 0, 1),
// r32ui as its value), with sRGB decoded.
glm::vec4 fetch(const Texture& t, int x, int y) {
  const glm::vec4 c = t.read(x, y);
  if (t.format() != Format::srgb8_alpha8) return c;
  return glm::vec4(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b), c.a);
}

// Texel index i of a level of size n under wrap mode w (GL 4.5 §8.14.2).
int wrap(int i, int n, Wrap w) {
  switch (w) {
    case Wrap::repeat: {
      const int m = i % n;
      return m < 0 ? m + n : m;
    }
    case Wrap::clamp_to_edge: return std::clamp(i, 0, n - 1);
    case Wrap::mirrored_repeat: {
      int m = i % (2 * n);
      if (m < 0) m += 2 * n;
      return m < n ? m : 2 * n - 1 - m;
    }
  }
  return 0;
}

// floor(x) as an int, saturated far outside any texture (no overflow for huge or NaN x).
int ifloor(float x) {
  if (!(x > -1e9f)) return -1000000000;
  if (!(x < 1e9f)) return 1000000000;
  return static_cast<int>(std::floor(x));
}

glm::vec4 sample_level(const Texture& t, const SamplerState& s, float u, float v, Filter f) {
  // GL leaves non-finite coordinates undefined; here they read the texel at 0.
  if (!std::isfinite(u)) u = 0.0f;
  if (!std::isfinite(v)) v = 0.0f;
  const int w = t.width(), h = t.height();
  const float x = u * float(w), y = v * float(h);
  if (f == Filter::nearest) {
    return fetch(t, wrap(ifloor(x), w, s.wrap_s), wrap(ifloor(y), h, s.wrap_t));
  }
  // Bilinear (eq. 8.10): i0 = floor(x - 1/2), alpha = frac(x - 1/2).
  const float xs = x - 0.5f, ys = y - 0.5f;
  const int i0 = ifloor(xs), j0 = ifloor(ys);
  const float a = xs - std::floor(xs), b = ys - std::floor(ys);
  const int x0 = wrap(i0, w, s.wrap_s), x1 = wrap(i0 + 1, w, s.wrap_s);
  const int y0 = wrap(j0, h, s.wrap_t), y1 = wrap(j0 + 1, h, s.wrap_t);
  const glm::vec4 t00 = fetch(t, x0, y0), t10 = fetch(t, x1, y0), t01 = fetch(t, x0, y1), t11 = fetch(t, x1, y1);
  const float a0 = 1.0f - a, b0 = 1.0f - b;
  // Written out so the order of operations is fixed (no FMA, no reassociation).
  return (t00 * a0 + t10 * a) * b0 + (t01 * a0 + t11 * a) * b;
}

}  // namespace

MipTexture::MipTexture(const Texture& base, bool mipmaps) {
  if (base.empty()) return;
  if (is_integer(base.format())) {
    throw Error(std::string("texture: ") + format_name(base.format()) + " cannot be filtered or mipmapped");
  }
  levels_.push_back(base);
  if (!mipmaps) return;
  const bool srgb = base.format() == Format::srgb8_alpha8;
  while (levels_.back().width() > 1 || levels_.back().height() > 1) {
    const Texture& src = levels_.back();
    const int w = std::max(1, src.width() / 2), h = std::max(1, src.height() / 2);
    Texture dst(src.format(), w, h);
    // Level l texels [x0, x1) x [y0, y1) with weights: 2 per side normally; 3 where an odd
    // last row/column is folded in (weights 1, 1, 1 then normalized).
    for (int y = 0; y < h; ++y) {
      const int sy0 = src.height() == 1 ? 0 : 2 * y;
      const int sy1 = src.height() == 1 ? 1 : (y == h - 1 ? src.height() : 2 * y + 2);
      for (int x = 0; x < w; ++x) {
        const int sx0 = src.width() == 1 ? 0 : 2 * x;
        const int sx1 = src.width() == 1 ? 1 : (x == w - 1 ? src.width() : 2 * x + 2);
        glm::dvec4 sum(0.0);
        for (int j = sy0; j < sy1; ++j) {
          for (int i = sx0; i < sx1; ++i) sum += glm::dvec4(fetch(src, i, j));
        }
        const glm::vec4 c = glm::vec4(sum / double((sx1 - sx0) * (sy1 - sy0)));
        const size_t k = static_cast<size_t>(y) * dst.pitch() + x;
        switch (dst.format()) {
          case Format::rgba8:
          case Format::srgb8_alpha8: {
            const glm::vec4 e = srgb ? glm::vec4(linear_to_srgb(c.r), linear_to_srgb(c.g), linear_to_srgb(c.b), c.a) : c;
            dst.texels<uint32_t>()[k] = float_to_unorm8(e.r) | float_to_unorm8(e.g) << 8 | float_to_unorm8(e.b) << 16 |
                                        float_to_unorm8(e.a) << 24;
            break;
          }
          case Format::rgba32f: dst.texels<glm::vec4>()[k] = c; break;
          default: dst.texels<float>()[k] = c.r; break;
        }
      }
    }
    levels_.push_back(std::move(dst));
  }
}

MipTexture MipTexture::from_levels(std::vector<Texture> levels) {
  if (levels.empty() || levels[0].empty()) throw Error("texture: a mip chain needs a level 0");
  if (is_integer(levels[0].format())) {
    throw Error(std::string("texture: ") + format_name(levels[0].format()) + " cannot be filtered or mipmapped");
  }
  for (size_t l = 1; l < levels.size(); ++l) {
    const Texture& a = levels[l - 1];
    const Texture& b = levels[l];
    if (b.format() != a.format() || b.width() != std::max(1, a.width() / 2) ||
        b.height() != std::max(1, a.height() / 2)) {
      throw Error("texture: mip level " + std::to_string(l) + " is not half of level " + std::to_string(l - 1) +
                  " in the same format (GL 4.5 §8.14.3)");
    }
  }
  MipTexture m;
  m.levels_ = std::move(levels);
  return m;
}

MipTexture MipTexture::view(const Texture& target) {
  MipTexture m;
  m.external_ = &target;
  return m;
}

float compute_lod(const Sampler2D& s, float dudx, float dvdx, float dudy, float dvdy) {
  if (!s.texture || s.texture->empty()) return 0.0f;
  const float w = float(s.texture->level(0).width()), h = float(s.texture->level(0).height());
  const float ax = dudx * w, ay = dvdx * h, bx = dudy * w, by = dvdy * h;
  const float rho2 = std::max(ax * ax + ay * ay, bx * bx + by * by);
  // log2(rho) = log2(rho^2) / 2; our log2 on both paths.
  float lambda = log2(rho2) * 0.5f + s.state.lod_bias;
  if (lambda != lambda) lambda = 0.0f;  // NaN derivatives: the base level
  return std::clamp(lambda, s.state.min_lod, s.state.max_lod);
}

glm::vec4 sample_lod(const Sampler2D& s, float u, float v, float lambda) {
  if (!s.texture || s.texture->empty()) return glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
  const SamplerState& st = s.state;
  if (lambda != lambda) lambda = 0.0f;
  lambda = std::clamp(lambda, st.min_lod, st.max_lod);
  const int q = s.texture->levels() - 1;
  if (lambda <= 0.0f || st.mip_filter == MipFilter::none) {
    // Magnification, or minification without mipmaps: the base level.
    return sample_level(s.texture->level(0), st, u, v, lambda <= 0.0f ? st.mag_filter : st.min_filter);
  }
  if (st.mip_filter == MipFilter::nearest) {
    // §8.14.3: d = 0 for lambda <= 1/2, else ceil(lambda + 1/2) - 1, at most q.
    const int d = lambda <= 0.5f ? 0 : std::min(q, static_cast<int>(std::ceil(lambda + 0.5f)) - 1);
    return sample_level(s.texture->level(d), st, u, v, st.min_filter);
  }
  // Linear between floor(lambda) and the next level (both clamped to q).
  const int d1 = std::min(q, static_cast<int>(std::floor(lambda)));
  const int d2 = std::min(q, d1 + 1);
  const float f = lambda - std::floor(lambda);
  const glm::vec4 c1 = sample_level(s.texture->level(d1), st, u, v, st.min_filter);
  if (d1 == d2 || lambda >= float(q)) return c1;
  const glm::vec4 c2 = sample_level(s.texture->level(d2), st, u, v, st.min_filter);
  return c1 * (1.0f - f) + c2 * f;
}

glm::vec4 texel_fetch(const MipTexture& t, int x, int y, int lod) {
  if (t.empty() || lod < 0 || lod >= t.levels()) return glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
  const Texture& l = t.level(lod);
  if (x < 0 || y < 0 || x >= l.width() || y >= l.height()) return glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
  return fetch(l, x, y);
}

namespace {

// Scattered coordinates in an RGBA8 level (pixelation's block means and upscale): 16
// loads and the same conversion, without a call per lane.
XH_INLINE tvec4<vfloat> fetch_lanes(const MipTexture* t, const vint& x, const vint& y, int lod) {
  if (t && !t->empty() && lod >= 0 && lod < t->levels() && t->level(lod).format() == Format::rgba8) {
    const Texture& l = t->level(lod);
    const uint32_t* p = l.texels<uint32_t>();
    vint v;
    vmask inside;
    for (int i = 0; i < kLanes; ++i) {
      const int xi = x[i], yi = y[i];
      const bool in = xi >= 0 && yi >= 0 && xi < l.width() && yi < l.height();
      inside.set(i, in);
      v.set(i, in ? int32_t(p[size_t(yi) * size_t(l.pitch()) + size_t(xi)]) : 0);
    }
    // Texture::read's conversion on all lanes at once; (0, 0, 0, 1) outside.
    tvec4<vfloat> c = unpack_rgba8(v);
    c.w = select(inside, c.w, vfloat(1.0f));
    return c;
  }
  tvec4<vfloat> r;
  for (int i = 0; i < kLanes; ++i) {
    const glm::vec4 c = t ? texel_fetch(*t, x[i], y[i], lod) : glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
    r.x.set(i, c.r);
    r.y.set(i, c.g);
    r.z.set(i, c.b);
    r.w.set(i, c.a);
  }
  return r;
}

// Compiled for baseline x86-64 and for AVX-512 (the same bits: every operation is exact
// per lane), as the tile loops are: baseline code runs the 16 lanes as four SSE registers.
XH_FLATTEN tvec4<vfloat> fetch_lanes_generic(const MipTexture* t, const vint& x, const vint& y, int lod) {
  return fetch_lanes(t, x, y, lod);
}
// The AVX-512 copy gathers the RGBA8 texels with one masked vpgatherdd instead of 16
// loads and lane inserts (pixelation's block means: 81 such fetches per fragment block).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN tvec4<vfloat> fetch_lanes_avx512(
    const MipTexture* t, const vint& x, const vint& y, int lod) {
  if (t && !t->empty() && lod >= 0 && lod < t->levels() && t->level(lod).format() == Format::rgba8) {
    const Texture& l = t->level(lod);
    __m512i xi, yi;
    std::memcpy(&xi, &x.v, sizeof(xi));
    std::memcpy(&yi, &y.v, sizeof(yi));
    const __mmask16 in = _mm512_cmpge_epi32_mask(xi, _mm512_setzero_si512()) &
                         _mm512_cmpge_epi32_mask(yi, _mm512_setzero_si512()) &
                         _mm512_cmplt_epi32_mask(xi, _mm512_set1_epi32(l.width())) &
                         _mm512_cmplt_epi32_mask(yi, _mm512_set1_epi32(l.height()));
    // y * pitch + x < 2^28 texels (kMaxTextureSize squared): no overflow in 32 bits.
    const __m512i at = _mm512_add_epi32(_mm512_mullo_epi32(yi, _mm512_set1_epi32(l.pitch())), xi);
    const __m512i g = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), in, at, l.texels<uint32_t>(), 4);
    vint v;
    std::memcpy(&v.v, &g, sizeof(g));
    tvec4<vfloat> c = unpack_rgba8(v);
    c.w = select(vmask::from_bits(in), c.w, vfloat(1.0f));  // (0, 0, 0, 1) outside
    return c;
  }
  return fetch_lanes(t, x, y, lod);
}

// Lane by lane: each lane's level, its rows, its four texels.
XH_INLINE void bilinear_texels_lanes(const MipTexture& m, const vint& d, const vint& x0, const vint& x1,
                                     const vint& y0, const vint& y1, vint t[4]) {
  for (int i = 0; i < kLanes; ++i) {
    const Texture& l = m.level(d[i]);
    const uint32_t* p = l.texels<uint32_t>();
    const ptrdiff_t r0 = ptrdiff_t(y0[i]) * l.pitch(), r1 = ptrdiff_t(y1[i]) * l.pitch();
    t[0].set(i, int32_t(p[r0 + x0[i]]));
    t[1].set(i, int32_t(p[r0 + x1[i]]));
    t[2].set(i, int32_t(p[r1 + x0[i]]));
    t[3].set(i, int32_t(p[r1 + x1[i]]));
  }
}
XH_FLATTEN void bilinear_texels_generic(const MipTexture& m, const vint& d, const vint& x0, const vint& x1,
                                        const vint& y0, const vint& y1, vint t[4]) {
  bilinear_texels_lanes(m, d, x0, x1, y0, y1, t);
}
// The AVX-512 copy, for the blocks footprint_texels (sampler.h) does not read from one
// window: where the 16 lanes share one level, four 16-lane vpgatherdd instead of the lane
// loop (64 scalar loads and as many lane extracts and inserts).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) XH_FLATTEN void bilinear_texels_avx512(
    const MipTexture& m, const vint& d, const vint& x0, const vint& x1, const vint& y0, const vint& y1, vint t[4]) {
  __m512i dv;
  std::memcpy(&dv, &d.v, sizeof(dv));
  const int level = d[0];
  if (_mm512_cmpneq_epi32_mask(dv, _mm512_set1_epi32(level)) != 0) {
    bilinear_texels_lanes(m, d, x0, x1, y0, y1, t);
    return;
  }
  const Texture& l = m.level(level);
  const int32_t* p = reinterpret_cast<const int32_t*>(l.texels<uint32_t>());
  __m512i xa, xb, ya, yb;
  std::memcpy(&xa, &x0.v, sizeof(xa));
  std::memcpy(&xb, &x1.v, sizeof(xb));
  std::memcpy(&ya, &y0.v, sizeof(ya));
  std::memcpy(&yb, &y1.v, sizeof(yb));
  // y * pitch + x < 2^28 texels (kMaxTextureSize squared): no overflow in 32 bits.
  const __m512i pitch = _mm512_set1_epi32(l.pitch());
  const __m512i r0 = _mm512_mullo_epi32(ya, pitch), r1 = _mm512_mullo_epi32(yb, pitch);
  // The masked form with a zero pass-through: the plain one's undefined operand warns.
  const __m512i z = _mm512_setzero_si512();
  const __m512i g[4] = {_mm512_mask_i32gather_epi32(z, 0xFFFF, _mm512_add_epi32(r0, xa), p, 4),
                        _mm512_mask_i32gather_epi32(z, 0xFFFF, _mm512_add_epi32(r0, xb), p, 4),
                        _mm512_mask_i32gather_epi32(z, 0xFFFF, _mm512_add_epi32(r1, xa), p, 4),
                        _mm512_mask_i32gather_epi32(z, 0xFFFF, _mm512_add_epi32(r1, xb), p, 4)};
  for (int k = 0; k < 4; ++k) std::memcpy(&t[k].v, &g[k], sizeof(g[k]));
}

}  // namespace

void bilinear_texels(const MipTexture& m, const vint& d, const vint& x0, const vint& x1, const vint& y0,
                     const vint& y1, vint t[4]) {
  static const bool wide = cpu_has_avx512();
  if (wide) bilinear_texels_avx512(m, d, x0, x1, y0, y1, t);
  else bilinear_texels_generic(m, d, x0, x1, y0, y1, t);
}

tvec4<vfloat> texel_fetch_lanes(const MipTexture* t, const vint& x, const vint& y, int lod) {
  // Out of line on purpose: inlined into texelFetch it bloated every fetch site and made
  // the 4x4-block path of a 3x3 pass 1.8x slower (bench_post: 23.6 -> 41.7 ms). Chosen
  // per machine: the AVX-512 copy took pixelation's two passes at 1080p on 2 threads from
  // 11.4 to 10.7 ms (crosshatch bench torus:60x50 --filter diffuse+pixelation, post).
  static const bool wide = cpu_has_avx512();
  return wide ? fetch_lanes_avx512(t, x, y, lod) : fetch_lanes_generic(t, x, y, lod);
}

}  // namespace xh
