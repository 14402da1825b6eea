// Lines and points in the spirit of dEQP's rasterization tests (../shared/CONFORMANCE_NOTES.md):
// every fragment within the diamond-exit reference set, per-line fragment counts, constant
// width for wide lines, point squares; plus values interpolated along lines and near-plane
// clipping.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

constexpr int W = 64, H = 64;

// Reference diamond-exit rule (GL 4.5 §14.5.1) in doubles, pixel by pixel: 1 produced,
// 0 not, -1 too close to a tie to say (an endpoint on a diamond's edge).
int reference_pixel(double ax, double ay, double bx, double by, int i, int j) {
  const double xc = i + 0.5, yc = j + 0.5, dx = bx - ax, dy = by - ay;
  double lo = -1e300, hi = 1e300;
  bool tie = false;
  for (int s1 = -1; s1 <= 1; s1 += 2) {
    for (int s2 = -1; s2 <= 1; s2 += 2) {
      const double c = s1 * (ax - xc) + s2 * (ay - yc), e = s1 * dx + s2 * dy;
      if (e == 0.0) {
        if (std::abs(c - 0.5) < 1e-9) tie = true;
        if (c >= 0.5) return tie ? -1 : 0;
      } else if (e > 0) {
        hi = std::min(hi, (0.5 - c) / e);
      } else {
        lo = std::max(lo, (0.5 - c) / e);
      }
    }
  }
  constexpr double eps = 1e-9;
  if (std::abs(hi - lo) < eps || std::abs(hi) < eps || std::abs(hi - 1.0) < eps) tie = true;
  const bool in = lo < hi && hi > 0.0 && hi <= 1.0;
  return tie ? -1 : in ? 1 : 0;
}

// Window position on a 1/256 grid -> NDC for a W x H viewport (exact after snapping).
float nx(double x) { return ndc_x(x, W); }
float ny(double y) { return ndc_y(y, H); }

// A W x H RGBA32F target cleared to -1, for ColorProgram's values: red >= 0 where a
// fragment was written.
struct ValueTarget {
  Texture color{Format::rgba32f, W, H};
  Framebuffer fb;
  DrawState state;
  ValueTarget() {
    color.clear(glm::vec4(-1.0f));
    fb.color[0] = &color;
    state.viewport = {0, 0, W, H};
  }
  // Calls f(i, j, red) for each written pixel; returns how many there are.
  template <class F> int each_written(F f) const {
    int n = 0;
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        const float c = color.read(i, j).r;
        if (c < 0.0f) continue;
        ++n;
        f(i, j, c);
      }
    return n;
  }
};

TEST(Lines, DiamondExitMatchesTheReferenceSet) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(2 * 256, (W - 2) * 256);
  Renderer r(2);
  int lines = 0, definite = 0;
  for (int n = 0; n < 400; ++n) {
    const double ax = coord(rng) / 256.0, ay = coord(rng) / 256.0;
    // Short and long lines, every direction.
    const double len = n % 3 == 0 ? 3.0 : 40.0;
    const double bx = std::clamp(std::round((ax + (coord(rng) / 256.0 - W / 2.0) * len / W) * 256) / 256, 1.0, W - 1.0);
    const double by = std::clamp(std::round((ay + (coord(rng) / 256.0 - H / 2.0) * len / H) * 256) / 256, 1.0, H - 1.0);
    if (ax == bx && ay == by) continue;
    CountTarget t(W, H);
    draw(r, t.state, t.fb, CountProgram{}, {pv(nx(ax), ny(ay)), pv(nx(bx), ny(by))}, Topology::lines);
    ++lines;
    int produced = 0, expected = 0;
    for (int j = 0; j < H; ++j) {
      for (int i = 0; i < W; ++i) {
        const float c = t.at(i, j);
        ASSERT_LE(c, 1.0f) << "pixel drawn twice by one line";
        const int ref = reference_pixel(ax, ay, bx, by, i, j);
        produced += c > 0.0f;
        expected += ref == 1;
        if (ref < 0) continue;
        ++definite;
        ASSERT_EQ(c > 0.0f, ref == 1) << "line (" << ax << "," << ay << ")-(" << bx << "," << by << ") pixel "
                                      << i << "," << j;
      }
    }
    // dEQP: the count differs from the diamond-exit count by at most 1 (here: ties only).
    EXPECT_LE(std::abs(produced - expected), 1);
    // And a width-1 line has about one fragment per pixel of its major axis.
    const double major = std::max(std::abs(bx - ax), std::abs(by - ay));
    EXPECT_LT(std::abs(produced - major), 2.0) << ax << "," << ay << " " << bx << "," << by;
  }
  EXPECT_GT(lines, 390);
  EXPECT_GT(definite, lines * W * H - 100);
}

// A line exactly on a pixel boundary touches only the corners of the diamonds on either
// side; GL's perturbation of the endpoints by (-e, -e^2) (§14.5.1) puts it just left of a
// vertical boundary and just below a horizontal one, so it draws the column (row) before
// the boundary, one fragment per pixel of its length, at every width.
TEST(Lines, LinesOnPixelBoundariesFollowGlsPerturbation) {
  Renderer r(2);
  for (int width : {1, 2, 3}) {
    CountTarget v(W, H), hz(W, H);
    v.state.line_width = float(width);
    hz.state.line_width = float(width);
    draw(r, v.state, v.fb, CountProgram{}, {pv(nx(10.0), ny(5.0)), pv(nx(10.0), ny(20.0))}, Topology::lines);
    draw(r, hz.state, hz.fb, CountProgram{}, {pv(nx(5.0), ny(30.0)), pv(nx(25.0), ny(30.0))}, Topology::lines);
    const int below = (width - 1) / 2, above = width / 2;
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        const bool in_v = j >= 5 && j < 20 && i >= 9 - below && i <= 9 + above;
        // An even width moves the horizontal segment by a half pixel (§14.5.2.1), onto the
        // pixel centres: perturbed by -e in x, it starts inside pixel 4's diamond and ends
        // inside pixel 24's, so it runs one pixel to the left.
        const int left = width % 2 == 0 ? 4 : 5;
        const bool in_h = i >= left && i < left + 20 && j >= 29 - below && j <= 29 + above;
        EXPECT_EQ(v.at(i, j) > 0.0f, in_v) << "vertical, width " << width << ", pixel " << i << "," << j;
        EXPECT_EQ(hz.at(i, j) > 0.0f, in_h) << "horizontal, width " << width << ", pixel " << i << "," << j;
      }
  }
}

TEST(Lines, StripAndLoopDrawSharedVerticesOnce) {
  // An x-monotone strip: every column of it is one pixel, so no pixel is hit twice, and
  // a vertex shared by two segments is drawn by exactly one of them.
  Renderer r(2);
  CountTarget t(W, H);
  std::vector<CountVertex> strip;
  for (int k = 0; k <= 12; ++k) strip.push_back(pv(nx(3.5 + 4.75 * k), ny(32.5 + (k % 2 ? 1.9 : -1.6))));
  draw(r, t.state, t.fb, CountProgram{}, strip, Topology::line_strip);
  int total = 0;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      EXPECT_LE(t.at(i, j), 1.0f) << i << "," << j;
      total += t.at(i, j) > 0.0f;
    }
  EXPECT_NEAR(total, 4.75 * 12, 1.0);
  // A closed loop around a square: its 4 corners once each, 4 sides of 20 pixels.
  CountTarget q(W, H);
  draw(r, q.state, q.fb, CountProgram{},
       {pv(nx(10.5), ny(10.5)), pv(nx(30.5), ny(10.5)), pv(nx(30.5), ny(30.5)), pv(nx(10.5), ny(30.5))},
       Topology::line_loop);
  int loop = 0;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      EXPECT_LE(q.at(i, j), 1.0f) << i << "," << j;
      loop += q.at(i, j) > 0.0f;
    }
  EXPECT_EQ(loop, 80);
}

TEST(Lines, WideLinesHaveConstantWidth) {
  Renderer r(2);
  for (int width : {2, 3, 5, 8}) {
    for (bool xmajor : {true, false}) {
      CountTarget t(W, H);
      t.state.line_width = static_cast<float>(width);
      const double a0 = 12.3, a1 = 20.6, b0 = 50.8, b1 = 31.2;  // slope ~0.27
      if (xmajor) draw(r, t.state, t.fb, CountProgram{}, {pv(nx(a0), ny(a1)), pv(nx(b0), ny(b1))}, Topology::lines);
      else draw(r, t.state, t.fb, CountProgram{}, {pv(nx(a1), ny(a0)), pv(nx(b1), ny(b0))}, Topology::lines);
      // Every column (x-major) or row (y-major) the line produces holds exactly `width`
      // consecutive pixels.
      int runs = 0;
      for (int u = 0; u < W; ++u) {
        int n = 0, first = -1, last = -1;
        for (int v = 0; v < H; ++v) {
          const float c = xmajor ? t.at(u, v) : t.at(v, u);
          ASSERT_LE(c, 1.0f);
          if (c > 0.0f) {
            ++n;
            if (first < 0) first = v;
            last = v;
          }
        }
        if (!n) continue;
        ++runs;
        EXPECT_EQ(n, width) << "width " << width << (xmajor ? " column " : " row ") << u;
        EXPECT_EQ(last - first + 1, n);
      }
      EXPECT_NEAR(runs, b0 - a0, 1.0);
    }
  }
}

TEST(Points, SquaresOfPointSizeAroundTheVertex) {
  Renderer r(2);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> coord(4 * 256, (W - 4) * 256);
  for (float size : {1.0f, 2.0f, 3.0f, 4.5f, 7.0f}) {
    for (int n = 0; n < 30; ++n) {
      const double x = coord(rng) / 256.0, y = coord(rng) / 256.0;
      CountTarget t(W, H);
      t.state.point_size = size;
      draw(r, t.state, t.fb, CountProgram{}, {pv(nx(x), ny(y))}, Topology::points);
      for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
          // Centres in [x - s/2, x + s/2) in both axes.
          const double hs = size / 2.0f;
          const bool in = i + 0.5 >= x - hs && i + 0.5 < x + hs && j + 0.5 >= y - hs &&
                          j + 0.5 < y + hs;
          ASSERT_EQ(t.at(i, j), in ? 1.0f : 0.0f) << "size " << size << " at " << x << "," << y << " pixel " << i
                                                  << "," << j;
        }
    }
  }
  // A point whose vertex is outside the view volume is discarded, however large;
  // one inside but near the edge is drawn cut by the viewport.
  CountTarget t(W, H);
  t.state.point_size = 20.0f;
  draw(r, t.state, t.fb, CountProgram{}, {pv(nx(W + 2.0), ny(30.0)), pv(nx(30.0), ny(30.0), 1.5f)}, Topology::points);
  EXPECT_EQ(r.last_draw().fragments, 0u);
  draw(r, t.state, t.fb, CountProgram{}, {pv(nx(W - 2.0), ny(30.0))}, Topology::points);
  EXPECT_EQ(r.last_draw().fragments, 12u * 20u);
}

// Interpolated colour and depth along a line against eq. 14.2 and perspective correction.
TEST(Lines, ValuesAlongTheLineArePerspectiveCorrect) {
  Renderer r(2);
  ValueTarget tg;
  Texture depth(Format::depth32f, W, H);
  depth.clear_depth(1.0f);
  tg.fb.depth = &depth;
  tg.state.depth_test = true;
  tg.state.depth_func = CompareFunc::always;
  const double ax = 5.25, ay = 9.5, bx = 58.75, by = 40.125;
  const double wa = 1.0, wb = 4.0, za = -0.5, zb = 0.75;  // NDC z
  std::vector<ColorVertex> v = {
      cv(float(double(nx(ax)) * wa), float(double(ny(ay)) * wa), float(za * wa), float(wa), 0, 0, 0),
      cv(float(double(nx(bx)) * wb), float(double(ny(by)) * wb), float(zb * wb), float(wb), 1, 0, 0)};
  draw(r, tg.state, tg.fb, ColorProgram{}, v, Topology::lines);
  const int n = tg.each_written([&](int i, int j, float c) {
    const double ex = bx - ax, ey = by - ay;
    const double t = ((i + 0.5 - ax) * ex + (j + 0.5 - ay) * ey) / (ex * ex + ey * ey);
    const double f = (t / wb) / ((1 - t) / wa + t / wb);  // eq. 14.3 with f_a = 0, f_b = 1
    EXPECT_NEAR(c, f, 2e-5) << i << "," << j;
    const double z = ((1 - t) * za + t * zb) * 0.5 + 0.5;  // window depth is linear in t
    EXPECT_NEAR(depth.read_depth(i, j), z, 2e-6) << i << "," << j;
  });
  EXPECT_NEAR(n, bx - ax, 1.0);
}

// A noperspective varying along a line is linear in window space: f = t f_b (eq. 14.2
// without the w of eq. 14.3), whatever the endpoints' w. The tile takes the weight's w_b
// from the vertex (make_varyings); w_a's would give t w_a / w_b, 4x too small here. And a
// point's noperspective value is its vertex's.
TEST(Lines, NoperspectiveValuesAlongTheLineAreLinearInWindowSpace) {
  struct Linear : ColorProgram {
    static constexpr Interp interpolation(int) { return Interp::noperspective; }
  };
  Renderer r(2);
  ValueTarget line;
  const double ax = 5.25, ay = 9.5, bx = 58.75, by = 40.125, wa = 1.0, wb = 4.0;
  std::vector<ColorVertex> v = {cv(float(double(nx(ax)) * wa), float(double(ny(ay)) * wa), 0.0f, float(wa), 0, 0, 0),
                                cv(float(double(nx(bx)) * wb), float(double(ny(by)) * wb), 0.0f, float(wb), 1, 0, 0)};
  draw(r, line.state, line.fb, Linear{}, v, Topology::lines);
  const int n = line.each_written([&](int i, int j, float c) {
    const double ex = bx - ax, ey = by - ay;
    const double t = ((i + 0.5 - ax) * ex + (j + 0.5 - ay) * ey) / (ex * ex + ey * ey);
    EXPECT_NEAR(c, t, 2e-5) << i << "," << j;
  });
  EXPECT_NEAR(n, bx - ax, 1.0);

  ValueTarget point;
  point.state.point_size = 3.0f;
  draw(r, point.state, point.fb, Linear{}, {cv(nx(20.0) * 2.0f, ny(30.0) * 2.0f, 0.0f, 2.0f, 0.625f, 0, 0)},
       Topology::points);
  EXPECT_EQ(point.each_written([](int i, int j, float c) { EXPECT_EQ(c, 0.625f) << i << "," << j; }), 9);
}

TEST(Lines, ClippedAtTheNearPlaneKeepsTheOriginalParametrization) {
  // One endpoint behind the eye (w < 0). GL clips in clip space and interpolates the new
  // endpoint's attributes linearly there, so each visible fragment has the value of the
  // original line at the clip-space point that projects to it.
  Renderer r(2);
  ValueTarget tg;
  const glm::dvec4 A(-0.5, -0.3, 0.2, 1.0), B(0.9, 0.8, -1.5, -0.2);
  std::vector<ColorVertex> v = {cv(float(A.x), float(A.y), float(A.z), float(A.w), 0, 0, 0),
                                cv(float(B.x), float(B.y), float(B.z), float(B.w), 1, 0, 0)};
  draw(r, tg.state, tg.fb, ColorProgram{}, v, Topology::lines);
  // The visible part ends where z = -w.
  const double s_near = (A.z + A.w) / ((A.z + A.w) - (B.z + B.w));
  const int n = tg.each_written([&](int i, int j, float c) {
    // Solve x_window(s) = pixel centre x for the clip parameter s (x-major line).
    const double X = (i + 0.5) / W * 2.0 - 1.0;  // NDC x of the centre
    const double sx = (A.x - X * A.w) / ((A.x - X * A.w) - (B.x - X * B.w));
    EXPECT_LE(sx, s_near + 1e-3);
    // The fragment's own value is for its projection onto the line; within a pixel
    // of the centre column the parameter moves by at most its derivative.
    EXPECT_NEAR(c, sx, 0.02) << i << "," << j;
  });
  EXPECT_GT(n, 10);
}

TEST(Lines, FlatVaryingsComeFromTheLastVertex) {
  struct FlatColor : ColorProgram {
    static constexpr Interp interpolation(int) { return Interp::flat; }
  };
  Renderer r(1);
  ValueTarget tg;
  draw(r, tg.state, tg.fb, FlatColor{}, {cv(-0.8f, -0.1f, 0, 1, 0.25f, 0, 0), cv(0.7f, 0.3f, 0, 1, 0.75f, 0, 0)},
       Topology::lines);
  EXPECT_GT(tg.each_written([](int, int, float c) { EXPECT_EQ(c, 0.75f); }), 40);
}

// GL 4.5 §14.5.2.1: a wide line is the segment moved by -(w - 1) / 2 across it, each of
// its fragments the lowest of a run of w. For width 2 that is a half-pixel move: a line at
// y = 10.3 moves to 9.8 and covers rows 9 and 10 (rounding a run of two around the
// width-1 pixel, row 10, would give rows 10 and 11); at y = 10.7 it covers 10 and 11.
// The GL path's comparison found the first rule broken (crosshatch compare, outlines).
TEST(Lines, EvenWidthsMoveTheSegmentByHalfAPixel) {
  Renderer r(2);
  for (double y : {10.3, 10.7}) {
    for (int width : {2, 4}) {
      CountTarget t(W, H);
      t.state.line_width = float(width);
      draw(r, t.state, t.fb, CountProgram{}, {pv(nx(5.5), ny(y)), pv(nx(40.5), ny(y))}, Topology::lines);
      const int lowest = int(std::floor(y - (width - 1) / 2.0));
      for (int j = 0; j < H; ++j) {
        const bool in = j >= lowest && j < lowest + width;
        EXPECT_EQ(t.at(20, j) > 0.0f, in) << "y " << y << ", width " << width << ", row " << j;
      }
    }
  }
}

}  // namespace
}  // namespace xh::test
