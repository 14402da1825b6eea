// Per-fragment operations (GL 4.5 chapter 17) and culling: every depth function, the
// depth write mask, polygon offset, blending, colour write masks, several attachments of
// every format, scissor and viewport, face culling, and discard.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// A full-viewport quad at constant depth z and colour c.
std::vector<ColorVertex> quad(float z, glm::vec4 c) {
  return {cv(-1, -1, z, 1, c.r, c.g, c.b, c.a), cv(1, -1, z, 1, c.r, c.g, c.b, c.a),
          cv(-1, 1, z, 1, c.r, c.g, c.b, c.a), cv(1, 1, z, 1, c.r, c.g, c.b, c.a)};
}

struct Target {
  Texture color, depth;
  Framebuffer fb;
  DrawState state;
  explicit Target(int w = 8, int h = 8, Format f = Format::rgba8)
      : color(f, w, h), depth(Format::depth32f, w, h) {
    color.clear(glm::vec4(0.0f));
    depth.clear_depth(0.5f);  // window depth 0.5 = NDC z 0
    fb.color[0] = &color;
    fb.depth = &depth;
    state.viewport = {0, 0, w, h};
  }
};

TEST(OutputMerge, EveryDepthFunction) {
  // Stored depth 0.5; incoming NDC z -0.5, 0, 0.5 are window depths 0.25, 0.5, 0.75.
  struct Case { CompareFunc f; bool less, equal, greater; };
  const Case cases[] = {{CompareFunc::never, 0, 0, 0},   {CompareFunc::less, 1, 0, 0},
                        {CompareFunc::equal, 0, 1, 0},   {CompareFunc::lequal, 1, 1, 0},
                        {CompareFunc::greater, 0, 0, 1}, {CompareFunc::notequal, 1, 0, 1},
                        {CompareFunc::gequal, 0, 1, 1},  {CompareFunc::always, 1, 1, 1}};
  for (const Case& c : cases) {
    const float zs[] = {-0.5f, 0.0f, 0.5f};
    const bool pass[] = {c.less, c.equal, c.greater};
    for (int i = 0; i < 3; ++i) {
      Target t;
      t.state.depth_test = true;
      t.state.depth_func = c.f;
      Renderer r(1);
      draw(r, t.state, t.fb, ColorProgram{}, quad(zs[i], glm::vec4(1)), Topology::triangle_strip);
      EXPECT_EQ(t.color.read(3, 3).r, pass[i] ? 1.0f : 0.0f)
          << "func " << int(c.f) << " z " << zs[i];
      EXPECT_FLOAT_EQ(t.depth.read_depth(3, 3), pass[i] ? 0.5f + 0.5f * zs[i] : 0.5f);
    }
  }
}

TEST(OutputMerge, DepthWriteMaskAndDisabledTestLeaveDepthAlone) {
  Target t;
  t.state.depth_test = true;
  t.state.depth_write = false;
  Renderer r(1);
  draw(r, t.state, t.fb, ColorProgram{}, quad(-0.5f, glm::vec4(1)), Topology::triangle_strip);
  EXPECT_EQ(t.color.read(0, 0).r, 1.0f);
  EXPECT_EQ(t.depth.read_depth(0, 0), 0.5f) << "glDepthMask(GL_FALSE)";
  t.state.depth_test = false;
  t.state.depth_write = true;
  draw(r, t.state, t.fb, ColorProgram{}, quad(-0.9f, glm::vec4(1)), Topology::triangle_strip);
  EXPECT_EQ(t.depth.read_depth(0, 0), 0.5f) << "GL does not write depth with the test disabled";
}

// glPolygonOffset: a coplanar second pass wins the LESS test only with a negative
// offset; the offset is m * factor + r * units (r = 2^(e - 23) for a float buffer).
TEST(OutputMerge, PolygonOffsetSeparatesCoplanarPasses) {
  for (float units : {0.0f, -1.0f, 1.0f}) {
    Target t(16, 16);
    t.depth.clear_depth(1.0f);
    t.state.depth_test = true;
    Renderer r(1);
    // A sloped triangle: z from -0.2 to 0.4 across the viewport.
    std::vector<ColorVertex> tri = {cv(-1, -1, -0.2f, 1, 1, 0, 0), cv(1, -1, 0.4f, 1, 1, 0, 0),
                                    cv(-1, 1, 0.1f, 1, 1, 0, 0)};
    draw(r, t.state, t.fb, ColorProgram{}, tri);
    for (auto& v : tri) v.color = tvec4<float>(0, 1, 0, 1);
    t.state.polygon_offset = units != 0.0f;
    t.state.offset_units = units;
    t.state.offset_factor = units;  // slope term too
    draw(r, t.state, t.fb, ColorProgram{}, tri);
    int green = 0, red = 0;
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        const glm::vec4 c = t.color.read(x, y);
        green += c.g == 1.0f;
        red += c.r == 1.0f;
      }
    if (units < 0) {
      EXPECT_GT(green, 100) << "pulled forward: the second pass wins everywhere";
      EXPECT_EQ(red, 0);
    } else {
      EXPECT_EQ(green, 0) << "without or with a positive offset LESS rejects it";
    }
  }
}

TEST(OutputMerge, BlendingEquationsAndFactors) {
  struct Case {
    BlendState b;
    glm::vec4 dst, src, want;
  };
  const glm::vec4 d(0.2f, 0.4f, 0.6f, 0.8f), s(0.6f, 0.4f, 0.2f, 0.5f);
  BlendState sub = BlendState::additive();
  sub.eq_rgb = sub.eq_alpha = BlendEquation::subtract;
  BlendState rsub = BlendState::additive();
  rsub.eq_rgb = rsub.eq_alpha = BlendEquation::reverse_subtract;
  BlendState mn = BlendState::additive();
  mn.eq_rgb = mn.eq_alpha = BlendEquation::min;
  BlendState mx = BlendState::additive();
  mx.eq_rgb = mx.eq_alpha = BlendEquation::max;
  BlendState dc{true, BlendFactor::dst_color, BlendFactor::zero, BlendFactor::one, BlendFactor::zero};
  const Case cases[] = {
      {BlendState::alpha(), d, s,
       glm::vec4(glm::vec3(s) * s.a + glm::vec3(d) * (1 - s.a), s.a + d.a * (1 - s.a))},
      {BlendState::additive(), d, s, d + s},
      {sub, d, s, s - d},
      {rsub, d, s, d - s},
      {mn, d, s, glm::min(d, s)},
      {mx, d, s, glm::max(d, s)},
      {dc, d, s, glm::vec4(glm::vec3(s) * glm::vec3(d), s.a)},
  };
  for (Format f : {Format::rgba8, Format::rgba32f}) {
    for (const Case& c : cases) {
      Target t(8, 8, f);
      t.color.clear(c.dst);
      const glm::vec4 dst = t.color.read(0, 0);  // rgba8 quantizes the clear
      t.state.blend[0] = c.b;
      Renderer r(1);
      draw(r, t.state, t.fb, ColorProgram{}, quad(0, c.src), Topology::triangle_strip);
      const glm::vec4 got = t.color.read(4, 4);
      ASSERT_EQ(dst, c.dst) << "the test's colours are exact in rgba8";
      // rgba8 clamps the result and rounds it to 1/255; rgba32f keeps it as is.
      const bool unorm = f == Format::rgba8;
      const glm::vec4 want = unorm ? glm::clamp(c.want, 0.0f, 1.0f) : c.want;
      const float tol = unorm ? 0.5f / 255 + 1e-6f : 1e-6f;
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(got[i], want[i], tol) << format_name(f) << " channel " << i;
    }
  }
}

TEST(OutputMerge, ColorWriteMasks) {
  Target t;
  t.color.clear(glm::vec4(0.25f, 0.25f, 0.25f, 0.25f));
  t.state.color_mask[0] = ColorMask{true, false, true, false};
  Renderer r(1);
  draw(r, t.state, t.fb, ColorProgram{}, quad(0, glm::vec4(1)), Topology::triangle_strip);
  const glm::vec4 c = t.color.read(1, 1);
  EXPECT_EQ(c.r, 1.0f);
  EXPECT_NEAR(c.g, 0.25f, 0.003f);
  EXPECT_EQ(c.b, 1.0f);
  EXPECT_NEAR(c.a, 0.25f, 0.003f);
}

// Several attachments of every colour format, written by one fragment stage.
struct MrtProgram {
  static constexpr int outputs = 4;
  template <class T> struct Attribs { tvec4<T> position; };
  template <class T> struct Varyings {};
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>&, tvec4<T>& gl_Position) const {
    gl_Position = in.position;
  }
  template <class T>
  void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>& gl,
                FragmentOutputs<T, 4>& out) const {
    out.color[0] = tvec4<T>(T(1.0f), T(0.5f), T(0.0f), T(1.0f));
    out.color[1] = tvec4<T>(gl.gl_FragCoord.x, gl.gl_FragCoord.y, T(-3.5f), T(1e20f));
    out.color[2] = tvec4<T>(gl.gl_FragCoord.x * 2.0f, T(0.0f), T(0.0f), T(0.0f));
    out.ucolor[3] = to_int(gl.gl_FragCoord.y) * 1000 + to_int(gl.gl_FragCoord.x);
  }
};

TEST(OutputMerge, SeveralAttachmentsOfEveryFormat) {
  constexpr int W = 13, H = 7;  // not multiples of 4: padding must stay invisible
  Texture c0(Format::rgba8, W, H), c1(Format::rgba32f, W, H), c2(Format::r32f, W, H),
      c3(Format::r32ui, W, H);
  c0.clear(glm::vec4(0));
  c1.clear(glm::vec4(0));
  c2.clear(glm::vec4(0));
  c3.clear_uint(0);
  Framebuffer fb;
  fb.color[0] = &c0;
  fb.color[1] = &c1;
  fb.color[2] = &c2;
  fb.color[3] = &c3;
  DrawState s;
  s.viewport = {0, 0, W, H};
  Renderer r(2);
  std::vector<MrtProgram::Attribs<float>> v(4);
  v[0].position = {-1, -1, 0, 1};
  v[1].position = {1, -1, 0, 1};
  v[2].position = {-1, 1, 0, 1};
  v[3].position = {1, 1, 0, 1};
  draw(r, s, fb, MrtProgram{}, v, Topology::triangle_strip);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      EXPECT_EQ(c0.read(x, y), glm::vec4(1.0f, 128 / 255.0f, 0.0f, 1.0f));
      EXPECT_EQ(c1.read(x, y), glm::vec4(x + 0.5f, y + 0.5f, -3.5f, 1e20f));
      EXPECT_EQ(c2.read(x, y).r, 2 * x + 1.0f);
      EXPECT_EQ(c3.read_uint(x, y), uint32_t(y * 1000 + x));
    }
  }
}

TEST(OutputMerge, ScissorAndViewport) {
  Target t(16, 16);
  t.state.viewport = {4, 2, 8, 8};
  t.state.scissor = {true, 0, 0, 10, 16};
  Renderer r(1);
  draw(r, t.state, t.fb, ColorProgram{}, quad(0, glm::vec4(1)), Topology::triangle_strip);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const bool in = x >= 4 && x < 10 && y >= 2 && y < 10;
      EXPECT_EQ(t.color.read(x, y).r, in ? 1.0f : 0.0f) << x << "," << y;
    }
}

TEST(OutputMerge, FaceCulling) {
  for (CullFace cull : {CullFace::none, CullFace::front, CullFace::back, CullFace::front_and_back}) {
    for (FrontFace ff : {FrontFace::ccw, FrontFace::cw}) {
      Target t;
      t.state.cull = cull;
      t.state.front_face = ff;
      Renderer r(1);
      // Left half counter-clockwise, right half clockwise.
      std::vector<ColorVertex> v = {cv(-1, -1, 0, 1, 1, 1, 1), cv(0, -1, 0, 1, 1, 1, 1), cv(-1, 1, 0, 1, 1, 1, 1),
                                    cv(0.01f, -1, 0, 1, 1, 1, 1), cv(0.01f, 1, 0, 1, 1, 1, 1), cv(1, -1, 0, 1, 1, 1, 1)};
      draw(r, t.state, t.fb, ColorProgram{}, v);
      const bool ccw_front = ff == FrontFace::ccw;
      auto drawn = [&](bool front) {
        return !(cull == CullFace::front_and_back || (cull == CullFace::front && front) ||
                 (cull == CullFace::back && !front));
      };
      EXPECT_EQ(t.color.read(1, 1).r == 1.0f, drawn(ccw_front)) << "cull " << int(cull) << " ff " << int(ff);
      EXPECT_EQ(t.color.read(5, 1).r == 1.0f, drawn(!ccw_front)) << "cull " << int(cull) << " ff " << int(ff);
    }
  }
}

// discard removes the fragment before the depth test and writes (late depth).
struct CheckerDiscard {
  static constexpr bool discards = true;
  template <class T> struct Attribs { tvec4<T> position; };
  template <class T> struct Varyings {};
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>&, tvec4<T>& gl_Position) const {
    gl_Position = in.position;
  }
  template <class T>
  void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>& gl,
                FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(T(1.0f));
    out.discard_if(fract(gl.gl_FragCoord.x * 0.5f) > T(0.4f));  // odd columns
  }
};

TEST(OutputMerge, DiscardSkipsDepthAndColour) {
  Target t;
  t.state.depth_test = true;
  Renderer r(1);
  std::vector<CheckerDiscard::Attribs<float>> v(4);
  v[0].position = {-1, -1, -0.5f, 1};
  v[1].position = {1, -1, -0.5f, 1};
  v[2].position = {-1, 1, -0.5f, 1};
  v[3].position = {1, 1, -0.5f, 1};
  draw(r, t.state, t.fb, CheckerDiscard{}, v, Topology::triangle_strip);
  for (int x = 0; x < 8; ++x) {
    EXPECT_EQ(t.color.read(x, 3).r, x % 2 ? 0.0f : 1.0f) << x;
    EXPECT_EQ(t.depth.read_depth(x, 3), x % 2 ? 0.5f : 0.25f) << x;
  }
}

TEST(OutputMerge, ClearsConvertAsGLDoes) {
  Texture c(Format::rgba8, 5, 3);
  c.clear(glm::vec4(0.5f, -1.0f, 2.0f, 1.0f / 255));
  EXPECT_EQ(c.read(4, 2), glm::vec4(128 / 255.0f, 0.0f, 1.0f, 1.0f / 255));
  Texture d(Format::depth32f, 5, 3);
  d.clear_depth(3.0f);
  EXPECT_EQ(d.read_depth(0, 0), 1.0f) << "clear depth is clamped to [0, 1]";
  Texture u(Format::r32ui, 5, 3);
  u.clear_uint(0xDEADBEEF);
  EXPECT_EQ(u.read_uint(2, 1), 0xDEADBEEFu);
  EXPECT_THROW(u.clear(glm::vec4(0)), Error);
  EXPECT_THROW(c.clear_depth(1.0f), Error);
}

}  // namespace
}  // namespace xh::test
