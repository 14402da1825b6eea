// Rasterization rules, tested as the Khronos CTS and piglit test them
// (../shared/CONFORMANCE_NOTES.md): watertightness of fans and grids under additive
// blending, the fill convention at a pixel centre, and an exact per-pixel match with an
// independent reference rasterizer on random snapped triangles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

constexpr int kSize = 256;  // power of two: window positions k/256 survive NDC exactly

// Expects every pixel of the target to have been drawn exactly once.
void expect_every_pixel_once(const CountTarget& t, const char* what) {
  int missing = 0, twice = 0;
  for (int y = 0; y < t.count.height(); ++y) {
    for (int x = 0; x < t.count.width(); ++x) {
      const float c = t.at(x, y);
      missing += c == 0.0f;
      twice += c > 1.0f;
    }
  }
  EXPECT_EQ(missing, 0) << what << ": pixels never drawn";
  EXPECT_EQ(twice, 0) << what << ": pixels drawn more than once";
}

// The block masks of a triangle's box (rect_mask): lane 4 * row + column is set exactly
// when its pixel lies in the rectangle, for rectangles before, across, inside and after
// the block on each axis.
TEST(FillRules, RectMaskHoldsTheLanesInTheRectangle) {
  const int bx = 8, by = 12;
  int wrong = 0;
  for (int x0 = bx - 6; x0 <= bx + 9; ++x0)
    for (int x1 = x0 - 1; x1 <= bx + 9; ++x1)
      for (int y0 = by - 6; y0 <= by + 9; ++y0)
        for (int y1 = y0 - 1; y1 <= by + 9; ++y1) {
          uint32_t expect = 0;
          for (int i = 0; i < 16; ++i) {
            const int x = bx + (i & 3), y = by + (i >> 2);
            if (x >= x0 && x <= x1 && y >= y0 && y <= y1) expect |= 1u << i;
          }
          wrong += rect_mask(bx, by, x0, y0, x1, y1) != expect;
        }
  EXPECT_EQ(wrong, 0);
}

// piglit triangle-rasterization-overdraw: a fan from a random interior point around
// the window's perimeter, at non-integer steps, covers every pixel exactly once.
TEST(FillRules, FanAroundTheWindowIsWatertight) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.1, 0.9), step(0.3, 7.7);
  for (int rep = 0; rep < 8; ++rep) {
    CountTarget t(kSize, kSize);
    Renderer r(2);
    const double cx = u(rng) * kSize, cy = u(rng) * kSize;
    std::vector<CountVertex> v = {pv(ndc_x(cx, kSize), ndc_y(cy, kSize))};
    // Walk the perimeter counter-clockwise: bottom, right, top, left, through each corner.
    const double per = 4.0 * kSize;
    double last_side = 0;
    for (double s = 0; s < per; s += step(rng)) {
      for (double corner = last_side + kSize; corner <= s; corner += kSize) {
        const int c = int(corner / kSize);
        v.push_back(pv(ndc_x(c == 1 || c == 2 ? kSize : 0, kSize), ndc_y(c >= 2 ? kSize : 0, kSize)));
        last_side = corner;
      }
      double x, y;
      if (s < kSize) { x = s; y = 0; }
      else if (s < 2 * kSize) { x = kSize; y = s - kSize; }
      else if (s < 3 * kSize) { x = 3 * kSize - s; y = kSize; }
      else { x = 0; y = 4 * kSize - s; }
      v.push_back(pv(ndc_x(x, kSize), ndc_y(y, kSize)));
    }
    v.push_back(v[1]);  // close the fan
    draw(r, t.state, t.fb, CountProgram{}, v, Topology::triangle_fan);
    expect_every_pixel_once(t, "fan");
  }
}

// piglit's clip variant: the fan's rim is a circle enclosing the window, far enough
// out (1e6 pixels) that the guard-band clipper must cut every triangle.
TEST(FillRules, ClippedFanIsWatertight) {
  for (double radius : {1.5 * kSize, 1e6}) {
    CountTarget t(kSize, kSize);
    Renderer r(2);
    std::vector<CountVertex> v = {pv(ndc_x(100.3, kSize), ndc_y(141.7, kSize))};
    const int n = 97;
    for (int i = 0; i <= n; ++i) {
      const double a = 6.283185307179586 * i / n;
      v.push_back(pv(ndc_x(128 + radius * std::cos(a), kSize), ndc_y(128 + radius * std::sin(a), kSize)));
    }
    draw(r, t.state, t.fb, CountProgram{}, v, Topology::triangle_fan);
    expect_every_pixel_once(t, radius > 1e5 ? "guard-band clipped fan" : "fan past the edges");
  }
}

// dEQP fill_rules.basic_quad / projected: a grid of jittered, snapped vertices split
// into triangle pairs (random diagonal), optionally with random w per vertex: every
// pixel is covered once.
TEST(FillRules, GridOfRandomQuadsIsWatertight) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> jitter(-300, 300);  // sub-pixel units
  std::uniform_real_distribution<float> wdist(0.1f, 4.0f);
  std::bernoulli_distribution flip(0.5);
  for (bool projected : {false, true}) {
    CountTarget t(kSize, kSize);
    Renderer r(3);
    const int n = 17;  // grid lines; the outer ones lie outside the window
    std::vector<CountVertex> grid;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const bool edge = i == 0 || j == 0 || i == n - 1 || j == n - 1;
        const int X = (i * (kSize + 40) / (n - 1) - 20) * 256 + (edge ? 0 : jitter(rng));
        const int Y = (j * (kSize + 40) / (n - 1) - 20) * 256 + (edge ? 0 : jitter(rng));
        const float w = projected ? wdist(rng) : 1.0f;
        grid.push_back(pv(ndc_x(X / 256.0, kSize) * w, ndc_y(Y / 256.0, kSize) * w, 0.0f, w));
      }
    }
    std::vector<CountVertex> v;
    for (int j = 0; j + 1 < n; ++j) {
      for (int i = 0; i + 1 < n; ++i) {
        const CountVertex a = grid[j * n + i], b = grid[j * n + i + 1];
        const CountVertex c = grid[(j + 1) * n + i + 1], d = grid[(j + 1) * n + i];
        if (flip(rng)) v.insert(v.end(), {a, b, c, a, c, d});
        else v.insert(v.end(), {a, b, d, b, c, d});
      }
    }
    draw(r, t.state, t.fb, CountProgram{}, v);
    expect_every_pixel_once(t, projected ? "projected grid" : "grid");
  }
}

// A square of one pixel whose corners are pixel centres lights exactly one pixel: the
// one whose centre is its top-left corner (min x, max y in GL's y-up window). Drawn as
// two triangles, both diagonals, both windings, so every edge type meets a centre.
TEST(FillRules, UnitSquareOnPixelCentresLightsItsTopLeftPixel) {
  for (int variant = 0; variant < 4; ++variant) {
    CountTarget t(16, 16);
    Renderer r(1);
    auto p = [&](double x, double y) { return pv(ndc_x(x, 16), ndc_y(y, 16)); };
    const CountVertex a = p(5.5, 7.5), b = p(6.5, 7.5), c = p(6.5, 8.5), d = p(5.5, 8.5);
    std::vector<CountVertex> v;
    if (variant == 0) v = {a, b, c, a, c, d};
    if (variant == 1) v = {a, b, d, b, c, d};
    if (variant == 2) v = {a, c, b, a, d, c};  // clockwise
    if (variant == 3) v = {a, d, b, b, d, c};  // clockwise
    draw(r, t.state, t.fb, CountProgram{}, v);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x)
        EXPECT_EQ(t.at(x, y), x == 5 && y == 8 ? 1.0f : 0.0f) << "variant " << variant << " pixel " << x << "," << y;
  }
}

// piglit triangle-rasterization's convention probe: eight thin triangles meet at one
// pixel centre; exactly one of them may produce that pixel.
TEST(FillRules, ExactlyOneOfEightTrianglesAroundAPixelCentreOwnsIt) {
  CountTarget t(16, 16);
  Renderer r(1);
  auto p = [&](double x, double y) { return pv(ndc_x(x, 16), ndc_y(y, 16)); };
  const double cx = 8.5, cy = 8.5;
  std::vector<CountVertex> v;
  for (int i = 0; i < 8; ++i) {
    const double a0 = 6.283185307179586 * i / 8, a1 = 6.283185307179586 * (i + 1) / 8;
    // Outer corners on a square around the centre, so edges from the centre are axis
    // aligned or diagonal: the hard cases for a fill rule.
    auto corner = [&](double a) {
      const double c = std::cos(a), s = std::sin(a), m = std::max(std::abs(c), std::abs(s));
      return p(cx + 3 * std::round(c / m), cy + 3 * std::round(s / m));
    };
    v.insert(v.end(), {p(cx, cy), corner(a0), corner(a1)});
  }
  draw(r, t.state, t.fb, CountProgram{}, v);
  EXPECT_EQ(t.at(8, 8), 1.0f);
  // And it is the wedge from 315 to 360 degrees (below and to the right of the centre):
  // the only one whose two edges through the centre are a left edge (going down) and a
  // top edge (horizontal, going left, interior below).
  const uint32_t owner = t.id.read_uint(8, 8) - 1;
  EXPECT_EQ(owner, 7u) << "owner wedge " << owner;
}

// An independent reference: exact edge functions in double (window positions are
// multiples of 1/256, so every product is exact) with the top-left rule stated as
// "on a top edge (horizontal, interior below) or a left edge (interior to the right)".
bool reference_covers(const double (&x)[3], const double (&y)[3], double px, double py) {
  double ax = x[0], ay = y[0], bx = x[1], by = y[1], cx = x[2], cy = y[2];
  const double area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
  if (area == 0) return false;
  if (area < 0) { std::swap(bx, cx); std::swap(by, cy); }
  const double ex[3][4] = {{ax, ay, bx, by}, {bx, by, cx, cy}, {cx, cy, ax, ay}};
  for (const auto& e : ex) {
    // Counter-clockwise: the interior is on the left of each directed edge.
    const double side = (e[2] - e[0]) * (py - e[1]) - (e[3] - e[1]) * (px - e[0]);
    if (side < 0) return false;
    if (side == 0) {
      const bool top = e[1] == e[3] && e[2] < e[0];  // horizontal, going left: interior below
      const bool left = e[3] < e[1];                 // going down: interior to the right
      if (!top && !left) return false;
    }
  }
  return true;
}

// A random triangle in window coordinates snapped to 1/256: corners within `span`
// sub-pixels of a point in [lo, hi] (sub-pixel units) on each axis, about a third of them
// moved onto exact pixel centres, where the fill rule decides.
void random_snapped_triangle(std::mt19937& rng, int lo, int hi, int span, double (&xs)[3], double (&ys)[3]) {
  std::uniform_int_distribution<int> base(lo, hi), off(-span, span);
  std::bernoulli_distribution centre(0.3);
  const int bx = base(rng), by = base(rng);
  for (int k = 0; k < 3; ++k) {
    int X = bx + off(rng), Y = by + off(rng);
    if (centre(rng)) { X = (X & ~255) + 128; Y = (Y & ~255) + 128; }
    xs[k] = X / 256.0;
    ys[k] = Y / 256.0;
  }
}

TEST(FillRules, MatchesAReferenceRasterizerPixelForPixel) {
  std::mt19937 rng(2024);
  for (int rep = 0; rep < 300; ++rep) {
    // Sizes from sub-pixel to larger than the target; positions snapped to 1/256 and
    // some on exact pixel centres, where the fill rule decides.
    const int span = std::uniform_int_distribution<int>(1, 3 * 64)(rng);
    double xs[3], ys[3];
    random_snapped_triangle(rng, -10 * 256, 74 * 256, span * 256, xs, ys);
    CountTarget t(64, 64);
    Renderer r(2);
    std::vector<CountVertex> v;
    for (int k = 0; k < 3; ++k) v.push_back(pv(ndc_x(xs[k], 64), ndc_y(ys[k], 64)));
    draw(r, t.state, t.fb, CountProgram{}, v);
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x) {
        const bool want = reference_covers(xs, ys, x + 0.5, y + 0.5);
        ASSERT_EQ(t.at(x, y), want ? 1.0f : 0.0f)
            << "triangle " << rep << " (" << xs[0] << "," << ys[0] << ") (" << xs[1] << ","
            << ys[1] << ") (" << xs[2] << "," << ys[2] << ") pixel " << x << "," << y;
      }
    }
  }
}

// Triangles of 8 to 24 pixels across on a target of four tiles, so that their boxes lie
// either side of the 16 x 16 pixels that the tiles cover without a block loop
// (small_coverage in raster.h), start at every offset in a block and are cut by tile
// borders and by a scissor box that ends inside a block, or lie inside both (their blocks
// are not clipped to their box: unclipped_box in raster.h): the same pixels as the
// reference, each drawn once, with either instruction set.
TEST(FillRules, TrianglesAroundTheSmallBoxLimitMatchTheReferenceOnEitherInstructionSet) {
  std::vector<Isa> isas = {Isa::generic};
  if (cpu_has_avx512()) isas.push_back(Isa::avx512);
  else std::printf("note: this processor has no AVX-512; only the generic build is compared\n");
  std::mt19937 rng(1616);
  Renderer r(2);
  for (int rep = 0; rep < 400; ++rep) {
    const int span = std::uniform_int_distribution<int>(4 * 256, 12 * 256)(rng);
    double xs[3], ys[3];
    random_snapped_triangle(rng, 0, 128 * 256, span, xs, ys);
    for (const Isa isa : isas) {
      CountTarget t(128, 128);
      t.state.scissor = {true, 5, 3, 97 - 5, 101 - 3};  // pixels [5, 96] x [3, 100]
      r.set_isa(isa);
      std::vector<CountVertex> v;
      for (int k = 0; k < 3; ++k) v.push_back(pv(ndc_x(xs[k], 128), ndc_y(ys[k], 128)));
      draw(r, t.state, t.fb, CountProgram{}, v);
      // Every pixel of the triangle's box and a margin against the reference; none
      // drawn outside it.
      const int bx0 = std::max(0, int(std::floor(std::min({xs[0], xs[1], xs[2]}))) - 1);
      const int bx1 = std::min(127, int(std::ceil(std::max({xs[0], xs[1], xs[2]}))) + 1);
      const int by0 = std::max(0, int(std::floor(std::min({ys[0], ys[1], ys[2]}))) - 1);
      const int by1 = std::min(127, int(std::ceil(std::max({ys[0], ys[1], ys[2]}))) + 1);
      float inside = 0.0f, everywhere = 0.0f;
      for (int y = 0; y < 128; ++y) {
        for (int x = 0; x < 128; ++x) everywhere += t.at(x, y);
      }
      for (int y = by0; y <= by1; ++y) {
        for (int x = bx0; x <= bx1; ++x) {
          const bool scissored = x < 5 || x > 96 || y < 3 || y > 100;
          const bool want = !scissored && reference_covers(xs, ys, x + 0.5, y + 0.5);
          inside += t.at(x, y);
          ASSERT_EQ(t.at(x, y), want ? 1.0f : 0.0f)
              << (isa == Isa::generic ? "generic" : "avx512") << " triangle " << rep << " (" << xs[0] << ","
              << ys[0] << ") (" << xs[1] << "," << ys[1] << ") (" << xs[2] << "," << ys[2] << ") pixel " << x
              << "," << y;
        }
      }
      ASSERT_EQ(everywhere, inside) << "triangle " << rep << " drew pixels outside its box";
    }
  }
}

// Triangles of a few pixels (setup tests the centres of boxes that small itself and drops
// those that cover none) and triangles reaching far outside the target whose visible box
// is that small (edge values far beyond 32 bits), on and off pixel centres: the same
// pixels as the reference, and a triangle is set up exactly when it covers one.
TEST(FillRules, TinyTrianglesMatchTheReferenceAndEmptyOnesAreDropped) {
  std::mt19937 rng(77);
  Renderer r(1);
  int empty = 0, kept = 0;
  for (int rep = 0; rep < 3000; ++rep) {
    const bool far = rep % 4 == 3;
    const int span = std::uniform_int_distribution<int>(16, 5 * 256)(rng);
    double xs[3], ys[3];
    random_snapped_triangle(rng, 2 * 256, 14 * 256, span, xs, ys);
    if (far) {  // one corner in the target's bottom-left pixels, the others thousands of pixels away
      xs[0] = std::uniform_int_distribution<int>(0, 3 * 256)(rng) / 256.0;
      ys[0] = std::uniform_int_distribution<int>(0, 3 * 256)(rng) / 256.0;
      xs[1] = -3000.0 - rep;
      ys[1] = std::uniform_int_distribution<int>(-40 * 256, 4 * 256)(rng) / 256.0;
      xs[2] = std::uniform_int_distribution<int>(-40 * 256, 4 * 256)(rng) / 256.0;
      ys[2] = -2000.0 - rep;
    }
    CountTarget t(16, 16);
    std::vector<CountVertex> v;
    for (int k = 0; k < 3; ++k) v.push_back(pv(ndc_x(xs[k], 16), ndc_y(ys[k], 16)));
    draw(r, t.state, t.fb, CountProgram{}, v);
    int covered = 0;
    for (int y = 0; y < 16; ++y) {
      for (int x = 0; x < 16; ++x) {
        const bool want = reference_covers(xs, ys, x + 0.5, y + 0.5);
        covered += want;
        ASSERT_EQ(t.at(x, y), want ? 1.0f : 0.0f)
            << "triangle " << rep << " (" << xs[0] << "," << ys[0] << ") (" << xs[1] << "," << ys[1] << ") ("
            << xs[2] << "," << ys[2] << ") pixel " << x << "," << y;
      }
    }
    // Pixel centres of the triangle's box inside the target: setup decides boxes of up to
    // 16 exactly, and may keep a larger one that covers none.
    auto centres = [](const double* c) {
      const double lo = std::min({c[0], c[1], c[2]}), hi = std::max({c[0], c[1], c[2]});
      int n = 0;
      for (int i = 0; i < 16; ++i) n += lo <= i + 0.5 && i + 0.5 <= hi;
      return n;
    };
    const int box = centres(xs) * centres(ys);
    const uint64_t setup = r.last_draw().primitives_setup;
    if (covered > 0) {
      ASSERT_EQ(setup, 1u) << "triangle " << rep << " covers " << covered;
    } else if (box <= 16) {
      ASSERT_EQ(setup, 0u) << "triangle " << rep << " covers none of its " << box << " centres";
    }
    (covered ? kept : empty) += box <= 16;
  }
  EXPECT_GT(empty, 300);  // both kinds are well represented
  EXPECT_GT(kept, 300);
}

}  // namespace
}  // namespace xh::test
