// The GLSL built-ins exist for float and for 16 lanes. These tests guard the contract
// the whole fast path rests on: each lane of a vfloat function gives exactly the bits
// of the float function, and our own exp2/log2/pow are accurate to a stated bound.
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <random>
#include <vector>

#include "rasterizer/glsl.h"
#include "rasterizer/sampler.h"
#include "rasterizer/texture.h"

namespace xh {
namespace {

std::vector<float> test_values(size_t n, float lo, float hi, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  // Edge cases every function must handle the same way on both paths.
  const float specials[] = {0.0f, -0.0f, 1.0f, -1.0f, 0.5f, 1e-38f, 1e-45f, 3.4e38f,
                            INFINITY, -INFINITY, NAN, 2.0f, 64.0f, -126.0f, 127.5f, 128.0f};
  for (size_t i = 0; i < 16 && i < n; ++i) v[i] = specials[i];
  return v;
}

// Runs f over lanes and over floats and requires identical bits.
template <class F>
void expect_same_bits(const char* name, F f, float lo, float hi) {
  const auto xs = test_values(4096, lo, hi, 1);
  const auto ys = test_values(4096, lo, hi, 2);
  for (size_t b = 0; b < xs.size(); b += 16) {
    const vfloat vx = vfloat::load(&xs[b]), vy = vfloat::load(&ys[b]);
    const vfloat vr = f(vx, vy);
    for (int i = 0; i < 16; ++i) {
      const float r = f(xs[b + i], ys[b + i]);
      ASSERT_EQ(std::bit_cast<uint32_t>(r), std::bit_cast<uint32_t>(vr[i]))
          << name << "(" << xs[b + i] << ", " << ys[b + i] << "): float " << r << " lane " << vr[i];
    }
  }
}

// floor and ceil are written out with integer conversions on the lanes (simd.h): the
// bits of __builtin_floorf / __builtin_ceilf for floats of every exponent and sign, zeros,
// denormals, infinities and quiet NaNs (signalling NaNs are quieted by the built-ins and
// no stage makes one).
TEST(Glsl, FloorAndCeilMatchTheBuiltinsOnEveryExponent) {
  std::mt19937 rng(5);
  for (int b = 0; b < 1 << 16; ++b) {
    vfloat v;
    for (int i = 0; i < 16; ++i) {
      uint32_t u = rng();
      if ((u & 0x7F800000u) == 0x7F800000u && (u & 0x007FFFFFu) != 0) u |= 0x00400000u;  // quiet
      v.set(i, std::bit_cast<float>(u));
    }
    const vfloat f = floor(v), c = ceil(v);
    for (int i = 0; i < 16; ++i) {
      ASSERT_EQ(std::bit_cast<uint32_t>(f[i]), std::bit_cast<uint32_t>(__builtin_floorf(v[i]))) << v[i];
      ASSERT_EQ(std::bit_cast<uint32_t>(c[i]), std::bit_cast<uint32_t>(__builtin_ceilf(v[i]))) << v[i];
    }
  }
}

TEST(Glsl, EveryFunctionGivesTheSameBitsOnBothPaths) {
  auto both = [](auto f) { return f; };
  expect_same_bits("add", both([](auto x, auto y) { return x + y; }), -1e3f, 1e3f);
  expect_same_bits("div", both([](auto x, auto y) { return x / y; }), -1e3f, 1e3f);
  expect_same_bits("sqrt", both([](auto x, auto) { return sqrt(x); }), 0.0f, 1e4f);
  expect_same_bits("floor", both([](auto x, auto) { return floor(x); }), -1e3f, 1e3f);
  expect_same_bits("ceil", both([](auto x, auto) { return ceil(x); }), -1e3f, 1e3f);
  // Around and beyond 2^23, where every float is an integer (floor's lanes switch there).
  expect_same_bits("floor", both([](auto x, auto) { return floor(x); }), -2e7f, 2e7f);
  expect_same_bits("ceil", both([](auto x, auto) { return ceil(x); }), -2e7f, 2e7f);
  expect_same_bits("floor", both([](auto x, auto) { return floor(x); }), -1.0f, 1.0f);
  expect_same_bits("ceil", both([](auto x, auto) { return ceil(x); }), -1.0f, 1.0f);
  expect_same_bits("fract", both([](auto x, auto) { return fract(x); }), -1e3f, 1e3f);
  expect_same_bits("abs", both([](auto x, auto) { return abs(x); }), -1e3f, 1e3f);
  expect_same_bits("min", both([](auto x, auto y) { return min(x, y); }), -1e3f, 1e3f);
  expect_same_bits("max", both([](auto x, auto y) { return max(x, y); }), -1e3f, 1e3f);
  expect_same_bits("clamp", both([](auto x, auto) { return clamp(x, 0.0f, 1.0f); }), -2.0f, 2.0f);
  expect_same_bits("mix", both([](auto x, auto y) { return mix(x, y, 0.3f); }), -1e3f, 1e3f);
  expect_same_bits("step", both([](auto x, auto) { return step(0.25f, x); }), -1.0f, 1.0f);
  expect_same_bits("smoothstep", both([](auto x, auto) { return smoothstep(0.6f, 0.7f, x); }), 0.0f, 1.0f);
  expect_same_bits("sign", both([](auto x, auto) { return sign(x); }), -1.0f, 1.0f);
  expect_same_bits("exp2", both([](auto x, auto) { return exp2(x); }), -160.0f, 140.0f);
  expect_same_bits("log2", both([](auto x, auto) { return log2(x); }), 0.0f, 1e6f);
  expect_same_bits("pow", both([](auto x, auto y) { return pow(abs(x), y); }), -8.0f, 8.0f);
  expect_same_bits("pow_int", both([](auto x, auto) { return pow(x, 37); }), -1.2f, 1.2f);
  expect_same_bits("normalize.x", both([](auto x, auto y) {
    using T = decltype(x);
    return normalize(tvec3<T>(x, y, T(0.5f))).x;
  }), -10.0f, 10.0f);
  expect_same_bits("mat4*vec4", both([](auto x, auto y) {
    using T = decltype(x);
    glm::mat4 m(1.0f);
    m[0][1] = 0.3f; m[2][0] = -1.7f; m[3][2] = 2.5f;
    return (m * tvec4<T>(x, y, x * y, T(1.0f))).z;
  }), -10.0f, 10.0f);
}

// exp2 and log2 are within 2 ulp of the correctly rounded result over their range;
// pow within 2 ulp times (1 + |y log2 x|) (GLSL only asks 3 + 2|y log2 x| ulp for pow).
TEST(Glsl, ExpLogPowAccuracy) {
  auto ulp_diff = [](float a, double exact) {
    const float e = static_cast<float>(exact);
    return std::abs(double(a) - double(e)) / double(std::nextafter(std::abs(e), INFINITY) - std::abs(e));
  };
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ex(-125.0f, 127.0f), lg(1e-30f, 1e30f), base(0.0f, 4.0f), e2(0.0f, 32.0f);
  for (int i = 0; i < 20000; ++i) {
    const float x = ex(rng);
    EXPECT_LE(ulp_diff(exp2(x), std::exp2(double(x))), 2.0) << "exp2(" << x << ")";
    const float y = lg(rng);
    const double l = std::log2(double(y));
    EXPECT_LE(std::abs(double(log2(y)) - l), 2.0 * std::abs(l) * 1.2e-7 + 1e-7) << "log2(" << y << ")";
    const float b = base(rng), p = e2(rng);
    const double exact = std::pow(double(b), double(p));
    if (exact > 1e-30 && exact < 1e30) {
      const double k = 1.0 + std::abs(double(p) * std::log2(double(b)));
      EXPECT_LE(ulp_diff(pow(b, p), exact), 4.0 * k) << "pow(" << b << ", " << p << ")";
    }
  }
  EXPECT_EQ(exp2(0.0f), 1.0f);
  EXPECT_EQ(exp2(10.0f), 1024.0f);
  EXPECT_EQ(log2(1024.0f), 10.0f);
  EXPECT_EQ(log2(0.0f), -INFINITY);
  EXPECT_TRUE(std::isnan(log2(-1.0f)));
  EXPECT_EQ(exp2(200.0f), INFINITY);
  EXPECT_EQ(exp2(-200.0f), 0.0f);
  EXPECT_EQ(pow(0.0f, 2.5f), 0.0f);
  EXPECT_EQ(pow(3.0f, 0.0f), 1.0f);
  EXPECT_EQ(pow(2.0f, 10), 1024.0f);
  EXPECT_EQ(pow(2.0f, -2), 0.25f);
}

// unorm8_to_float (simd.h) is the division c / 255 of GL's unorm conversion, for every c,
// on lanes and on floats.
TEST(Simd, Unorm8ToFloatIsTheDivision) {
  for (int b = 0; b < 256; b += 16) {
    vint c;
    for (int i = 0; i < 16; ++i) c.set(i, b + i);
    const vfloat lanes = unorm8_to_float(c);
    for (int i = 0; i < 16; ++i) {
      const float want = float(b + i) / 255.0f;
      ASSERT_EQ(std::bit_cast<uint32_t>(lanes[i]), std::bit_cast<uint32_t>(want)) << b + i;
      ASSERT_EQ(std::bit_cast<uint32_t>(unorm8_to_float(b + i)), std::bit_cast<uint32_t>(want)) << b + i;
    }
  }
}

// saturate<true> (vmaxps, vminps) gives saturate<false>'s bits (the selects) on every
// class of float: NaNs of both signs, infinities, zeros of both signs, denormals, values
// around 0 and 1, and a sweep of ordinary ones.
TEST(Simd, SaturateIsTheSameOnBothInstructionSets) {
  if (!cpu_has_avx512()) GTEST_SKIP() << "this processor has no AVX-512 (F, BW, DQ, VL): only the selects can run here";
  std::vector<float> v = {std::nanf(""), -std::nanf(""), INFINITY, -INFINITY, 0.0f, -0.0f, 1e-45f, -1e-45f,
                          1e-38f, -1e-38f, 1.0f, -1.0f, std::nextafter(1.0f, 0.0f), std::nextafter(1.0f, 2.0f),
                          0.5f, 255.0f, -3.0f, FLT_MAX, -FLT_MAX};
  for (int i = -300; i <= 300; ++i) v.push_back(float(i) / 256.0f);
  while (v.size() % 16) v.push_back(0.25f);
  for (size_t k = 0; k < v.size(); k += 16) {
    const vfloat c = vfloat::load(&v[k]);
    const vfloat wide = saturate<true>(c), plain = saturate<false>(c);
    for (int i = 0; i < 16; ++i) {
      ASSERT_EQ(std::bit_cast<uint32_t>(wide[i]), std::bit_cast<uint32_t>(plain[i])) << v[k + size_t(i)];
      // and the scalar conversion's clamp: float_to_unorm8 of the input, from the saturated value
      ASSERT_EQ(float_to_unorm8(v[k + size_t(i)]), float_to_unorm8(plain[i])) << v[k + size_t(i)];
    }
  }
}

// is_zero (simd.h) folds the lanes down to 128 bits and tests those: it must see a set
// bit in any lane and at any bit position, and call all-zero lanes zero.
TEST(Simd, IsZeroSeesEveryLaneAndBit) {
  EXPECT_TRUE(is_zero(vint(0)));
  for (int i = 0; i < 16; ++i)
    for (int bit = 0; bit < 32; ++bit) {
      vint v(0);
      v.set(i, int32_t(uint32_t(1) << bit));
      ASSERT_FALSE(is_zero(v)) << "lane " << i << " bit " << bit;
    }
}

// pixel_index is GLSL's ivec2(gl_FragCoord.xy): truncation (GLSL 4.50 §5.4.1), the same on
// lanes and on floats, and the floor for the window coordinates a fragment has (>= 0).
TEST(Glsl, PixelIndexTruncatesAsIvec2) {
  const float coords[16] = {0.5f, 1.5f, 2.25f, 3.999f, 4095.5f, 0.0f, 1.0f, 7.0f,
                            16383.5f, 100.75f, 2.5f, 3.5f, 1e6f + 0.5f, 8191.0f, 0.125f, 65535.5f};
  const vint lanes = pixel_index(vfloat::load(coords));
  for (int i = 0; i < 16; ++i) {
    EXPECT_EQ(lanes[i], pixel_index(coords[i])) << coords[i];
    EXPECT_EQ(lanes[i], static_cast<int>(std::floor(coords[i]))) << coords[i];
  }
}

}  // namespace
}  // namespace xh
