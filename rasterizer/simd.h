// The SIMD lane types of the fast shading path: 16 floats (one 4x4 pixel block, or 16
// vertices) processed at once. Shader functors are templates over their number type;
// `float` is the reference path and `vfloat` the fast one (DESIGN.md, "Speed").
//
// Why GCC vector extensions and not std::experimental::simd: they compile to one zmm
// register under AVX-512 and to four xmm registers on a baseline x86-64, with the
// same IEEE semantics per lane, and `?:`, comparisons and conversions are built in. Every
// operation here is correctly rounded (+ - * / sqrt) or exact (floor, min, compares),
// so a lane gives the same bits as the scalar `float` code in glsl.h: that is the
// contract that lets the scalar path be an exact oracle for this one.
//
// Lane order inside a 4x4 block is row-major: lane = 4*y + x (y counted upward, as
// gl_FragCoord). The 2x2 quads that derivatives need are lanes {0,1,4,5}, {2,3,6,7},
// {8,9,12,13}, {10,11,14,15}; the horizontal neighbour of lane i is i^1, the vertical i^4.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include <immintrin.h>

namespace xh {

inline constexpr int kLanes = 16;

namespace simd_detail {
typedef float v16f __attribute__((vector_size(64)));
typedef int32_t v16i __attribute__((vector_size(64)));
}  // namespace simd_detail

// XH_SANITIZE (the sanitizer presets): plain inline and no flatten, so the instrumented
// build compiles in minutes instead of the better part of an hour; the code is the same.
#ifdef XH_SANITIZE
#define XH_INLINE inline
#define XH_FLATTEN
#else
#define XH_INLINE inline __attribute__((always_inline))
#define XH_FLATTEN __attribute__((flatten))
#endif

// Fully unrolls the loop it precedes (a loop over a block's corners, textures or channels):
// inside a tile function flattened to thousands of instructions, GCC 12 kept such short
// loops rolled, with their arrays of vectors on the stack (stores and reloads each turn).
#define XH_UNROLL _Pragma("GCC unroll 16")

namespace simd_detail {
// The 16 lanes folded with op (associative and commutative: |, min), in lane 0: four
// levels of shuffles (a handful of instructions, not 16 extracts and scalar steps).
template <class Op> XH_INLINE int32_t fold_lanes(v16i t, Op op) {
  t = op(t, __builtin_shufflevector(t, t, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7));
  t = op(t, __builtin_shufflevector(t, t, 4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11));
  t = op(t, __builtin_shufflevector(t, t, 2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13));
  t = op(t, __builtin_shufflevector(t, t, 1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14));
  return t[0];
}
inline constexpr auto lane_or = [](v16i a, v16i b) { return a | b; };
}  // namespace simd_detail

// Whether this processor runs the AVX-512 copies of the lane code (the tile loops, the
// vertex stage, texel_fetch_lanes): AVX-512 F, BW, DQ and VL, detected once.
inline bool cpu_has_avx512() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
  }();
  return has;
}

struct vmask;
struct vint;

// 16 floats. Implicitly built from a float (broadcast), so `x * 2.0f` reads like GLSL.
struct vfloat {
  simd_detail::v16f v;
  XH_INLINE vfloat() : v{} {}
  XH_INLINE vfloat(float s) : v(simd_detail::v16f{} + s) {}  // NOLINT: broadcast, as GLSL
  XH_INLINE explicit vfloat(simd_detail::v16f x) : v(x) {}
  XH_INLINE float operator[](int i) const { return v[i]; }
  XH_INLINE void set(int i, float s) { v[i] = s; }
  XH_INLINE static vfloat load(const float* p) {
    vfloat r;
    std::memcpy(&r.v, p, sizeof(r.v));
    return r;
  }
  XH_INLINE void store(float* p) const { std::memcpy(p, &v, sizeof(v)); }
  XH_INLINE vfloat& operator+=(vfloat o) { v += o.v; return *this; }
  XH_INLINE vfloat& operator-=(vfloat o) { v -= o.v; return *this; }
  XH_INLINE vfloat& operator*=(vfloat o) { v *= o.v; return *this; }
  XH_INLINE vfloat& operator/=(vfloat o) { v /= o.v; return *this; }
};

// A per-lane boolean: all bits set (true) or clear (false), as a GLSL bvec would be
// held by a GPU. GLSL `if` becomes select(mask, a, b).
struct vmask {
  simd_detail::v16i m;
  XH_INLINE vmask() : m{} {}
  XH_INLINE explicit vmask(simd_detail::v16i x) : m(x) {}
  XH_INLINE vmask(bool b) : m(simd_detail::v16i{} + (b ? -1 : 0)) {}  // NOLINT: broadcast
  XH_INLINE bool operator[](int i) const { return m[i] != 0; }
  XH_INLINE void set(int i, bool b) { m[i] = b ? -1 : 0; }
  // The lanes as a plain integer vector (all-ones bits or 0) made by a float select,
  // which GCC cannot fold back into a boolean vector: see the combinators below for why.
  XH_INLINE simd_detail::v16i plain() const {
    using simd_detail::v16f;
    const v16f ones = v16f{} + __builtin_bit_cast(float, int32_t(-1));
    const v16f f = m != 0 ? ones : v16f{};
    simd_detail::v16i r;
    std::memcpy(&r, &f, sizeof(r));
    return r;
  }
  // The 16 lanes as a bit mask (bit i = lane i): lane weights, then an OR fold.
  XH_INLINE uint32_t bits() const {
    const simd_detail::v16i w = {1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 32768};
    return static_cast<uint32_t>(simd_detail::fold_lanes(m & w, simd_detail::lane_or));
  }
  XH_INLINE static vmask from_bits(uint32_t b) {
    using simd_detail::v16i;
    const v16i w = {1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 32768};
    return vmask(((v16i{} + static_cast<int32_t>(b)) & w) != 0);
  }
};

// 16 signed 32-bit integers (GLSL int).
struct vint {
  simd_detail::v16i v;
  XH_INLINE vint() : v{} {}
  XH_INLINE vint(int32_t s) : v(broadcast(s)) {}  // NOLINT: broadcast
  XH_INLINE explicit vint(simd_detail::v16i x) : v(x) {}
  // The broadcast built from the integer's bits as a float vector: GCC 12 expanded
  // v16i{} + s, under AVX-512, into 16 masked one-lane broadcasts (kmovw and
  // vpbroadcastd{k} per lane: 1678 such instructions in the binary) wherever the
  // broadcast fed a compare and a select; through the float domain it is one vmovd
  // and one vbroadcastss. No arithmetic touches the bits.
  XH_INLINE static simd_detail::v16i broadcast(int32_t s) {
    const float f = __builtin_bit_cast(float, s);
    simd_detail::v16i r;
    const simd_detail::v16f b = {f, f, f, f, f, f, f, f, f, f, f, f, f, f, f, f};
    std::memcpy(&r, &b, sizeof(r));
    return r;
  }
  XH_INLINE int32_t operator[](int i) const { return v[i]; }
  XH_INLINE void set(int i, int32_t s) { v[i] = s; }
};

// Arithmetic: correctly rounded, lane by lane.
XH_INLINE vfloat operator+(vfloat a, vfloat b) { return vfloat(a.v + b.v); }
XH_INLINE vfloat operator-(vfloat a, vfloat b) { return vfloat(a.v - b.v); }
XH_INLINE vfloat operator*(vfloat a, vfloat b) { return vfloat(a.v * b.v); }
XH_INLINE vfloat operator/(vfloat a, vfloat b) { return vfloat(a.v / b.v); }
XH_INLINE vfloat operator-(vfloat a) { return vfloat(-a.v); }

XH_INLINE vmask operator<(vfloat a, vfloat b) { return vmask(a.v < b.v); }
XH_INLINE vmask operator<=(vfloat a, vfloat b) { return vmask(a.v <= b.v); }
XH_INLINE vmask operator>(vfloat a, vfloat b) { return vmask(a.v > b.v); }
XH_INLINE vmask operator>=(vfloat a, vfloat b) { return vmask(a.v >= b.v); }
XH_INLINE vmask operator==(vfloat a, vfloat b) { return vmask(a.v == b.v); }
XH_INLINE vmask operator!=(vfloat a, vfloat b) { return vmask(a.v != b.v); }

// Combining masks. A compare written in these (non-AVX-512) inline functions has GCC 12's
// baseline boolean vector type (32-bit booleans); once inlined into an AVX-512 tile
// function, whose compares make k-register masks, such a boolean that is not consumed by
// a select at once (combined with &, |, ~) was lowered lane by lane: vcomiss, seta, neg
// and an insert per lane (128 vcomiss in hatching's tile function, from log2's
// `x < 0 || x != x` and the trilinear blend's mask). So each operand is first made a
// plain integer vector (vmask::plain), which GCC cannot fold back into a boolean: one
// masked move per operand, and the combination stays one vector instruction.
XH_INLINE vmask operator&&(vmask a, vmask b) { return vmask(a.plain() & b.plain()); }
XH_INLINE vmask operator||(vmask a, vmask b) { return vmask(a.plain() | b.plain()); }
XH_INLINE vmask operator&(vmask a, vmask b) { return vmask(a.plain() & b.plain()); }
XH_INLINE vmask operator|(vmask a, vmask b) { return vmask(a.plain() | b.plain()); }
XH_INLINE vmask operator!(vmask a) { return vmask(~a.plain()); }
// The lanes of m as bits (vmask::bits), in code that knows at compile time whether it is
// compiled for AVX-512 (Wide: raster.h's AVX-512 copies of the tile loop). There a
// mask is one vptestmd into a k register and one kmovw, where the portable OR fold is
// nine dependent shuffles and ORs: the fold of each block's coverage and early depth
// test was 9-11% of the diffuse tile function's samples (6k torus, 1080p).
// bits_avx512 carries the target itself and is not always_inline: GCC inlines an
// always_inline callee into each caller before that caller is flattened into the AVX-512
// loop, and refuses a target mismatch there; `flatten` inlines it into the loops. It takes
// m by reference so that a call (XH_SANITIZE builds do not flatten) passes no zmm value.
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline uint32_t bits_avx512(
    const vmask& m) {
  const __m512i x = reinterpret_cast<__m512i>(m.m);
  return _mm512_test_epi32_mask(x, x);
}
template <bool Wide> XH_INLINE uint32_t lane_bits(const vmask& m) {
  if constexpr (Wide) return bits_avx512(m);
  else return m.bits();
}

XH_INLINE bool any(vmask a) { return a.bits() != 0; }
XH_INLINE bool all(vmask a) { return a.bits() == 0xFFFFu; }
XH_INLINE bool any(bool a) { return a; }
XH_INLINE bool all(bool a) { return a; }

XH_INLINE vint operator+(vint a, vint b) { return vint(a.v + b.v); }
XH_INLINE vint operator-(vint a, vint b) { return vint(a.v - b.v); }
XH_INLINE vint operator*(vint a, vint b) { return vint(a.v * b.v); }
XH_INLINE vint operator&(vint a, vint b) { return vint(a.v & b.v); }
XH_INLINE vint operator|(vint a, vint b) { return vint(a.v | b.v); }
XH_INLINE vint operator^(vint a, vint b) { return vint(a.v ^ b.v); }
XH_INLINE vint operator<<(vint a, int s) { return vint(a.v << s); }
XH_INLINE vint operator>>(vint a, int s) { return vint(a.v >> s); }
// Each lane shifted by its own count, 0..31 (one vpsravd).
XH_INLINE vint operator>>(vint a, vint s) { return vint(a.v >> s.v); }
XH_INLINE vmask operator<(vint a, vint b) { return vmask(a.v < b.v); }
XH_INLINE vmask operator>(vint a, vint b) { return vmask(a.v > b.v); }
XH_INLINE vmask operator==(vint a, vint b) { return vmask(a.v == b.v); }

// select(m, a, b): a where m is true, else b (GLSL's mix(b, a, bvec) / a ternary).
XH_INLINE vfloat select(vmask m, vfloat a, vfloat b) {
  return vfloat(m.m != 0 ? a.v : b.v);
}
XH_INLINE vint select(vmask m, vint a, vint b) { return vint(m.m != 0 ? a.v : b.v); }
XH_INLINE float select(bool m, float a, float b) { return m ? a : b; }
XH_INLINE int32_t select(bool m, int32_t a, int32_t b) { return m ? a : b; }
// clamp(c, 0, 1) with NaN -> 0 (float_to_unorm8's saturation) in two instructions, where
// GCC keeps the selects as two compare-and-blend pairs: vmaxps(c, 0) is c > 0 ? c : 0 (its
// second operand for NaN), vminps(m, 1) is m < 1 ? m : 1: the selects' order, so the same
// bits. Out of line with its target for the reason bits_avx512 is, and through references:
// a vfloat returned by value from an AVX-512 function comes back in a register where a
// caller compiled without it (a test, an unflattened XH_SANITIZE build) reads memory.
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline void saturate_avx512(const vfloat& c,
                                                                                        vfloat& out) {
  __m512 x;
  std::memcpy(&x, &c.v, sizeof(x));  // c may be 16-byte aligned (a generic caller's vfloat)
  // The masked forms with every lane set: the plain ones pass _mm512_undefined_ps, which
  // GCC 12 warns is used uninitialized.
  const __m512 zero = _mm512_setzero_ps();
  const __m512 m = _mm512_mask_max_ps(zero, __mmask16(0xFFFF), x, zero);
  const __m512 r = _mm512_mask_min_ps(zero, __mmask16(0xFFFF), m, _mm512_set1_ps(1.0f));
  std::memcpy(&out.v, &r, sizeof(r));
}
template <bool Wide> XH_INLINE vfloat saturate(vfloat c) {
  if constexpr (Wide) {
    vfloat r;
    saturate_avx512(c, r);
    return r;
  } else {
    return select(c > vfloat(0.0f), select(c < vfloat(1.0f), c, vfloat(1.0f)), vfloat(0.0f));
  }
}
// GLSL clamp(ivec, int, int): one compare per select (see is_zero on combined masks).
XH_INLINE vint clamp(vint x, int32_t lo, int32_t hi) {
  return select(x < vint(lo), vint(lo), select(vint(hi) < x, vint(hi), x));
}
XH_INLINE int32_t clamp(int32_t x, int32_t lo, int32_t hi) { return x < lo ? lo : (hi < x ? hi : x); }

// Bit casts and conversions (truncation toward zero, as GLSL int(x)).
XH_INLINE vint float_bits_to_int(vfloat a) {
  vint r;
  std::memcpy(&r.v, &a.v, sizeof(r.v));
  return r;
}
XH_INLINE vfloat int_bits_to_float(vint a) {
  vfloat r;
  std::memcpy(&r.v, &a.v, sizeof(r.v));
  return r;
}
XH_INLINE int32_t float_bits_to_int(float a) {
  int32_t r;
  std::memcpy(&r, &a, sizeof(r));
  return r;
}
XH_INLINE float int_bits_to_float(int32_t a) {
  float r;
  std::memcpy(&r, &a, sizeof(r));
  return r;
}
XH_INLINE vint to_int(vfloat a) { return vint(__builtin_convertvector(a.v, simd_detail::v16i)); }
XH_INLINE vfloat to_float(vint a) { return vfloat(__builtin_convertvector(a.v, simd_detail::v16f)); }
XH_INLINE int32_t to_int(float a) { return static_cast<int32_t>(a); }
XH_INLINE float to_float(int32_t a) { return static_cast<float>(a); }

// c / 255 for integer lanes c in 0..255: a unorm8 channel as a float (GL 4.5 eq. 2.1),
// bit for bit the division Texture::read does, as c * 0x1.01p-8 + c * 0x1.010102p-24:
// 1/255 split into a 12-bit head (257 / 2^16, so the first product is exact) and its
// remainder, and the sum's single rounding lands on the correctly rounded c / 255 for
// every c in 0..255 (Simd.Unorm8ToFloatIsTheDivision checks all 256). Two multiplies and an
// add instead of a division: vdivps took 3 cycles a vector here, and a bilinear sample
// converts 12 vectors. (c * (1 / 255.0f) alone differs for 126 of the 256 values.)
XH_INLINE vfloat unorm8_to_float(vint c) {
  const vfloat f = to_float(c);
  return f * 0x1.01p-8f + f * 0x1.010102p-24f;
}
XH_INLINE float unorm8_to_float(int32_t c) { return float(c) / 255.0f; }

// Exact functions, lane by lane. sqrt's loop vectorizes to one instruction (vsqrtps).
XH_INLINE vfloat sqrt(vfloat a) {
  vfloat r;
  for (int i = 0; i < kLanes; ++i) r.v[i] = __builtin_sqrtf(a.v[i]);
  return r;
}
// floor's does not (GCC 12 left 16 scalar vrndscaless per call: 12% of pixelation's
// upscale), so it is written out, exact for every float: below 2^23 in magnitude the
// truncated integer, one lower where truncation rounded a negative up; from 2^23 on (and
// inf, NaN) every float is its own floor. The result keeps the argument's sign, so
// floor(-0.0) = -0.0 and floor(-0.25) = -1 as __builtin_floorf gives them.
XH_INLINE vfloat floor(vfloat a) {
  using simd_detail::v16f;
  using simd_detail::v16i;
  const v16f t = __builtin_convertvector(__builtin_convertvector(a.v, v16i), v16f);
  const v16f f = a.v < t ? t - 1.0f : t;
  v16i mag, sign;
  std::memcpy(&mag, &a.v, sizeof(mag));
  sign = mag & INT32_MIN;
  mag &= INT32_MAX;
  const v16f r = mag < 0x4B000000 ? f : a.v;  // |a| < 2^23 (NaN's bits compare above)
  v16i rb;
  std::memcpy(&rb, &r, sizeof(rb));
  rb |= sign;
  vfloat out;
  std::memcpy(&out.v, &rb, sizeof(rb));
  return out;
}
// ceil(a) = -floor(-a), exactly (signs of zero included).
XH_INLINE vfloat ceil(vfloat a) { return vfloat(-floor(vfloat(-a.v)).v); }
XH_INLINE vfloat abs(vfloat a) {
  return int_bits_to_float(float_bits_to_int(a) & vint(0x7fffffff));
}
// GLSL min/max: min(x, y) = y < x ? y : x (GLSL 4.50 §8.3). Same rule on both paths,
// so NaN handling matches too.
XH_INLINE vfloat min(vfloat a, vfloat b) { return select(b < a, b, a); }
XH_INLINE vfloat max(vfloat a, vfloat b) { return select(a < b, b, a); }

XH_INLINE float sqrt(float a) { return __builtin_sqrtf(a); }
XH_INLINE float floor(float a) { return __builtin_floorf(a); }
XH_INLINE float ceil(float a) { return __builtin_ceilf(a); }
XH_INLINE float abs(float a) { return int_bits_to_float(float_bits_to_int(a) & 0x7fffffff); }
XH_INLINE float min(float a, float b) { return b < a ? b : a; }
XH_INLINE float max(float a, float b) { return a < b ? b : a; }

// Horizontal and vertical neighbours inside each 2x2 quad, for dFdx / dFdy.
XH_INLINE vfloat quad_swap_x(vfloat a) {
  return vfloat(__builtin_shufflevector(a.v, a.v, 1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14));
}
XH_INLINE vfloat quad_swap_y(vfloat a) {
  return vfloat(__builtin_shufflevector(a.v, a.v, 4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11));
}

// Number-type traits: the mask and integer types that go with a float type.
template <class T> struct number_traits;
template <> struct number_traits<float> {
  using mask = bool;
  using integer = int32_t;
  static constexpr int lanes = 1;
};
template <> struct number_traits<vfloat> {
  using mask = vmask;
  using integer = vint;
  static constexpr int lanes = kLanes;
};
template <class T> using mask_t = typename number_traits<T>::mask;
template <class T> using int_t = typename number_traits<T>::integer;

// Lane access that works for both number types (lane 0 of a float is the float).
XH_INLINE float lane(float a, int) { return a; }
XH_INLINE float lane(vfloat a, int i) { return a[i]; }
XH_INLINE int32_t lane(int32_t a, int) { return a; }
XH_INLINE int32_t lane(vint a, int i) { return a[i]; }
XH_INLINE void set_lane(float& a, int, float s) { a = s; }
XH_INLINE void set_lane(vfloat& a, int i, float s) { a.set(i, s); }

// Whether every lane is 0: the halves ORed down to 128 bits, then one SSE2 compare and
// byte mask (SSE2 is in every x86-64, so both copies of the lane code have it). A compare
// of the 16 lanes can cost 16 scalar compares where GCC lowers it outside an AVX-512
// function, and the OR tree down to one lane (fold_lanes) takes two more shuffles.
XH_INLINE bool is_zero(vint a) {
  typedef int32_t v8i __attribute__((vector_size(32)));
  typedef int32_t v4i __attribute__((vector_size(16)));
  typedef char v16c __attribute__((vector_size(16)));
  const v8i h = __builtin_shufflevector(a.v, a.v, 0, 1, 2, 3, 4, 5, 6, 7) |
                __builtin_shufflevector(a.v, a.v, 8, 9, 10, 11, 12, 13, 14, 15);
  const v4i q = __builtin_shufflevector(h, h, 0, 1, 2, 3) | __builtin_shufflevector(h, h, 4, 5, 6, 7);
  return __builtin_ia32_pmovmskb128(reinterpret_cast<v16c>(q == 0)) == 0xFFFF;
}
// The least of the 16 lanes.
XH_INLINE int32_t lane_min(vint a) {
  return simd_detail::fold_lanes(a.v, [](simd_detail::v16i x, simd_detail::v16i y) { return y < x ? y : x; });
}

// Each lane's offset inside its 4x4 block (lane = 4*y + x).
inline constexpr simd_detail::v16i kBlockX = {0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3};
inline constexpr simd_detail::v16i kBlockY = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3};

// A 4x4 block of 4-byte texels in lane order from rows p, p + pitch, ... (four 16-byte
// loads and two shuffle levels, instead of 16 scalar loads).
template <class V, class E>
XH_INLINE V load_rows(const E* p, int pitch) {
  typedef E v4 __attribute__((vector_size(16)));
  typedef E v8 __attribute__((vector_size(32)));
  v4 r0, r1, r2, r3;
  std::memcpy(&r0, p, 16);
  std::memcpy(&r1, p + pitch, 16);
  std::memcpy(&r2, p + 2 * pitch, 16);
  std::memcpy(&r3, p + 3 * pitch, 16);
  const v8 lo = __builtin_shufflevector(r0, r1, 0, 1, 2, 3, 4, 5, 6, 7);
  const v8 hi = __builtin_shufflevector(r2, r3, 0, 1, 2, 3, 4, 5, 6, 7);
  return V(__builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
}

// Two rows of eight 4-byte texels, p and p + pitch, as lanes 0-7 and 8-15 (two 32-byte
// loads joined in a register).
template <class V, class E>
XH_INLINE V load_row_pair(const E* p, int pitch) {
  typedef E v8 __attribute__((vector_size(32)));
  v8 r0, r1;
  std::memcpy(&r0, p, 32);
  std::memcpy(&r1, p + pitch, 32);
  return V(__builtin_shufflevector(r0, r1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
}
// Each lane's place in a pair of 8-texel rows (load_row_pair).
inline constexpr simd_detail::v16i kWindowX = {0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7};
inline constexpr simd_detail::v16i kWindowY = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1};

// Lane i of the result is lane i + N of the 32 lanes a, b (a's lanes, then b's): one valignd.
template <int N> XH_INLINE vfloat shift_lanes(const vfloat& a, const vfloat& b) {
  static_assert(N > 0 && N < kLanes);
  constexpr simd_detail::v16i idx = {N,      N + 1,  N + 2,  N + 3,  N + 4,  N + 5,  N + 6,  N + 7,
                                     N + 8,  N + 9,  N + 10, N + 11, N + 12, N + 13, N + 14, N + 15};
  return vfloat(__builtin_shuffle(a.v, b.v, idx));
}
// Lane i of the result is lane idx[i] (0..31) of a's lanes followed by b's: one vpermt2ps.
XH_INLINE vfloat permute2(const vfloat& a, const vfloat& b, const simd_detail::v16i& idx) {
  return vfloat(__builtin_shuffle(a.v, b.v, idx));
}

}  // namespace xh
