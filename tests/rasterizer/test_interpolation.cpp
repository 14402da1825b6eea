// Attribute interpolation against analytic values (dEQP interpolation.*, flatshading.*):
// perspective-correct (smooth), noperspective and flat (last vertex provokes), and the
// fragment built-ins gl_FragCoord, gl_FrontFacing, gl_PrimitiveID and dFdx/dFdy.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// One varying vec4 with the qualifier Q; writes it, gl_FragCoord and the derivatives of
// the varying to three RGBA32F outputs.
template <Interp Q>
struct InterpProgram {
  static constexpr int outputs = 3;
  static constexpr bool uses_derivatives = true;
  static constexpr Interp interpolation(int) { return Q; }
  template <class T> struct Attribs { tvec4<T> position; tvec4<T> value; };
  template <class T> struct Varyings { tvec4<T> value; };
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    out.value = in.value;
    gl_Position = in.position;
  }
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl,
                FragmentOutputs<T, 3>& out) const {
    out.color[0] = in.value;
    out.color[1] = gl.gl_FragCoord;
    out.color[2] = tvec4<T>(gl.dFdx.value.x, gl.dFdy.value.x, select(gl.gl_FrontFacing, T(1.0f), T(0.0f)),
                            to_float(gl.gl_PrimitiveID));
  }
};

struct Targets {
  Texture value, coord, deriv, depth;
  Framebuffer fb;
  DrawState state;
  Targets(int w, int h)
      : value(Format::rgba32f, w, h), coord(Format::rgba32f, w, h), deriv(Format::rgba32f, w, h),
        depth(Format::depth32f, w, h) {
    for (Texture* t : {&value, &coord, &deriv}) t->clear(glm::vec4(-7.0f));
    depth.clear_depth(1.0f);
    fb.color[0] = &value;
    fb.color[1] = &coord;
    fb.color[2] = &deriv;
    fb.depth = &depth;
    state.viewport = {0, 0, w, h};
    state.depth_test = true;
    state.depth_func = CompareFunc::always;
  }
};

struct ClipVertex { double x, y, z, w; double value; };

// Window position of a clip-space vertex. Coverage uses positions snapped to 1/256
// pixel, but interpolation uses the exact triangle (setup.h), and so does this test.
void window(const ClipVertex& v, int w, int h, double& X, double& Y) {
  X = (v.x / v.w + 1.0) * (w * 0.5);
  Y = (v.y / v.w + 1.0) * (h * 0.5);
}

// Screen-space barycentrics of (px, py) in the window triangle.
void barycentrics(const ClipVertex (&t)[3], int w, int h, double px, double py, double (&l)[3]) {
  double X[3], Y[3];
  for (int k = 0; k < 3; ++k) window(t[k], w, h, X[k], Y[k]);
  const double d = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
  l[1] = ((px - X[0]) * (Y[2] - Y[0]) - (py - Y[0]) * (X[2] - X[0])) / d;
  l[2] = ((py - Y[0]) * (X[1] - X[0]) - (px - X[0]) * (Y[1] - Y[0])) / d;
  l[0] = 1.0 - l[1] - l[2];
}

template <Interp Q>
void check_interpolation(uint32_t seed) {
  using P = InterpProgram<Q>;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-0.9, 0.9), wd(0.2, 5.0), val(0.0, 1.0);
  constexpr int W = 96, H = 80;
  int checked = 0;
  for (int rep = 0; rep < 20; ++rep) {
    ClipVertex t[3];
    std::vector<typename P::template Attribs<float>> v(3);
    for (int k = 0; k < 3; ++k) {
      t[k] = {pos(rng), pos(rng), pos(rng) * 0.5, wd(rng), val(rng)};
      t[k].x *= t[k].w;
      t[k].y *= t[k].w;
      t[k].z *= t[k].w;
      v[k].position = tvec4<float>(float(t[k].x), float(t[k].y), float(t[k].z), float(t[k].w));
      v[k].value = tvec4<float>(float(t[k].value), 0.0f, 0.0f, 1.0f);
      // Use the float values the pipeline sees.
      t[k] = {double(v[k].position.x), double(v[k].position.y), double(v[k].position.z),
              double(v[k].position.w), double(v[k].value.x)};
    }
    // The stated bounds hold for reasonably shaped triangles (quality, 1 for equilateral,
    // at least 0.1; area at least 100 pixels): slivers amplify float plane rounding.
    double X[3], Y[3], sq = 0;
    for (int k = 0; k < 3; ++k) window(t[k], W, H, X[k], Y[k]);
    for (int k = 0; k < 3; ++k) sq += std::pow(X[k] - X[(k + 1) % 3], 2) + std::pow(Y[k] - Y[(k + 1) % 3], 2);
    const double area = 0.5 * std::abs((X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]));
    if (area < 100 || 4 * std::sqrt(3.0) * area / sq < 0.1) {
      --rep;
      continue;
    }
    Targets tg(W, H);
    Renderer r(2);
    draw(r, tg.state, tg.fb, P{}, v);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const glm::vec4 got = tg.value.read(x, y);
        if (got.x == -7.0f) continue;  // not covered
        double l[3];
        barycentrics(t, W, H, x + 0.5, y + 0.5, l);
        double want;
        if (Q == Interp::smooth) {
          const double s = l[0] / t[0].w + l[1] / t[1].w + l[2] / t[2].w;
          want = (l[0] * t[0].value / t[0].w + l[1] * t[1].value / t[1].w +
                  l[2] * t[2].value / t[2].w) / s;
        } else if (Q == Interp::noperspective) {
          want = l[0] * t[0].value + l[1] * t[1].value + l[2] * t[2].value;
        } else {
          want = t[2].value;  // the last vertex provokes
        }
        // Stated bound: 1e-5 absolute for values in [0, 1] (float setup planes).
        ASSERT_NEAR(got.x, want, 1e-5) << "pixel " << x << "," << y << " triangle " << rep;
        // gl_FragCoord: pixel centres at .5, z the window depth, w = 1/w_clip.
        const glm::vec4 fc = tg.coord.read(x, y);
        EXPECT_EQ(fc.x, x + 0.5f);
        EXPECT_EQ(fc.y, y + 0.5f);
        const double inv_w = l[0] / t[0].w + l[1] / t[1].w + l[2] / t[2].w;
        EXPECT_NEAR(fc.w, inv_w, 1e-5 * inv_w);
        const double zw = 0.5 + 0.5 * (l[0] * t[0].z / t[0].w + l[1] * t[1].z / t[1].w +
                                       l[2] * t[2].z / t[2].w);
        EXPECT_NEAR(fc.z, zw, 1e-5);
        EXPECT_EQ(tg.depth.read_depth(x, y), fc.z) << "depth written is gl_FragCoord.z";
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 2000) << "too few covered pixels to be a test";
}

TEST(Interpolation, SmoothIsPerspectiveCorrect) { check_interpolation<Interp::smooth>(1); }
TEST(Interpolation, NoperspectiveIsLinearInWindowSpace) { check_interpolation<Interp::noperspective>(2); }
TEST(Interpolation, FlatTakesTheLastVertex) { check_interpolation<Interp::flat>(3); }

// Flat shading of a strip and a fan: each triangle shows its own provoking vertex, the
// last one (GL 4.5 Table 13.2: i+2 for strips and fans).
TEST(Interpolation, FlatProvokingVertexOfStripsAndFans) {
  using P = InterpProgram<Interp::flat>;
  for (Topology mode : {Topology::triangle_strip, Topology::triangle_fan}) {
    Targets tg(64, 16);
    Renderer r(1);
    std::vector<P::Attribs<float>> v;
    for (int i = 0; i < 6; ++i) {
      P::Attribs<float> a;
      const float x = mode == Topology::triangle_strip ? -1.0f + 0.5f * (i / 2) : 0.0f;
      a.position = mode == Topology::triangle_strip
                       ? tvec4<float>(x, i % 2 ? 1.0f : -1.0f, 0.0f, 1.0f)
                       : (i == 0 ? tvec4<float>(-1.0f, -1.0f, 0.0f, 1.0f)
                                 : tvec4<float>(-1.0f + 0.5f * i, 1.0f - 0.3f * i, 0.0f, 1.0f));
      a.value = tvec4<float>(float(i), 0.0f, 0.0f, 1.0f);
      v.push_back(a);
    }
    draw(r, tg.state, tg.fb, P{}, v, mode);
    int seen = 0;
    for (int y = 0; y < 16; ++y) {
      for (int x = 0; x < 64; ++x) {
        const glm::vec4 d = tg.deriv.read(x, y);
        if (d.x == -7.0f) continue;
        const int prim = static_cast<int>(d.w);
        EXPECT_EQ(tg.value.read(x, y).x, float(prim + 2)) << "primitive " << prim;
        ++seen;
      }
    }
    EXPECT_GT(seen, 100);
  }
}

// dFdx / dFdy of a noperspective varying equal to the window x (resp. y) are exactly 1
// and 0 (resp. 0 and 1): fine derivatives from the 2x2 quad, helpers included.
TEST(Interpolation, DerivativesComeFromTheQuad) {
  using P = InterpProgram<Interp::noperspective>;
  constexpr int W = 40, H = 24;
  Targets tg(W, H);
  Renderer r(1);
  // A big triangle covering the viewport; value.x = window x, so d/dx = 1, d/dy = 0.
  auto vert = [&](float wx, float wy) {
    P::Attribs<float> a;
    a.position = tvec4<float>(ndc_x(wx, W), ndc_y(wy, H), 0.0f, 1.0f);
    a.value = tvec4<float>(wx, 0.0f, 0.0f, 1.0f);
    return a;
  };
  draw(r, tg.state, tg.fb, P{}, {vert(-3, -3), vert(3 * W, -3), vert(-3, 3 * H)});
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      EXPECT_NEAR(tg.deriv.read(x, y).x, 1.0f, 2e-5) << x << "," << y;
      EXPECT_NEAR(tg.deriv.read(x, y).y, 0.0f, 2e-5) << x << "," << y;
    }
  }
}

// gl_FrontFacing: counter-clockwise is front under glFrontFace(GL_CCW), the reverse
// under GL_CW.
TEST(Interpolation, FrontFacingFollowsWindingAndFrontFace) {
  using P = InterpProgram<Interp::smooth>;
  for (FrontFace ff : {FrontFace::ccw, FrontFace::cw}) {
    for (bool ccw : {true, false}) {
      Targets tg(8, 8);
      tg.state.front_face = ff;
      Renderer r(1);
      std::vector<P::Attribs<float>> v(3);
      v[0].position = tvec4<float>(-1, -1, 0, 1);
      v[1].position = ccw ? tvec4<float>(1, -1, 0, 1) : tvec4<float>(-1, 1, 0, 1);
      v[2].position = ccw ? tvec4<float>(-1, 1, 0, 1) : tvec4<float>(1, -1, 0, 1);
      draw(r, tg.state, tg.fb, P{}, v);
      const bool front = ccw == (ff == FrontFace::ccw);
      EXPECT_EQ(tg.deriv.read(1, 1).z, front ? 1.0f : 0.0f);
    }
  }
}

}  // namespace
}  // namespace xh::test
