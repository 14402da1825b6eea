// GLSL's vector types and built-in functions for both number types of the shader
// functors: T = float (the reference path) and T = vfloat (16 lanes, the fast path).
// One template source serves both, so a shader written with these reads like its GLSL
// twin and gives the same bits on both paths (only correctly rounded operations, a fixed
// evaluation order, no FMA contraction: see CMakeLists.txt).
//
// Uniforms stay GLM types (glm::vec3, glm::mat4): they are the same for every lane.
// tvecN<T> is built from them by broadcast, and glm matrices multiply tvecN<T> here,
// always in the same order of operations (column by column, left to right), never by
// GLM's own operator, whose order we do not control.
//
// exp2, log2 and pow are our own (not libm): libm's float pow is not the same function
// on every machine, and there is none for lanes. Their accuracy is stated beside them.
#pragma once

#include <concepts>
#include <type_traits>

#include <glm/glm.hpp>

#include "rasterizer/simd.h"

namespace xh {

template <class T> using scalar_arg = std::type_identity_t<T>;

template <class T>
struct tvec2 {
  T x, y;
  XH_INLINE tvec2() : x(0.0f), y(0.0f) {}
  XH_INLINE explicit tvec2(scalar_arg<T> s) : x(s), y(s) {}
  XH_INLINE tvec2(scalar_arg<T> x_, scalar_arg<T> y_) : x(x_), y(y_) {}
  XH_INLINE explicit tvec2(const glm::vec2& u) : x(u.x), y(u.y) {}
};

template <class T>
struct tvec3 {
  T x, y, z;
  XH_INLINE tvec3() : x(0.0f), y(0.0f), z(0.0f) {}
  XH_INLINE explicit tvec3(scalar_arg<T> s) : x(s), y(s), z(s) {}
  XH_INLINE tvec3(scalar_arg<T> x_, scalar_arg<T> y_, scalar_arg<T> z_) : x(x_), y(y_), z(z_) {}
  XH_INLINE explicit tvec3(const glm::vec3& u) : x(u.x), y(u.y), z(u.z) {}
};

template <class T>
struct tvec4 {
  T x, y, z, w;
  XH_INLINE tvec4() : x(0.0f), y(0.0f), z(0.0f), w(0.0f) {}
  XH_INLINE explicit tvec4(scalar_arg<T> s) : x(s), y(s), z(s), w(s) {}
  XH_INLINE tvec4(scalar_arg<T> x_, scalar_arg<T> y_, scalar_arg<T> z_, scalar_arg<T> w_)
      : x(x_), y(y_), z(z_), w(w_) {}
  XH_INLINE tvec4(const tvec3<T>& v, scalar_arg<T> w_) : x(v.x), y(v.y), z(v.z), w(w_) {}
  XH_INLINE explicit tvec4(const glm::vec4& u) : x(u.x), y(u.y), z(u.z), w(u.w) {}
  XH_INLINE tvec3<T> xyz() const { return tvec3<T>(x, y, z); }
};

// Component-wise operators. The scalar side is not deduced, so `v * 0.5f` works for
// tvec3<vfloat> (the float is broadcast).
#define XH_VEC_OPS(V, EXPAND)                                                           \
  template <class T> XH_INLINE V<T> operator+(const V<T>& a, const V<T>& b) {          \
    return V<T>(EXPAND(a, +, b));                                                       \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator-(const V<T>& a, const V<T>& b) {          \
    return V<T>(EXPAND(a, -, b));                                                       \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator*(const V<T>& a, const V<T>& b) {          \
    return V<T>(EXPAND(a, *, b));                                                       \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator/(const V<T>& a, const V<T>& b) {          \
    return V<T>(EXPAND(a, /, b));                                                       \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator*(const V<T>& a, scalar_arg<T> s) {        \
    return a * V<T>(s);                                                                 \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator*(scalar_arg<T> s, const V<T>& a) {        \
    return V<T>(s) * a;                                                                 \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator/(const V<T>& a, scalar_arg<T> s) {        \
    return a / V<T>(s);                                                                 \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator+(const V<T>& a, scalar_arg<T> s) {        \
    return a + V<T>(s);                                                                 \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator-(const V<T>& a, scalar_arg<T> s) {        \
    return a - V<T>(s);                                                                 \
  }                                                                                     \
  template <class T> XH_INLINE V<T> operator-(const V<T>& a) { return V<T>(T(0.0f)) - a; } \
  template <class T> XH_INLINE V<T>& operator+=(V<T>& a, const V<T>& b) { return a = a + b; } \
  template <class T> XH_INLINE V<T>& operator*=(V<T>& a, const V<T>& b) { return a = a * b; }

#define XH_EXPAND2(a, op, b) a.x op b.x, a.y op b.y
#define XH_EXPAND3(a, op, b) a.x op b.x, a.y op b.y, a.z op b.z
#define XH_EXPAND4(a, op, b) a.x op b.x, a.y op b.y, a.z op b.z, a.w op b.w
XH_VEC_OPS(tvec2, XH_EXPAND2)
XH_VEC_OPS(tvec3, XH_EXPAND3)
XH_VEC_OPS(tvec4, XH_EXPAND4)
#undef XH_VEC_OPS
#undef XH_EXPAND2
#undef XH_EXPAND3
#undef XH_EXPAND4

// ---- Geometric functions (GLSL 4.50 §8.5), fixed evaluation order ----
template <class T> XH_INLINE T dot(const tvec2<T>& a, const tvec2<T>& b) {
  return a.x * b.x + a.y * b.y;
}
template <class T> XH_INLINE T dot(const tvec3<T>& a, const tvec3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T> XH_INLINE T dot(const tvec4<T>& a, const tvec4<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}
template <class T> XH_INLINE tvec3<T> cross(const tvec3<T>& a, const tvec3<T>& b) {
  return tvec3<T>(a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y);
}
template <class V> XH_INLINE auto length(const V& v) { return sqrt(dot(v, v)); }
template <class V> XH_INLINE V normalize(const V& v) {
  // 1/sqrt then multiply, not v / length: one division instead of three.
  const auto inv = decltype(v.x)(1.0f) / sqrt(dot(v, v));
  return v * inv;
}
// reflect(I, N) = I - 2 * dot(N, I) * N
template <class V> XH_INLINE V reflect(const V& i, const V& n) {
  return i - n * (decltype(i.x)(2.0f) * dot(n, i));
}

// ---- Common functions (GLSL 4.50 §8.3) ----
template <class T> XH_INLINE T clamp(T x, scalar_arg<T> lo, scalar_arg<T> hi) {
  return min(max(x, lo), hi);
}
template <class T> XH_INLINE T mix(T x, T y, scalar_arg<T> a) {
  // GLSL's definition, x * (1 - a) + y * a, not x + (y - x) * a: mix(x, y, 1) == y exactly.
  return x * (T(1.0f) - a) + y * a;
}
template <class T> XH_INLINE tvec3<T> mix(const tvec3<T>& x, const tvec3<T>& y, scalar_arg<T> a) {
  return x * (T(1.0f) - a) + y * a;
}
template <class T> XH_INLINE tvec4<T> mix(const tvec4<T>& x, const tvec4<T>& y, scalar_arg<T> a) {
  return x * (T(1.0f) - a) + y * a;
}
template <class T> XH_INLINE T step(scalar_arg<T> edge, T x) {
  return select(x < edge, T(0.0f), T(1.0f));
}
template <class T> XH_INLINE T smoothstep(scalar_arg<T> e0, scalar_arg<T> e1, T x) {
  const T t = clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (T(3.0f) - T(2.0f) * t);
}
template <class T> XH_INLINE T fract(T x) { return x - floor(x); }
template <class T> XH_INLINE T sign(T x) {
  return select(x > T(0.0f), T(1.0f), select(x < T(0.0f), T(-1.0f), T(0.0f)));
}
template <class T> XH_INLINE T inversesqrt(T x) { return T(1.0f) / sqrt(x); }

template <class T> XH_INLINE tvec3<T> max(const tvec3<T>& a, const tvec3<T>& b) {
  return tvec3<T>(max(a.x, b.x), max(a.y, b.y), max(a.z, b.z));
}
template <class T> XH_INLINE tvec3<T> min(const tvec3<T>& a, const tvec3<T>& b) {
  return tvec3<T>(min(a.x, b.x), min(a.y, b.y), min(a.z, b.z));
}
template <class T> XH_INLINE tvec3<T> clamp(const tvec3<T>& x, scalar_arg<T> lo, scalar_arg<T> hi) {
  return tvec3<T>(clamp(x.x, lo, hi), clamp(x.y, lo, hi), clamp(x.z, lo, hi));
}
template <class T> XH_INLINE tvec4<T> select(mask_t<T> m, const tvec4<T>& a, const tvec4<T>& b) {
  return tvec4<T>(select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z),
                  select(m, a.w, b.w));
}
template <class T> XH_INLINE tvec3<T> select(mask_t<T> m, const tvec3<T>& a, const tvec3<T>& b) {
  return tvec3<T>(select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z));
}

// ---- Exponential functions (GLSL 4.50 §8.2), our own for both paths ----

// exp2(x): 2^n * 2^f with n = round(x), |f| <= 1/2, 2^f by its degree-7 Taylor polynomial
// in f*ln2 (truncation error < 5e-9, so results are within 2 ulp of 2^x). Overflow gives
// +inf, underflow 0, NaN stays NaN.
template <class T> XH_INLINE T exp2(T x) {
  using I = int_t<T>;
  const mask_t<T> is_nan = x != x;
  const T xc = clamp(x, -151.0f, 129.0f);
  const T n = floor(xc + 0.5f);
  const T f = (xc - n) * 0.693147180559945f;
  // Horner, highest degree first, fixed order.
  T p = T(1.0f / 5040.0f);
  p = p * f + (1.0f / 720.0f);
  p = p * f + (1.0f / 120.0f);
  p = p * f + (1.0f / 24.0f);
  p = p * f + (1.0f / 6.0f);
  p = p * f + 0.5f;
  p = p * f + 1.0f;
  p = p * f + 1.0f;
  // 2^n in two halves so that exponents below -126 (subnormal results) and up to 128
  // stay representable: 2^n = 2^(n/2) * 2^(n - n/2).
  const I ni = to_int(n);
  const I h = ni >> 1;
  const T s1 = int_bits_to_float((h + I(127)) << 23);
  const T s2 = int_bits_to_float((ni - h + I(127)) << 23);
  return select(is_nan, x, p * s1 * s2);
}

// log2(x): exponent e and mantissa m in [sqrt(1/2), sqrt(2)), then
// log2(m) = 2/ln2 * atanh(t), t = (m-1)/(m+1), |t| < 0.1716, by its odd series to t^9
// (truncation error < 1e-9). log2(0) = -inf, log2(x<0) = NaN, log2(inf) = inf.
template <class T> XH_INLINE T log2(T x) {
  using I = int_t<T>;
  // Subnormals: scale into the normal range first.
  const mask_t<T> tiny = x < 1.17549435e-38f;
  const T xs = select(tiny, x * 8388608.0f, x);  // 2^23
  const I bits = float_bits_to_int(xs);
  I e = ((bits >> 23) & I(0xff)) - I(127);
  T m = int_bits_to_float((bits & I(0x007fffff)) | I(0x3f800000));  // [1, 2)
  const mask_t<T> big = m > 1.41421356f;
  m = select(big, m * 0.5f, m);
  e = e + select(big, I(1), I(0));
  const T ef = to_float(e) - select(tiny, T(23.0f), T(0.0f));
  const T t = (m - 1.0f) / (m + 1.0f);
  const T t2 = t * t;
  T p = T(1.0f / 9.0f);
  p = p * t2 + (1.0f / 7.0f);
  p = p * t2 + (1.0f / 5.0f);
  p = p * t2 + (1.0f / 3.0f);
  p = p * t2 + 1.0f;
  const T r = ef + p * t * 2.88539008f;  // 2/ln(2)
  const T inf = int_bits_to_float(I(0x7f800000));
  const T nan = int_bits_to_float(I(0x7fc00000));
  T out = select(x == T(0.0f), -inf, r);
  out = select(x == inf, inf, out);
  out = select(x < T(0.0f) || x != x, nan, out);
  return out;
}

template <class T> XH_INLINE T exp(T x) { return exp2(x * 1.44269504f); }
template <class T> XH_INLINE T log(T x) { return log2(x) * 0.693147181f; }

// pow(x, y) = exp2(y * log2(x)), as GLSL defines it, for any exponent (per lane or
// uniform). GLSL leaves x < 0, and x = 0 with y <= 0, undefined; here they give NaN, and
// +inf or 1 (y = 0).
template <class T> XH_INLINE T pow(T x, scalar_arg<T> y) {
  return select(y == T(0.0f), T(1.0f), exp2(y * log2(x)));
}

// pow(x, n) for an integer exponent, by repeated squaring: exact to a few ulp and much
// cheaper than exp2/log2. Chosen by the exponent's type, never by its value, so both
// paths always take the same function: only an int exponent takes it (with a plain int
// parameter a float exponent converted to it for vfloat, a standard conversion ranking
// above vfloat's constructor, while float took the overload above).
template <class T, std::same_as<int> N> XH_INLINE T pow(T x, N n) {
  const bool invert = n < 0;
  unsigned k = invert ? 0u - static_cast<unsigned>(n) : static_cast<unsigned>(n);
  T result(1.0f);
  T base = x;
  while (k > 0) {
    if (k & 1u) result = result * base;
    base = base * base;
    k >>= 1;
  }
  return invert ? T(1.0f) / result : result;
}

// ---- Matrices: uniforms (GLM, column-major as GLSL) times lane vectors ----
template <class T> XH_INLINE tvec4<T> operator*(const glm::mat4& m, const tvec4<T>& v) {
  return tvec4<T>(m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z + m[3][0] * v.w,
                  m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z + m[3][1] * v.w,
                  m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z + m[3][2] * v.w,
                  m[0][3] * v.x + m[1][3] * v.y + m[2][3] * v.z + m[3][3] * v.w);
}
template <class T> XH_INLINE tvec3<T> operator*(const glm::mat3& m, const tvec3<T>& v) {
  return tvec3<T>(m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z,
                  m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z,
                  m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z);
}

}  // namespace xh
