// Homogeneous clipping (GL 4.5 §13.5): triangles crossing the near and far planes are
// clipped, not dropped, and render exactly the part in front of the near plane; vertices
// at w = 0, with NaN or infinite coordinates are dropped without harm; huge coordinates
// go through the guard-band clipper.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// Eye-space depth as a smooth varying: after clipping it must still interpolate
// perspective-correctly, which the ray cast below checks.
struct EyeDepthProgram {
  glm::mat4 P{1.0f};
  template <class T> struct Attribs { tvec3<T> eye; };
  template <class T> struct Varyings { T depth; };
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    out.depth = -in.eye.z;
    gl_Position = P * tvec4<T>(in.eye, T(1.0f));
  }
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(in.depth, T(1.0f), T(0.0f), T(1.0f));
  }
};

struct Ray { glm::dvec3 dir; };

// Intersects the ray from the eye through pixel centre (px, py) with triangle abc.
// Returns false when it misses; `margin` is the smallest barycentric (how far inside).
bool cast(const glm::dvec3& d, const glm::dvec3 (&t)[3], double& depth, double& margin) {
  const glm::dvec3 e1 = t[1] - t[0], e2 = t[2] - t[0];
  const glm::dvec3 p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (std::abs(det) < 1e-12) return false;
  const glm::dvec3 s = -t[0];
  const double u = glm::dot(s, p) / det;
  const glm::dvec3 q = glm::cross(s, e1);
  const double v = glm::dot(d, q) / det;
  const double dist = glm::dot(e2, q) / det;
  margin = std::min({u, v, 1.0 - u - v});
  depth = dist * -d.z;  // eye-space depth of the hit (d.z < 0 in front)
  return margin >= 0 && dist > 0;
}

TEST(Clipping, TriangleThroughTheNearPlaneRendersExactlyItsVisiblePart) {
  constexpr int W = 128, H = 96;
  const double fov = 1.0, near_plane = 0.5, far_plane = 50.0;
  EyeDepthProgram prog;
  prog.P = glm::perspective(float(fov), float(W) / H, float(near_plane), float(far_plane));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-3.0, 3.0), zin(-6.0, -1.0), zbehind(0.5, 4.0);
  int covered_total = 0;
  for (int rep = 0; rep < 40; ++rep) {
    glm::dvec3 tri[3];
    // One or two vertices behind the eye (z > 0), the others in front.
    const int behind = 1 + rep % 2;
    for (int k = 0; k < 3; ++k) tri[k] = {xy(rng), xy(rng), k < behind ? zbehind(rng) : zin(rng)};
    std::vector<EyeDepthProgram::Attribs<float>> v(3);
    for (int k = 0; k < 3; ++k) {
      v[k].eye = tvec3<float>(float(tri[k].x), float(tri[k].y), float(tri[k].z));
      tri[k] = {v[k].eye.x, v[k].eye.y, v[k].eye.z};
    }
    Texture color(Format::rgba32f, W, H);
    color.clear(glm::vec4(0.0f));
    Framebuffer fb;
    fb.color[0] = &color;
    DrawState s;
    s.viewport = {0, 0, W, H};
    Renderer r(2);
    draw(r, s, fb, prog, v);
    const double ty = std::tan(fov / 2), tx = ty * W / H;
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const glm::dvec3 d((2.0 * (x + 0.5) / W - 1.0) * tx, (2.0 * (y + 0.5) / H - 1.0) * ty, -1.0);
        double depth = 0, margin = 0;
        const bool hit = cast(d, tri, depth, margin);
        const bool want = hit && depth >= near_plane && depth <= far_plane;
        const glm::vec4 got = color.read(x, y);
        // Pixel centres within a hair of an edge or of the near plane are ambiguous
        // (the rasterizer snaps to 1/256 pixel): skip them.
        const bool ambiguous = std::abs(margin) < 2e-3 || std::abs(depth - near_plane) < 1e-3;
        if (ambiguous) continue;
        ASSERT_EQ(got.y == 1.0f, want) << "triangle " << rep << " pixel " << x << "," << y
                                       << " depth " << depth;
        if (want) {
          EXPECT_NEAR(got.x, depth, 5e-5 * depth) << "clipped varying, pixel " << x << "," << y;
          ++covered_total;
        }
      }
    }
  }
  EXPECT_GT(covered_total, 5000);
}

TEST(Clipping, FarPlaneIsClippedToo) {
  constexpr int W = 32, H = 32;
  Texture color(Format::rgba8, W, H);
  color.clear(glm::vec4(0.0f));
  Framebuffer fb;
  fb.color[0] = &color;
  DrawState s;
  s.viewport = {0, 0, W, H};
  Renderer r(1);
  // z/w runs from -0.5 at the left to 1.5 at the right: beyond x = 0.5 in NDC it is
  // behind the far plane.
  std::vector<ColorVertex> v = {cv(-1, -1, -0.5f, 1, 1, 1, 1), cv(1, -1, 1.5f, 1, 1, 1, 1),
                                cv(-1, 1, -0.5f, 1, 1, 1, 1), cv(1, 1, 1.5f, 1, 1, 1, 1)};
  draw(r, s, fb, ColorProgram{}, v, Topology::triangle_strip);
  for (int x = 0; x < W; ++x) {
    const double z = -0.5 + 2.0 * (x + 0.5) / W;
    if (std::abs(z - 1.0) < 0.02) continue;
    EXPECT_EQ(color.read(x, 5).r, z <= 1.0 ? 1.0f : 0.0f) << "x " << x;
  }
}

// Vertices with w = 0, NaN or infinity have no window position; their triangles are
// dropped, the rest of the draw is not.
TEST(Clipping, DegenerateVerticesAreDroppedWithoutHarm) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float bad[][4] = {{0, 0, 0, 0}, {nan, 0, 0, 1}, {0, 0, 0, nan}, {inf, 0, 0, 1},
                          {0, -inf, 0, 1}, {0, 0, inf, 1}, {1, 1, 0, -0.0f}, {1e30f, 1e30f, 0, 1e-30f}};
  for (const auto& b : bad) {
    CountTarget t(32, 32);
    Renderer r(2);
    std::vector<CountVertex> v = {pv(b[0], b[1], b[2], b[3]), pv(0.5f, -0.5f), pv(0.5f, 0.5f),
                                  // a good triangle after the bad one
                                  pv(-1, -1), pv(0, -1), pv(-1, 0)};
    draw(r, t.state, t.fb, CountProgram{}, v);
    EXPECT_EQ(t.at(2, 2), 1.0f) << "the good triangle is drawn";
    // Whatever the bad triangle does, it never draws twice and never outside the target.
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) EXPECT_LE(t.at(x, y), 1.0f);
  }
}

// A quad whose vertices are up to 1e15 viewports away covers the viewport exactly once:
// the guard-band clipper keeps fixed-point setup in range. Beyond that, double precision
// cannot place the clipped edges (the visible part is 1e-17 of the triangle); such
// geometry must still be harmless: nothing drawn twice, nothing outside the target.
TEST(Clipping, HugeCoordinatesAreClippedToTheGuardBand) {
  for (float big : {1e4f, 1e8f, 1e12f, 1e15f, 1e20f, 1e30f, 3e38f}) {
    CountTarget t(48, 40);
    Renderer r(2);
    std::vector<CountVertex> v = {pv(-big, -big), pv(big, -big), pv(-big, big), pv(big, big)};
    draw(r, t.state, t.fb, CountProgram{}, v, Topology::triangle_strip);
    for (int y = 0; y < 40; ++y) {
      for (int x = 0; x < 48; ++x) {
        if (big <= 1e15f) ASSERT_EQ(t.at(x, y), 1.0f) << big << " at " << x << "," << y;
        else ASSERT_LE(t.at(x, y), 1.0f) << big << " at " << x << "," << y;
      }
    }
  }
}

}  // namespace
}  // namespace xh::test
