// Texture sampling against analytic expectations (issue 4): bilinear weights, wrap modes at
// the borders, sRGB round trips, the mip level chosen for a known screen-space scale (a
// checkerboard minified 2:1 samples level 1), trilinear blending, LOD bias and clamps,
// incomplete textures, texelFetch and textureSize.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>
#include <vector>

#include "rasterizer/error.h"
#include "rasterizer/sampler.h"
#include "tests/rasterizer/helpers.h"

namespace xh {
namespace {

Texture r32f_row(std::initializer_list<float> v) {
  Texture t(Format::r32f, static_cast<int>(v.size()), 1);
  int i = 0;
  for (float x : v) t.texels<float>()[i++] = x;
  return t;
}

float sample_r(const Sampler2D& s, float u, float v = 0.5f, float lod = 0.0f) { return sample_lod(s, u, v, lod).r; }

// The lane tests' random numbers: an LCG, and floats uniform in [lo, hi) from its top bits.
struct Lcg {
  uint32_t seed;
  uint32_t next() { return seed = seed * 1664525u + 1013904223u; }
  float uniform(float lo, float hi) { return lo + (hi - lo) * float(next() >> 8) / float(1 << 24); }
  // An RGBA8 texture of random texels (one draw per texel, rows bottom up).
  Texture rgba8(int w, int h) {
    Texture t(Format::rgba8, w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) t.texels<uint32_t>()[size_t(y) * t.pitch() + x] = next();
    return t;
  }
};

// Channel k (0..3: r, g, b, a) of a sample.
float channel(const tvec4<float>& c, int k) { return k == 0 ? c.x : k == 1 ? c.y : k == 2 ? c.z : c.w; }

TEST(Sampler, BilinearWeightsBetweenKnownTexels) {
  const MipTexture tex(r32f_row({0.0f, 1.0f, 4.0f, 10.0f}), false);
  Sampler2D s{&tex, {}};
  s.state.wrap_s = Wrap::clamp_to_edge;
  // Texel centres give the texels exactly; between them the weights are the distances.
  EXPECT_EQ(sample_r(s, 0.125f), 0.0f);
  EXPECT_EQ(sample_r(s, 0.375f), 1.0f);
  EXPECT_EQ(sample_r(s, 0.5f), 2.5f);             // halfway between 1 and 4
  EXPECT_FLOAT_EQ(sample_r(s, 0.6875f), 5.5f);   // 3/4 of the way from 1 to 4... then 4 -> 10 at 1/4
  EXPECT_FLOAT_EQ(sample_r(s, 0.25f + 0.0625f), 0.75f);
  s.state.mag_filter = Filter::nearest;
  EXPECT_EQ(sample_r(s, 0.49f), 1.0f);
  EXPECT_EQ(sample_r(s, 0.51f), 4.0f);
}

TEST(Sampler, WrapModesAtTheBorders) {
  const MipTexture tex(r32f_row({0.0f, 1.0f, 2.0f, 3.0f}), false);
  Sampler2D s{&tex, {}};
  s.state.mag_filter = Filter::nearest;
  s.state.wrap_s = Wrap::repeat;
  EXPECT_EQ(sample_r(s, -0.1f), 3.0f);
  EXPECT_EQ(sample_r(s, 1.1f), 0.0f);
  EXPECT_EQ(sample_r(s, 2.6f), 2.0f);
  s.state.wrap_s = Wrap::clamp_to_edge;
  EXPECT_EQ(sample_r(s, -0.1f), 0.0f);
  EXPECT_EQ(sample_r(s, 1.1f), 3.0f);
  s.state.wrap_s = Wrap::mirrored_repeat;
  EXPECT_EQ(sample_r(s, -0.1f), 0.0f);   // texel -1 mirrors to 0
  EXPECT_EQ(sample_r(s, -0.3f), 1.0f);   // texel -2 mirrors to 1
  EXPECT_EQ(sample_r(s, 1.1f), 3.0f);    // texel 4 mirrors to 3
  EXPECT_EQ(sample_r(s, 1.3f), 2.0f);
  // Bilinear at the very edge u = 0: repeat blends the last and first texels, clamp
  // holds the first, mirror blends the first with its own mirror image.
  s.state.mag_filter = Filter::linear;
  s.state.wrap_s = Wrap::repeat;
  EXPECT_EQ(sample_r(s, 0.0f), 1.5f);
  s.state.wrap_s = Wrap::clamp_to_edge;
  EXPECT_EQ(sample_r(s, 0.0f), 0.0f);
  s.state.wrap_s = Wrap::mirrored_repeat;
  EXPECT_EQ(sample_r(s, 0.0f), 0.0f);
}

TEST(Sampler, SrgbRoundTripAndDecodeOnSample) {
  for (int c = 0; c < 256; ++c) {
    const float lin = srgb_to_linear(float(c) / 255.0f);
    EXPECT_EQ(float_to_unorm8(linear_to_srgb(lin)), static_cast<uint32_t>(c)) << c;
  }
  EXPECT_EQ(srgb_to_linear(0.0f), 0.0f);
  EXPECT_EQ(srgb_to_linear(1.0f), 1.0f);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.21404f, 1e-5f);
  // A texel stored as sRGB 188 samples as its linear value.
  Texture t(Format::srgb8_alpha8, 1, 1);
  t.texels<uint32_t>()[0] = 188u | 188u << 8 | 188u << 16 | 255u << 24;
  const MipTexture tex(t, false);
  const Sampler2D s{&tex, {}};
  EXPECT_FLOAT_EQ(sample_lod(s, 0.5f, 0.5f, 0.0f).r, srgb_to_linear(188.0f / 255.0f));
  EXPECT_EQ(sample_lod(s, 0.5f, 0.5f, 0.0f).a, 1.0f);
  // Writes to an sRGB target are encoded: linear 0.5 is stored as 188 (0.7354 * 255).
  Texture target(Format::srgb8_alpha8, 8, 8);
  target.clear(glm::vec4(0.5f, 0.0f, 1.0f, 0.5f));
  EXPECT_EQ(target.texels<uint32_t>()[0], 188u | 0u << 8 | 255u << 16 | 128u << 24);
  test::CountTarget ct(8, 8);
  Framebuffer fb;
  fb.color[0] = &target;
  Renderer r(1);
  target.clear(glm::vec4(0.0f));
  r.draw_arrays(ct.state, fb, test::ColorProgram{},
                std::span<const test::ColorVertex>(std::vector<test::ColorVertex>{
                    test::cv(-1, -1, 0, 1, 0.5f, 0.5f, 0.5f), test::cv(3, -1, 0, 1, 0.5f, 0.5f, 0.5f),
                    test::cv(-1, 3, 0, 1, 0.5f, 0.5f, 0.5f)}),
                Topology::triangles, 0, 3);
  EXPECT_EQ(target.texels<uint32_t>()[0] & 255u, 188u);
}

// A 64x64 checkerboard of 2x2-texel squares: level 1 is a 1-texel checkerboard of the
// same two values, level 2 is uniform grey.
Texture checker64() {
  Texture t(Format::r32f, 64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) t.texels<float>()[y * t.pitch() + x] = ((x / 2 + y / 2) % 2) ? 1.0f : 0.0f;
  return t;
}

TEST(Sampler, MipChainOfAnyShape) {
  const MipTexture c(checker64());
  ASSERT_EQ(c.levels(), 7);
  for (int l = 0; l < 7; ++l) EXPECT_EQ(c.level(l).width(), 64 >> l);
  EXPECT_EQ(c.level(1).read(0, 0).r, 0.0f);
  EXPECT_EQ(c.level(1).read(1, 0).r, 1.0f);
  EXPECT_EQ(c.level(2).read(3, 5).r, 0.5f);
  // Non-power-of-two: floor halving down to 1x1 (GL 4.5 §8.14.3); a constant stays constant.
  Texture odd(Format::rgba8, 5, 3);
  odd.clear(glm::vec4(0.2f, 0.4f, 0.6f, 1.0f));
  const MipTexture m(odd);
  ASSERT_EQ(m.levels(), 3);
  EXPECT_EQ(m.level(1).width(), 2);
  EXPECT_EQ(m.level(1).height(), 1);
  EXPECT_EQ(m.level(2).width(), 1);
  for (int l = 0; l < 3; ++l) EXPECT_EQ(m.level(l).texels<uint32_t>()[0], odd.texels<uint32_t>()[0]) << l;
  EXPECT_THROW(MipTexture(Texture(Format::r32ui, 4, 4)), Error);
}

TEST(Sampler, LevelOfDetailFromDerivatives) {
  const MipTexture c(checker64());
  Sampler2D s{&c, {}};
  s.state.min_filter = Filter::nearest;
  s.state.mip_filter = MipFilter::nearest;
  // 2:1 minification: uv moves 2 texels per pixel -> rho = 2, lambda = 1 -> level 1.
  const float d = 2.0f / 64.0f;
  EXPECT_EQ(compute_lod(s, d, 0.0f, 0.0f, d), 1.0f);
  for (int x = 0; x < 32; ++x) {
    const float u = (x + 0.5f) / 32.0f;
    EXPECT_EQ(sample_lod(s, u, 0.3f, compute_lod(s, d, 0.0f, 0.0f, d)).r, c.level(1).read(x, 9).r) << x;
  }
  // 1:1 and magnification use the base level; 4:1 gives level 2.
  EXPECT_EQ(compute_lod(s, 1.0f / 64, 0, 0, 1.0f / 64), 0.0f);
  EXPECT_EQ(compute_lod(s, 4.0f / 64, 0, 0, 4.0f / 64), 2.0f);
  // Bias and clamps.
  s.state.lod_bias = 1.0f;
  EXPECT_EQ(compute_lod(s, d, 0, 0, d), 2.0f);
  s.state.lod_bias = 0.0f;
  s.state.max_lod = 0.5f;
  EXPECT_EQ(compute_lod(s, d, 0, 0, d), 0.5f);
  s.state.max_lod = 1000.0f;
  s.state.min_lod = 3.0f;
  EXPECT_EQ(compute_lod(s, d, 0, 0, d), 3.0f);
}

TEST(Sampler, TrilinearBlendsTheTwoLevels) {
  const MipTexture c(checker64());
  Sampler2D s{&c, {}};
  s.state.min_filter = Filter::nearest;
  s.state.mip_filter = MipFilter::linear;
  // lambda 1.5: halfway between level 1 (0 or 1) and level 2 (0.5).
  for (int x = 0; x < 32; ++x) {
    const float u = (x + 0.5f) / 32.0f;
    const float l1 = c.level(1).read(x, 9).r, l2 = c.level(2).read(x / 2, 4).r;
    EXPECT_FLOAT_EQ(sample_lod(s, u, 0.3f, 1.5f).r, 0.5f * l1 + 0.5f * l2) << x;
  }
  // Past the last level it stays there.
  EXPECT_EQ(sample_lod(s, 0.3f, 0.3f, 40.0f).r, c.level(6).read(0, 0).r);
}

TEST(Sampler, IncompleteFetchAndSize) {
  const Sampler2D none{};
  EXPECT_EQ(sample_lod(none, 0.5f, 0.5f, 0.0f), glm::vec4(0, 0, 0, 1));
  EXPECT_EQ(textureSize(none, 0), glm::ivec2(0));
  const MipTexture c(checker64());
  const Sampler2D s{&c, {}};
  EXPECT_EQ(textureSize(s, 0), glm::ivec2(64, 64));
  EXPECT_EQ(textureSize(s, 3), glm::ivec2(8, 8));
  EXPECT_EQ(textureSize(s, 7), glm::ivec2(0));
  EXPECT_EQ(texel_fetch(c, 2, 0, 0).r, 1.0f);
  EXPECT_EQ(texel_fetch(c, 1, 0, 1).r, 1.0f);
  EXPECT_EQ(texel_fetch(c, 64, 0, 0), glm::vec4(0, 0, 0, 1));
  EXPECT_EQ(texel_fetch(c, 0, 0, 9), glm::vec4(0, 0, 0, 1));
  // NaN or infinite coordinates sample something finite, never out of bounds.
  EXPECT_TRUE(std::isfinite(sample_lod(s, NAN, INFINITY, 0.0f).r));
}

// End to end in the fragment stage: a 32x32-pixel quad textured with the 64x64 checker
// (2 texels per pixel) samples level 1 through the quad derivatives of its uv varying,
// on both shading paths with identical bytes.
struct Textured {
  static constexpr bool uses_derivatives = true;
  const Sampler2D* tex = nullptr;
  template <class T> struct Attribs {
    tvec4<T> position;
    tvec2<T> uv;
  };
  template <class T> struct Varyings { tvec2<T> uv; };
  template <class T> void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    out.uv = in.uv;
    gl_Position = in.position;
  }
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 1>& out) const {
    out.color[0] = texture(*tex, in.uv, gl.dFdx.uv, gl.dFdy.uv);
  }
};

TEST(Sampler, FragmentStageChoosesLevelOneAtTwoToOne) {
  const MipTexture c(checker64());
  Sampler2D s{&c, {}};
  s.state.min_filter = Filter::nearest;
  s.state.mip_filter = MipFilter::nearest;
  Textured prog;
  prog.tex = &s;
  using V = Textured::Attribs<float>;
  auto vtx = [](float x, float y, float u, float v) {
    V a;
    a.position = tvec4<float>(x, y, 0.0f, 1.0f);
    a.uv = tvec2<float>(u, v);
    return a;
  };
  const std::vector<V> quad = {vtx(-1, -1, 0, 0), vtx(1, -1, 1, 0), vtx(1, 1, 1, 1),
                               vtx(-1, -1, 0, 0), vtx(1, 1, 1, 1), vtx(-1, 1, 0, 1)};
  uint64_t hashes[2];
  for (int path = 0; path < 2; ++path) {
    Texture out(Format::rgba32f, 32, 32);
    Framebuffer fb;
    fb.color[0] = &out;
    DrawState st;
    st.viewport = {0, 0, 32, 32};
    Renderer r(2);
    r.set_shading_path(path ? ShadingPath::scalar : ShadingPath::simd);
    r.draw_arrays(st, fb, prog, std::span<const V>(quad), Topology::triangles, 0, quad.size());
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) ASSERT_EQ(out.read(x, y).r, c.level(1).read(x, y).r) << x << "," << y;
    hashes[path] = test::hash(out);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
}

// The 16-lane sampler (sampler.h, sampler_detail) gives every lane the bits of the float
// reference, for every sampler it takes and for the ones it leaves to the reference:
// random coordinates (also far outside [0, 1], NaN and infinite) and derivatives (also
// zero, so magnification, and huge), with bias and level clamps.
TEST(Sampler, LanesMatchTheReference) {
  Lcg rng{12345};
  std::vector<std::pair<int, int>> sizes = {{64, 64}, {256, 32}, {1, 8}, {48, 40}};  // the last: not a power of two
  for (auto [tw, th] : sizes) {
    const MipTexture tex(rng.rgba8(tw, th), true);
    for (int variant = 0; variant < 12; ++variant) {
      Sampler2D sm{&tex, {}};
      sm.state.wrap_s = variant % 3 == 0 ? Wrap::repeat : variant % 3 == 1 ? Wrap::clamp_to_edge : Wrap::mirrored_repeat;
      sm.state.wrap_t = variant % 2 ? Wrap::repeat : Wrap::clamp_to_edge;
      sm.state.mip_filter = variant % 4 == 0 ? MipFilter::none : variant % 4 == 3 ? MipFilter::nearest : MipFilter::linear;
      if (variant >= 6) {
        sm.state.lod_bias = rng.uniform(-2.0f, 2.0f);
        sm.state.min_lod = rng.uniform(-1.0f, 1.0f);
        sm.state.max_lod = rng.uniform(1.0f, 5.0f);
      }
      for (int round = 0; round < 64; ++round) {
        tvec2<vfloat> uv, dx, dy;
        vfloat lod;
        for (int i = 0; i < kLanes; ++i) {
          const float scale = round % 4 == 0 ? 1e3f : 2.0f;
          uv.x.set(i, rng.uniform(-scale, scale));
          uv.y.set(i, rng.uniform(-scale, scale));
          const float k = std::ldexp(1.0f, int(rng.next() % 14) - 12);  // derivatives 2^-12 .. 2^1
          dx.x.set(i, rng.uniform(-k, k));
          dx.y.set(i, rng.uniform(-k, k));
          dy.x.set(i, round % 7 == 0 ? 0.0f : rng.uniform(-k, k));
          dy.y.set(i, round % 7 == 0 ? 0.0f : rng.uniform(-k, k));
          lod.set(i, rng.uniform(-3.0f, 12.0f));
        }
        if (round == 5) {
          uv.x.set(0, std::nanf(""));
          uv.y.set(1, INFINITY);
          dx.x.set(2, std::nanf(""));
          dx.x.set(3, 1e30f);
        }
        const tvec4<vfloat> g = textureGrad(sm, uv, dx, dy), l = textureLod(sm, uv, lod);
        for (int i = 0; i < kLanes; ++i) {
          const tvec2<float> u1(uv.x[i], uv.y[i]), dx1(dx.x[i], dx.y[i]), dy1(dy.x[i], dy.y[i]);
          const tvec4<float> gr = textureGrad(sm, u1, dx1, dy1), lr = textureLod(sm, u1, lod[i]);
          const float want[8] = {gr.x, gr.y, gr.z, gr.w, lr.x, lr.y, lr.z, lr.w};
          const float got[8] = {g.x[i], g.y[i], g.z[i], g.w[i], l.x[i], l.y[i], l.z[i], l.w[i]};
          for (int c = 0; c < 8; ++c) {
            ASSERT_EQ(std::bit_cast<uint32_t>(got[c]), std::bit_cast<uint32_t>(want[c]))
                << tw << "x" << th << " variant " << variant << " round " << round << " lane " << i << " value " << c;
          }
        }
      }
    }
  }
}

// Blocks as a fragment stage samples them: the 16 lanes a 4x4 block of pixels whose
// texture coordinate is an affine function of the pixel (so each block's footprints are
// close together, and the sampler reads them from one window of texels where they fit),
// at scales from magnified to several levels down, rotated and stretched, anywhere on the
// texture and across its edges (repeat and clamp-to-edge). Every lane has the float
// reference's bits, alone and through texture_channels (channels chosen per lane of two
// samplers that share footprints, or not: a texture of another size).
TEST(Sampler, CoherentBlocksMatchTheReference) {
  Lcg rng{777};
  const MipTexture a(rng.rgba8(64, 64), true), b(rng.rgba8(64, 64), true), other(rng.rgba8(128, 32), true);
  int fitted = 0, blocks = 0;
  for (int variant = 0; variant < 4; ++variant) {
    SamplerState st;
    st.mip_filter = variant < 2 ? MipFilter::linear : MipFilter::none;
    st.wrap_s = variant % 2 ? Wrap::clamp_to_edge : Wrap::repeat;
    st.wrap_t = Wrap::repeat;
    const Sampler2D sa{&a, st}, sb{&b, st}, so{&other, st};
    ASSERT_TRUE(sampler_detail::same_footprints(sa, sb));
    ASSERT_FALSE(sampler_detail::same_footprints(sa, so));
    for (int round = 0; round < 400; ++round) {
      // Texels per pixel 1/8 .. 16 (log-uniform), a rotation and a stretch.
      const float scale = std::exp2(rng.uniform(-3.0f, 4.0f)) / 64.0f, angle = rng.uniform(0.0f, 6.2831853f);
      const float stretch = round % 3 == 0 ? rng.uniform(1.0f, 3.0f) : 1.0f;
      const tvec2<float> du(scale * std::cos(angle), scale * std::sin(angle));
      const tvec2<float> dv(-scale * stretch * std::sin(angle), scale * stretch * std::cos(angle));
      const tvec2<float> origin(rng.uniform(-2.0f, 2.0f), rng.uniform(-2.0f, 2.0f));
      tvec2<vfloat> uv, dx(vfloat(du.x), vfloat(du.y)), dy(vfloat(dv.x), vfloat(dv.y));
      for (int i = 0; i < kLanes; ++i) {
        const float px = float(i & 3), py = float(i >> 2);
        uv.x.set(i, origin.x + px * du.x + py * dv.x);
        uv.y.set(i, origin.y + px * du.y + py * dv.y);
      }
      // How often the window applies (a block on one level whose footprints span at most 8
      // texels a side): the case this test is for must be common.
      const sampler_detail::Footprint f =
          sampler_detail::footprint(a, st, uv.x, uv.y, vint(std::max(0, int(std::floor(std::log2(scale * 64.0f))))));
      int lo_x = 1 << 30, hi_x = -1, lo_y = 1 << 30, hi_y = -1;
      for (int i = 0; i < kLanes; ++i) {
        lo_x = std::min({lo_x, f.x0[i], f.x1[i]});
        hi_x = std::max({hi_x, f.x0[i], f.x1[i]});
        lo_y = std::min({lo_y, f.y0[i], f.y1[i]});
        hi_y = std::max({hi_y, f.y0[i], f.y1[i]});
      }
      fitted += hi_x - lo_x < 8 && hi_y - lo_y < 8;
      ++blocks;
      const tvec4<vfloat> one = texture(sa, uv, dx, dy);
      // Three channels chosen per lane, any of a's or b's (or the other-sized texture's).
      vint which[3];
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < kLanes; ++i) which[j].set(i, int32_t(rng.next() >> 29));
      vfloat p[3], q[3];
      texture_channels(sa, sb, uv, dx, dy, which, p);
      texture_channels(sa, so, uv, dx, dy, which, q);
      for (int i = 0; i < kLanes; ++i) {
        const tvec2<float> u1(uv.x[i], uv.y[i]);
        const tvec4<float> ra = texture(sa, u1, du, dv), rb = texture(sb, u1, du, dv), ro = texture(so, u1, du, dv);
        for (int c = 0; c < 4; ++c) {
          ASSERT_EQ(std::bit_cast<uint32_t>(channel({one.x[i], one.y[i], one.z[i], one.w[i]}, c)),
                    std::bit_cast<uint32_t>(channel(ra, c)))
              << "variant " << variant << " round " << round << " lane " << i << " channel " << c;
        }
        for (int j = 0; j < 3; ++j) {
          const int w = which[j][i];
          const float want_p = channel(w >> 2 ? rb : ra, w & 3), want_q = channel(w >> 2 ? ro : ra, w & 3);
          ASSERT_EQ(std::bit_cast<uint32_t>(p[j][i]), std::bit_cast<uint32_t>(want_p))
              << "variant " << variant << " round " << round << " lane " << i << " choice " << w << " (same footprints)";
          ASSERT_EQ(std::bit_cast<uint32_t>(q[j][i]), std::bit_cast<uint32_t>(want_q))
              << "variant " << variant << " round " << round << " lane " << i << " choice " << w << " (other size)";
        }
      }
    }
  }
  EXPECT_GT(fitted, blocks / 3) << "too few blocks fit one window of texels to test that path";
  EXPECT_LT(fitted, blocks) << "no block too wide for a window: the other path went untested";
}

}  // namespace
}  // namespace xh

namespace xh {
namespace {

// A w x h texture of format f with pseudo-random texels (an LCG from seed, advanced once
// per texel): the post-pass formats' inputs for the fetch tests below.
Texture random_texels(Format f, int w, int h, uint32_t& seed) {
  Texture t(f, w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      seed = seed * 1664525u + 1013904223u;
      const size_t at = size_t(y) * t.pitch() + x;
      if (f == Format::rgba8) t.texels<uint32_t>()[at] = seed;
      else if (f == Format::rgba32f)
        for (int c = 0; c < 4; ++c) t.texels<float>()[at * 4 + c] = float(seed >> (c * 4) & 0xFFFF) / 997.0f;
      else t.texels<float>()[at] = float(seed >> 8) / float(1 << 24);
    }
  return t;
}

// random_texels as a sampled level: the texture, its view, a sampler of it, and the LCG
// that made it, for the tests to draw lane positions from.
struct RandomLevel {
  uint32_t seed;
  Texture t;
  MipTexture view;
  Sampler2D s;
  RandomLevel(Format f, int w, int h, uint32_t seed0)
      : seed(seed0), t(random_texels(f, w, h, seed)), view(MipTexture::view(t)), s{&view, {}} {}
  uint32_t next() { return seed = seed * 1664525u + 1013904223u; }
};

// texelFetch3x3 against nine clamped texelFetch calls, each lane through the float
// reference, bit for bit: blocks inside the level (the fast path), blocks on every border,
// scattered lanes, for each format a post pass reads.
TEST(Sampler, Neighbourhood3x3MatchesNineClampedFetches) {
  const int w = 23, h = 17;
  for (Format f : {Format::rgba8, Format::r32f, Format::rgba32f, Format::depth32f}) {
    uint32_t seed = 99;
    const Texture t = random_texels(f, w, h, seed);
    const MipTexture view = MipTexture::view(t);
    const Sampler2D s{&view, {}};
    auto check = [&](const vint& x, const vint& y) {
      tvec4<vfloat> n[9];
      texelFetch3x3(s, x, y, 0, n);
      for (int i = 0; i < 16; ++i) {
        tvec4<float> r[9];
        texelFetch3x3<float>(s, x[i], y[i], 0, r);
        for (int k = 0; k < 9; ++k) {
          const glm::vec4 e = texel_fetch(view, std::clamp(x[i] + k % 3 - 1, 0, w - 1), std::clamp(y[i] + k / 3 - 1, 0, h - 1), 0);
          for (int c = 0; c < 4; ++c) {
            const float got = c == 0 ? n[k].x[i] : c == 1 ? n[k].y[i] : c == 2 ? n[k].z[i] : n[k].w[i];
            const float ref = c == 0 ? r[k].x : c == 1 ? r[k].y : c == 2 ? r[k].z : r[k].w;
            ASSERT_EQ(std::bit_cast<uint32_t>(got), std::bit_cast<uint32_t>(e[c])) << int(f) << " lane " << i << " k " << k;
            ASSERT_EQ(std::bit_cast<uint32_t>(ref), std::bit_cast<uint32_t>(e[c]));
          }
        }
      }
    };
    for (int by = -4; by <= h; by += 1)
      for (int bx = -4; bx <= w; bx += 1) {
        vint x, y;
        for (int i = 0; i < 16; ++i) x.set(i, bx + (i & 3)), y.set(i, by + (i >> 2));
        check(x, y);
      }
    vint x, y;  // scattered
    for (int i = 0; i < 16; ++i) x.set(i, (i * 7) % w), y.set(i, (i * 5) % h);
    check(x, y);
  }
}

// texelFetch where the 16 lanes are not one block but lie in a 4x4 window (pixelation's
// upscale: the window path), and where they do not (lane 0 not the window's corner, lanes
// outside the level): every lane the reference's bits, for each format a post pass reads.
// 16 lanes read at (x, y) against texel_fetch lane by lane, bit for bit; `what` names the
// case in a failure.
void expect_lanes_like_the_reference(const tvec4<vfloat>& got, const MipTexture& view, const vint& x, const vint& y,
                                     const std::string& what) {
  for (int i = 0; i < 16; ++i) {
    const glm::vec4 e = texel_fetch(view, x[i], y[i], 0);
    const float g[4] = {got.x[i], got.y[i], got.z[i], got.w[i]};
    for (int c = 0; c < 4; ++c) {
      ASSERT_EQ(std::bit_cast<uint32_t>(g[c]), std::bit_cast<uint32_t>(e[c]))
          << what << " lane " << i << " at " << x[i] << "," << y[i];
    }
  }
}
// texelFetch's 16 lanes at (x, y) so.
void expect_lanes_fetch_like_the_reference(const RandomLevel& level, const vint& x, const vint& y, int format,
                                           int round) {
  expect_lanes_like_the_reference(texelFetch<vfloat>(level.s, x, y, 0), level.view, x, y,
                                  std::to_string(format) + " round " + std::to_string(round));
}

TEST(Sampler, WindowFetchMatchesTheReference) {
  const int w = 13, h = 9;
  for (Format f : {Format::rgba8, Format::r32f, Format::rgba32f, Format::depth32f}) {
    RandomLevel level(f, w, h, 7);
    for (int round = 0; round < 400; ++round) {
      const int x0 = int(level.next() >> 8) % (w + 4) - 2, y0 = int(level.next() >> 8) % (h + 4) - 2;
      vint x, y;
      for (int i = 0; i < 16; ++i) {
        // Lane 0 at the corner in most rounds (the window path), anywhere in the rest.
        const bool corner = i == 0 && round % 4 != 0;
        x.set(i, x0 + (corner ? 0 : int(level.next() >> 8) % 4));
        y.set(i, y0 + (corner ? 0 : int(level.next() >> 8) % 4));
      }
      expect_lanes_fetch_like_the_reference(level, x, y, int(f), round);
      if (HasFatalFailure()) return;
    }
  }
}

// Lanes scattered over the level (pixelation's block means read texels 9 apart): RGBA8
// lanes all inside are read in line, the rest out of line; both must give texel_fetch's
// bits. Every third round puts one lane just outside an edge, for the out-of-line path.
TEST(Sampler, ScatteredFetchMatchesTheReference) {
  const int w = 37, h = 29;
  for (Format f : {Format::rgba8, Format::r32f}) {
    RandomLevel level(f, w, h, 11);
    for (int round = 0; round < 300; ++round) {
      vint x, y;
      for (int i = 0; i < 16; ++i) {
        x.set(i, int(level.next() >> 8) % w);
        y.set(i, int(level.next() >> 8) % h);
      }
      if (round % 3 == 0) {
        const int i = int(level.next() >> 8) % 16, side = int(level.next() >> 8) % 4;
        if (side == 0) x.set(i, -1);
        if (side == 1) x.set(i, w);
        if (side == 2) y.set(i, -1);
        if (side == 3) y.set(i, h);
      }
      expect_lanes_fetch_like_the_reference(level, x, y, int(f), round);
      if (HasFatalFailure()) return;
    }
  }
}

// texelCells (pixelation's block means): the grids of n x n cells that lie inside an RGBA8
// level are read a row of cells at a time, the rest (cells across an edge, n > 10, other
// formats, lanes that are not a grid) through texelFetch; every texel (i, j) of every
// lane's cell must have texel_fetch's bits, read with permutes and with lane loads. The
// level is 100 x 88 (no padding texels or rows), so grids at the right edge read into the
// next row, and those at the top up to the end of the storage, which the fast case must
// not pass.
TEST(Sampler, CellFetchMatchesTheReference) {
  const int w = 100, h = 88;
  for (Format f : {Format::rgba8, Format::r32f}) {
    RandomLevel level(f, w, h, 5);
    int fast = 0;
    for (int round = 0; round < 240; ++round) {
      const int n = 1 + round % 12;
      // Most grids inside, some against the right or top edge (the last texel column or
      // row of the cells at the edge), some across it.
      int x0 = int(level.next() >> 8) % std::max(1, w - 4 * n + 1), y0 = int(level.next() >> 8) % std::max(1, h - 4 * n + 1);
      if (round % 5 == 1) x0 = w - 4 * n;
      if (round % 5 == 2) y0 = h - 4 * n;
      if (round % 5 == 3) x0 = w - 4 * n + 1 + int(level.next() >> 8) % n;
      vint x, y;
      for (int i = 0; i < 16; ++i) {
        x.set(i, x0 + n * (i & 3));
        y.set(i, y0 + n * (i >> 2));
      }
      if (round % 7 == 6) x.set(5, lane(x, 5) + 1);  // not a grid
      const TexelCells<vfloat> cells = texelCells<vfloat>(level.s, x, y, n, 0);
      fast += cells.base != nullptr;
      // Both ways of reading a fast case's rows: permutes (AVX-512) and lane loads.
      TexelCells<vfloat> loads = cells;
      loads.permute = false;
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const std::string what = std::to_string(int(f)) + " round " + std::to_string(round) + " n " +
                                   std::to_string(n) + " texel " + std::to_string(i) + "," + std::to_string(j);
          expect_lanes_like_the_reference(cells.fetch(i, j), level.view, x + vint(i), y + vint(j), what + " (permutes)");
          expect_lanes_like_the_reference(loads.fetch(i, j), level.view, x + vint(i), y + vint(j), what + " (loads)");
          if (HasFatalFailure()) return;
        }
      }
    }
    // The fast case ran for RGBA8 (grids inside, n <= 10) and never for the other format.
    if (f == Format::rgba8) EXPECT_GT(fast, 60);
    else EXPECT_EQ(fast, 0);
  }
}

// A block's footprints start from a guess of its level of detail (sampler_detail::Lod),
// and are taken again where the guess picked other levels than lambda's: lambda just
// above an integer, where the guess (within about 0.004) can fall below it. The guess is
// exact where rho is a power of two, so a LOD bias of 0.25 puts the integers of lambda
// where it is not. Blocks at lambda k + eps for small eps of both signs, at every level,
// have the float reference's bits (texture and texture_channels), and some of them did
// miss the guess.
TEST(Sampler, MissedLevelGuessesMatchTheReference) {
  Lcg rng{4242};
  const MipTexture a(rng.rgba8(64, 64), true), b(rng.rgba8(64, 64), true);
  SamplerState st;
  st.mip_filter = MipFilter::linear;
  st.lod_bias = 0.25f;
  const Sampler2D sa{&a, st}, sb{&b, st};
  int misses = 0, blocks = 0;
  for (int k = 0; k <= 5; ++k) {
    for (const float eps : {-3e-3f, -1e-4f, 0.0f, 1e-5f, 1e-4f, 1e-3f, 3e-3f}) {
      for (int round = 0; round < 8; ++round) {
        // Axis-aligned, so rho is the scale itself: lambda = log2(rho) + 0.25 = k + eps.
        const float scale = std::exp2(float(k) - 0.25f + eps) / 64.0f;
        const tvec2<float> du(scale, 0.0f), dv(0.0f, scale);
        const tvec2<float> origin(rng.uniform(0.0f, 1.0f), rng.uniform(0.0f, 1.0f));
        tvec2<vfloat> uv, dx(vfloat(du.x), vfloat(du.y)), dy(vfloat(dv.x), vfloat(dv.y));
        for (int i = 0; i < kLanes; ++i) {
          uv.x.set(i, origin.x + float(i & 3) * scale);
          uv.y.set(i, origin.y + float(i >> 2) * scale);
        }
        const sampler_detail::Lod lod = sampler_detail::lod(sa, dx.x, dx.y, dy.x, dy.y);
        misses += std::floor(lod.guess[0]) != std::floor(lod.lambda[0]);
        ++blocks;
        vint which[2];
        for (int j = 0; j < 2; ++j)
          for (int i = 0; i < kLanes; ++i) which[j].set(i, int32_t(rng.next() >> 29));
        vfloat p[2];
        texture_channels(sa, sb, uv, dx, dy, which, p);
        const tvec4<vfloat> one = texture(sa, uv, dx, dy);
        for (int i = 0; i < kLanes; ++i) {
          const tvec2<float> u1(uv.x[i], uv.y[i]);
          const tvec4<float> ra = texture(sa, u1, du, dv), rb = texture(sb, u1, du, dv);
          ASSERT_EQ(std::bit_cast<uint32_t>(one.x[i]), std::bit_cast<uint32_t>(ra.x)) << "level " << k << " eps " << eps;
          ASSERT_EQ(std::bit_cast<uint32_t>(one.w[i]), std::bit_cast<uint32_t>(ra.w)) << "level " << k << " eps " << eps;
          for (int j = 0; j < 2; ++j) {
            const int w = which[j][i];
            ASSERT_EQ(std::bit_cast<uint32_t>(p[j][i]), std::bit_cast<uint32_t>(channel(w >> 2 ? rb : ra, w & 3)))
                << "level " << k << " eps " << eps << " lane " << i << " choice " << w;
          }
        }
      }
    }
  }
  EXPECT_GT(misses, 0) << "no block missed its level guess: the path that takes the footprints again went untested";
  EXPECT_LT(misses, blocks / 2) << "the guess missed most blocks";
}

}  // namespace
}  // namespace xh
