// A program's optional prepare() (program.h): its uniform expressions, evaluated once per
// draw on the draw's own copy of the program, after the uniforms are set.
#include <gtest/gtest.h>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// Writes half its tint, which prepare() derives from the uniform `tint`, and counts the
// calls of prepare().
struct HalfTint : ColorProgram {
  glm::vec4 tint{0.25f, 0.5f, 0.75f, 1.0f};  // uniform
  glm::vec4 half{0.0f};                      // prepare()
  int* prepares = nullptr;
  void prepare() {
    half = tint * 0.5f;
    if (prepares) ++*prepares;
  }
  template <class T>
  void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>&, FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(T(half.x), T(half.y), T(half.z), T(half.w));
  }
};

TEST(ProgramPrepare, EachDrawPreparesItsOwnCopyAfterTheUniformsAreSet) {
  const int w = 70, h = 9;  // two tiles across: both read the prepared copy
  Texture color(Format::rgba32f, w, h);
  Framebuffer fb;
  fb.color[0] = &color;
  DrawState s;
  s.viewport = {0, 0, w, h};
  const std::vector<ColorVertex> quad = {cv(-1, -1, 0, 1, 0, 0, 0), cv(1, -1, 0, 1, 0, 0, 0),
                                         cv(-1, 1, 0, 1, 0, 0, 0), cv(1, 1, 0, 1, 0, 0, 0)};
  for (ShadingPath path : {ShadingPath::simd, ShadingPath::scalar}) {
    Renderer r(2);
    r.set_shading_path(path);
    HalfTint p;
    int calls = 0;
    p.prepares = &calls;
    color.clear(glm::vec4(9.0f));
    draw(r, s, fb, p, quad, Topology::triangle_strip);
    EXPECT_EQ(calls, 1) << "once per draw";
    EXPECT_EQ(p.half, glm::vec4(0.0f)) << "on the draw's copy: the caller's program is unchanged";
    for (int x : {0, 40, w - 1}) EXPECT_EQ(color.read(x, 4), glm::vec4(0.125f, 0.25f, 0.375f, 0.5f)) << "x " << x;
    // A uniform set between draws reaches the next one's prepared value.
    p.tint = glm::vec4(1.0f, 0.0f, 2.0f, 4.0f);
    draw(r, s, fb, p, quad, Topology::triangle_strip);
    EXPECT_EQ(calls, 2);
    for (int x : {0, 40, w - 1}) EXPECT_EQ(color.read(x, 4), glm::vec4(0.5f, 0.0f, 1.0f, 2.0f)) << "x " << x;
  }
}

// A post program's prepare() runs too, once per pass, on the pass's own copy.
struct HalfTintPost {
  glm::vec4 tint{0.25f, 0.5f, 0.75f, 1.0f};
  glm::vec4 half{0.0f};
  void prepare() { half = tint * 0.5f; }
  template <class T>
  void fragment(const PostVaryings<T>&, const FragmentInputs<T, PostVaryings<T>>&, FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(T(half.x), T(half.y), T(half.z), T(half.w));
  }
};

TEST(ProgramPrepare, PostPassesPrepareTheirProgram) {
  const int w = 70, h = 9;
  Texture color(Format::rgba32f, w, h);
  color.clear(glm::vec4(9.0f));
  Framebuffer fb;
  fb.color[0] = &color;
  DrawState s;
  s.viewport = {0, 0, w, h};
  Renderer r(2);
  HalfTintPost p;
  r.post(s, fb, p);
  EXPECT_EQ(p.half, glm::vec4(0.0f)) << "the caller's program is unchanged";
  for (int x : {0, 40, w - 1}) EXPECT_EQ(color.read(x, 4), glm::vec4(0.125f, 0.25f, 0.375f, 0.5f)) << "x " << x;
}

}  // namespace
}  // namespace xh::test
