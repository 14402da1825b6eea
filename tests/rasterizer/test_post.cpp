// Render targets read back by a later pass, and the post stage (issue 4): a pass writes
// colour and depth, a post pass reads them exactly with texelFetch; texCoord and
// gl_FragCoord of a full-screen pass; the feedback loop is refused.
#include <gtest/gtest.h>

#include <random>

#include "rasterizer/error.h"
#include "rasterizer/sampler.h"
#include "tests/rasterizer/helpers.h"

namespace xh {
namespace {

// Copies colour and depth of the pixel it shades (texelFetch at ivec2(gl_FragCoord.xy)).
struct CopyBack {
  static constexpr int outputs = 2;
  Sampler2D color, depth;
  template <class T>
  XH_INLINE void fragment(const PostVaryings<T>&, const FragmentInputs<T, PostVaryings<T>>& gl, FragmentOutputs<T, 2>& out) const {
    const int_t<T> x = pixel_index(gl.gl_FragCoord.x), y = pixel_index(gl.gl_FragCoord.y);
    out.color[0] = texelFetch<T>(color, x, y, 0);
    out.color[1] = texelFetch<T>(depth, x, y, 0);
  }
};

// Writes its texCoord and gl_FragCoord.
struct Coords {
  static constexpr int outputs = 2;
  template <class T>
  XH_INLINE void fragment(const PostVaryings<T>& in, const FragmentInputs<T, PostVaryings<T>>& gl, FragmentOutputs<T, 2>& out) const {
    out.color[0] = tvec4<T>(in.texCoord.x, in.texCoord.y, T(0.0f), T(1.0f));
    out.color[1] = gl.gl_FragCoord;
  }
};

TEST(Post, RenderToTextureRoundTripIsExact) {
  constexpr int W = 67, H = 45;  // not multiples of the tile or block size
  Texture color(Format::rgba32f, W, H), depth(Format::depth32f, W, H);
  Renderer r(2);
  r.clear(color, glm::vec4(0.25f, 0.5f, 0.75f, 1.0f));
  r.clear_depth(depth, 1.0f);
  Framebuffer fb;
  fb.color[0] = &color;
  fb.depth = &depth;
  DrawState st;
  st.viewport = {0, 0, W, H};
  st.depth_test = true;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> d(-1.2f, 1.2f), c(0.0f, 1.0f);
  std::vector<test::ColorVertex> tris;
  for (int i = 0; i < 60; ++i) tris.push_back(test::cv(d(rng), d(rng), d(rng) * 0.8f, 1.0f, c(rng), c(rng), c(rng), c(rng)));
  test::draw(r, st, fb, test::ColorProgram{}, tris);
  // Pass 2 reads both targets and writes copies.
  const MipTexture cv = MipTexture::view(color), dv = MipTexture::view(depth);
  CopyBack prog;
  prog.color = Sampler2D{&cv, {}};
  prog.depth = Sampler2D{&dv, {}};
  Texture c2(Format::rgba32f, W, H), d2(Format::r32f, W, H);
  Framebuffer fb2;
  fb2.color[0] = &c2;
  fb2.color[1] = &d2;
  DrawState ps;
  ps.viewport = {0, 0, W, H};
  ps.textures = {&color, &depth};
  for (ShadingPath path : {ShadingPath::simd, ShadingPath::scalar}) {
    r.set_shading_path(path);
    r.post(ps, fb2, prog);
    EXPECT_EQ(r.last_draw().fragments, uint64_t(W) * H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        ASSERT_EQ(c2.read(x, y), color.read(x, y)) << x << "," << y;
        ASSERT_EQ(d2.read(x, y).r, depth.read_depth(x, y)) << x << "," << y;
      }
  }
}

// Sums a 3x3 neighbourhood of an rgba8 and an r32f texture: interior blocks take
// texelFetch's row-load path, blocks at the borders (and lanes outside the texture) the
// per-lane path; both must give what the scalar reference computes texel by texel.
struct Neighbourhood {
  static constexpr int outputs = 2;
  Sampler2D rgba, depth;
  template <class T>
  XH_INLINE void fragment(const PostVaryings<T>&, const FragmentInputs<T, PostVaryings<T>>& gl, FragmentOutputs<T, 2>& out) const {
    const int_t<T> x = pixel_index(gl.gl_FragCoord.x), y = pixel_index(gl.gl_FragCoord.y);
    tvec4<T> a(T(0.0f)), b(T(0.0f));
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i) {
        a = a + texelFetch<T>(rgba, x + i, y + j, 0) * T(float(3 * j + i + 5));
        b = b + texelFetch<T>(depth, x + i, y + j, 0) * T(float(3 * j + i + 5));
      }
    out.color[0] = a;
    out.color[1] = b;
  }
};

TEST(Post, NeighbourhoodFetchesAgreeOnEveryPathAndAtTheBorders) {
  constexpr int W = 70, H = 37;  // edge blocks partly outside the texture
  Texture src(Format::rgba8, W, H), dep(Format::depth32f, W, H);
  std::mt19937 rng(9);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      src.texels<uint32_t>()[y * src.pitch() + x] = uint32_t(rng());
      dep.texels<float>()[y * dep.pitch() + x] = float(rng() % 1000) / 999.0f;
    }
  const MipTexture sv = MipTexture::view(src), dv = MipTexture::view(dep);
  Neighbourhood prog;
  prog.rgba = Sampler2D{&sv, {}};
  prog.depth = Sampler2D{&dv, {}};
  Texture o1(Format::rgba32f, W, H), o2(Format::rgba32f, W, H);
  Framebuffer fb;
  fb.color[0] = &o1;
  fb.color[1] = &o2;
  DrawState ps;
  ps.viewport = {0, 0, W, H};
  ps.textures = {&src, &dep};
  Renderer r(2);
  for (ShadingPath path : {ShadingPath::simd, ShadingPath::scalar}) {
    r.set_shading_path(path);
    r.post(ps, fb, prog);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        glm::vec4 a(0.0f), b(0.0f);
        for (int j = -1; j <= 1; ++j)
          for (int i = -1; i <= 1; ++i) {
            a = a + texel_fetch(sv, x + i, y + j, 0) * float(3 * j + i + 5);
            b = b + texel_fetch(dv, x + i, y + j, 0) * float(3 * j + i + 5);
          }
        ASSERT_EQ(o1.read(x, y), a) << x << "," << y;
        ASSERT_EQ(o2.read(x, y), b) << x << "," << y;
      }
  }
}

TEST(Post, TexCoordAndFragCoordCoverTheViewport) {
  constexpr int W = 50, H = 30;
  Texture tc(Format::rgba32f, W, H), fc(Format::rgba32f, W, H);
  Framebuffer fb;
  fb.color[0] = &tc;
  fb.color[1] = &fc;
  DrawState ps;
  ps.viewport = {0, 0, W, H};
  Renderer r(2);
  r.post(ps, fb, Coords{});
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      EXPECT_NEAR(tc.read(x, y).x, (x + 0.5f) / W, 1e-6f);
      EXPECT_NEAR(tc.read(x, y).y, (y + 0.5f) / H, 1e-6f);
      EXPECT_EQ(fc.read(x, y).x, x + 0.5f);
      EXPECT_EQ(fc.read(x, y).y, y + 0.5f);
    }
}

TEST(Post, FeedbackLoopIsRefused) {
  Texture t(Format::rgba32f, 8, 8), other(Format::rgba32f, 8, 8);
  t.clear(glm::vec4(0.5f));
  Framebuffer fb;
  fb.color[0] = &t;
  fb.color[1] = &other;
  DrawState ps;
  ps.viewport = {0, 0, 8, 8};
  ps.textures[3] = &t;
  Renderer r(1);
  try {
    r.post(ps, fb, Coords{});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("texture unit 3 is also colour attachment 0"), std::string::npos) << e.what();
  }
  EXPECT_EQ(t.read(3, 3), glm::vec4(0.5f));  // nothing was drawn
  // Depth attachment too.
  Texture dep(Format::depth32f, 8, 8);
  fb.depth = &dep;
  ps.textures[3] = &dep;
  EXPECT_THROW(r.post(ps, fb, Coords{}), Error);
}

}  // namespace
}  // namespace xh
