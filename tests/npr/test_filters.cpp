// The filters of issue 6: a property per filter (what the seed's formula promises),
// parameters that parse and refuse, every filter deterministic across thread counts, and
// golden hashes of every filter on the built-in teapot.
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "io/gltf.h"
#include "io/teapot.h"
#include "npr/frame.h"
#include "npr/pixelation.h"
#include "npr/tonal_art_map.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

// A UV sphere of radius 1 with exact normals (no zero-area triangles at the poles).
Mesh sphere(int nu = 96, int nv = 48) {
  Mesh m;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const float th = float(j) / float(nv) * 3.14159265f, ph = float(i) / float(nu) * 6.28318531f;
      const glm::vec3 p(std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph));
      m.positions.push_back(p);
      m.normals.push_back(p);
      m.uvs.emplace_back(float(i) / float(nu), float(j) / float(nv));
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const uint32_t a = uint32_t(j * (nu + 1) + i), b = a + 1, c = a + uint32_t(nu + 1), d = c + 1;
      if (j > 0) m.indices.insert(m.indices.end(), {a, c, b});
      if (j < nv - 1) m.indices.insert(m.indices.end(), {b, c, d});
    }
  return m;
}

FrameScene front_view(const Mesh& m) {
  FrameScene s;
  s.mesh = &m;
  s.camera.eye = glm::vec3(0.0f, 0.0f, 4.0f);
  s.camera.target = glm::vec3(0.0f);
  s.camera.near_plane = 1.0f;
  s.camera.far_plane = 10.0f;
  s.cull_back = true;
  return s;
}

uint32_t px(const Texture& t, int x, int y) { return t.texels<uint32_t>()[size_t(y) * size_t(t.pitch()) + size_t(x)]; }

uint64_t fnv1a(const Texture& t) {
  uint64_t h = 1469598103934665603ull;
  for (int y = 0; y < t.height(); ++y)
    for (int x = 0; x < t.width(); ++x) {
      uint32_t v = px(t, x, y);
      for (int b = 0; b < 4; ++b, v >>= 8) h = (h ^ (v & 0xFFu)) * 1099511628211ull;
    }
  return h;
}

// Toon: with the specular and rim terms off, the sphere shows at most num_divisions
// colours (and more than one).
TEST(Filters, ToonHasAtMostNumDivisionsLevels) {
  const Mesh m = sphere();
  for (int n : {2, 3, 5}) {
    FilterChain c = FilterChain::parse("toon");
    c.set("toon.num_divisions=" + std::to_string(n));
    c.set("toon.specular=0,0,0");
    c.set("toon.rim=false");
    Renderer r(2);
    const Texture img = render_frame(r, front_view(m), c, 160, 160);
    std::set<uint32_t> colours;
    const uint32_t white = 0xFFFFFFFFu;
    for (int y = 0; y < 160; ++y)
      for (int x = 0; x < 160; ++x)
        if (px(img, x, y) != white) colours.insert(px(img, x, y));
    EXPECT_LE(int(colours.size()), n) << "num_divisions " << n;
    EXPECT_GE(int(colours.size()), 2) << "num_divisions " << n;
  }
}

// Gooch: along the sphere's equator, from the side away from the light to the side toward
// it, the colour goes from cool to warm without turning back (blue falls, red rises).
TEST(Filters, GoochGoesFromCoolToWarmMonotonically) {
  const Mesh m = sphere();
  FilterChain c = FilterChain::parse("gooch");
  c.set("gooch.specular=0,0,0");
  c.l_dir = glm::vec4(-1.0f, 0.0f, 0.0f, 0.0f);  // light travels toward -x: it comes from +x
  Renderer r(2);
  const Texture img = render_frame(r, front_view(m), c, 200, 200);
  const int y = 100;
  int first = -1, last = -1;
  for (int x = 0; x < 200; ++x)
    if (px(img, x, y) != 0xFFFFFFFFu) {
      if (first < 0) first = x;
      last = x;
    }
  ASSERT_GT(last - first, 50);
  for (int x = first + 1; x <= last; ++x) {
    const glm::vec4 a = img.read(x - 1, y), b = img.read(x, y);
    EXPECT_LE(b.b, a.b) << x;
    EXPECT_GE(b.r, a.r) << x;
  }
  EXPECT_GT(img.read(first, y).b, img.read(last, y).b + 0.3f);  // cool at left, warm at right
}

// Pixelation: every block is one colour, the mean of the same block of the unpixelated
// frame (partial blocks at the top and right included).
TEST(Filters, PixelationBlocksAreTheBlockMean) {
  const Mesh m = sphere();
  Renderer r(2);
  FilterChain plain = FilterChain::parse("toon");
  FilterChain pix = FilterChain::parse("toon+pixelation");
  const int ps = 7, W = 150, H = 100;
  pix.set("pixelation.pixelSize=" + std::to_string(ps));
  const Texture a = render_frame(r, front_view(m), plain, W, H);
  const Texture b = render_frame(r, front_view(m), pix, W, H);
  for (int by = 0; by < H; by += ps)
    for (int bx = 0; bx < W; bx += ps) {
      glm::dvec4 sum(0.0);
      int n = 0;
      for (int y = by; y < std::min(by + ps, H); ++y)
        for (int x = bx; x < std::min(bx + ps, W); ++x) {
          sum += glm::dvec4(a.read(x, y));
          ++n;
          ASSERT_EQ(px(b, x, y), px(b, bx, by)) << "block " << bx << "," << by;
        }
      const glm::vec4 mean = glm::vec4(sum / double(n)), got = b.read(bx, by);
      for (int ch = 0; ch < 4; ++ch) EXPECT_NEAR(got[ch], mean[ch], 0.5f / 255.0f + 1e-6f) << bx << "," << by;
    }
}

// The upscale's block index (PixelationUpscale::block) is GLSL's integer division of the
// pixel index by pixelSize for every pixel index a target can have and every pixelSize,
// on the 16-lane path and the scalar one.
TEST(Filters, PixelationBlockIsTheIntegerDivision) {
  PixelationUpscale u;
  const simd_detail::v16i lanes = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  for (int n = 1; n <= 64; ++n) {
    u.pixelSize = n;
    int wrong = 0;
    for (int p = 0; p < kMaxTextureSize; p += kLanes) {
      const vint q = u.block(vint(p) + vint(lanes));
      for (int i = 0; i < kLanes; ++i) wrong += q[i] != (p + i) / n;
      for (int i = 0; i < kLanes; ++i) wrong += u.block(p + i) != (p + i) / n;
    }
    EXPECT_EQ(wrong, 0) << "pixelSize " << n;
  }
}

// Sobel: zero on a flat image (the image comes through unchanged, the seed's look is
// white), and on a vertical step the strength peaks on the two columns beside the step.
TEST(Filters, SobelIsZeroOnFlatImagesAndPeaksOnAStep) {
  const int W = 40, H = 24;
  Texture flat(Format::rgba8, W, H), step(Format::rgba8, W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      flat.texels<uint32_t>()[y * flat.pitch() + x] = 0xFF336699u;
      step.texels<uint32_t>()[y * step.pitch() + x] = x < 20 ? 0xFF000000u : 0xFFFFFFFFu;
    }
  Renderer r(2);
  auto run = [&](const Texture& in, bool overlay) {
    Sobel s;
    s.overlay = overlay;
    const MipTexture v = MipTexture::view(in);
    s.image = Sampler2D{&v, {}};
    Texture out(Format::rgba8, W, H);
    Framebuffer fb;
    fb.color[0] = &out;
    DrawState ps;
    ps.viewport = {0, 0, W, H};
    ps.textures = {&in};
    r.post(ps, fb, s);
    return out;
  };
  const Texture f1 = run(flat, true), f2 = run(flat, false);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      ASSERT_EQ(px(f1, x, y), px(flat, x, y));
      ASSERT_EQ(px(f2, x, y), 0xFFFFFFFFu);
    }
  const Texture s = run(step, false);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float v = s.read(x, y).r;  // 1 - |sobel|, clamped: 0 on the edge
      if (x == 19 || x == 20) EXPECT_EQ(v, 0.0f) << x << "," << y;
      else EXPECT_EQ(v, 1.0f) << x << "," << y;
    }
}

// Hatching: at every mip level the six tones darken monotonically, so the seed's blend
// (tone weights as tents of 6 i) gives a paper value that rises with the light intensity.
TEST(Filters, HatchingToneIsMonotonicInIntensityAtEveryLevel) {
  const TonalArtMap tam = make_tonal_art_map(256);
  ASSERT_EQ(tam.light.levels(), 9);
  for (int l = 0; l < tam.light.levels(); ++l) {
    float mean[kHatchTones];
    for (int k = 0; k < kHatchTones; ++k) mean[k] = tone_mean(tam, k, l);
    for (int k = 1; k < kHatchTones; ++k) EXPECT_LT(mean[k], mean[k - 1]) << "level " << l << " tone " << k;
    // Drawn levels hit their coverage (1 - paper) within a few percent.
    if ((256 >> l) >= kMinDrawnLevelSize) {
      for (int k = 0; k < kHatchTones; ++k) EXPECT_NEAR(1.0f - mean[k], kToneCoverage[size_t(k)], 0.03f) << l << "," << k;
    }
    float prev = -1.0f;
    for (int s = 0; s <= 60; ++s) {
      const float x = 6.0f * float(s) / 60.0f;
      auto tent = [&](float c) { return std::max(1.0f - std::abs(x - c), 0.0f); };
      float c = tent(6.0f);
      for (int k = 0; k < kHatchTones; ++k) c += mean[k] * tent(float(5 - k));
      EXPECT_GE(c, prev) << "level " << l << " i " << float(s) / 60.0f;
      prev = c;
    }
  }
}

// A mesh made of several: indices rebased.
Mesh join(const std::vector<std::pair<Mesh, glm::mat4>>& parts) {
  Mesh m;
  for (const auto& [part, xf] : parts) {
    const uint32_t base = uint32_t(m.positions.size());
    for (size_t i = 0; i < part.positions.size(); ++i) {
      m.positions.push_back(glm::vec3(xf * glm::vec4(part.positions[i], 1.0f)));
      m.normals.push_back(glm::normalize(glm::mat3(xf) * part.normals[i]));
      m.uvs.push_back(part.uvs[i]);
    }
    for (uint32_t i : part.indices) m.indices.push_back(base + i);
  }
  return m;
}

// The radius in pixels of the true silhouette of a unit sphere at the origin seen from
// distance d on the axis: the cone of half-angle asin(1/d), through the projection.
double sphere_silhouette_radius(double d, double fov_y_degrees, int height) {
  const double half = std::asin(1.0 / d);
  return std::tan(half) / std::tan(fov_y_degrees * 3.14159265358979 / 360.0) * height * 0.5;
}

constexpr uint32_t kInk = 0xFF000000u;  // the outline's default colour, opaque black

// The ink pixels of img, each checked to lie within `bound` px of the circle of radius R
// around the image centre.
int ink_near_circle(const Texture& img, double R, double bound) {
  int ink = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      if (px(img, x, y) != kInk) continue;
      ++ink;
      const double d = std::hypot(x + 0.5 - img.width() / 2.0, y + 0.5 - img.height() / 2.0);
      EXPECT_LE(std::abs(d - R), bound) << "line pixel " << x << "," << y << " is " << d - R << " px from the silhouette";
    }
  return ink;
}

// Outlines: on a sphere every line pixel lies within 1 px of the true silhouette (width 1),
// or within width / 2 + 0.5 px for wider lines; none falls inside; and the silhouette is
// complete: no gap around the circle. The sphere is fine enough (128 x 64) that its
// polygon is within 0.1 px of the circle at this size.
TEST(Filters, OutlinesLieOnTheSilhouetteOfASphere) {
  const Mesh m = sphere(128, 64);
  const int W = 240, H = 240;
  const FrameScene scene = front_view(m);
  const double R = sphere_silhouette_radius(4.0, scene.camera.fov_y_degrees, H);
  for (double width : {1.0, 3.0}) {
    FilterChain c = FilterChain::parse("diffuse+outlines");
    c.set("outlines.line_width=" + std::to_string(width));
    Renderer r(2);
    FrameStats st;
    const Texture img = render_frame(r, scene, c, W, H, &st);
    const int ink = ink_near_circle(img, R, width <= 1.0 ? 1.0 : width / 2.0 + 0.5);
    // About the circumference times the width: the lines are there and not doubled.
    EXPECT_GT(ink, int(2.0 * 3.14159 * R * width * 0.7)) << "width " << width;
    EXPECT_LT(ink, int(2.0 * 3.14159 * R * (width + 1.0) * 1.3)) << "width " << width;
    // Complete: the pixel on the circle at every half degree has ink within one pixel.
    for (int k = 0; k < 720; ++k) {
      const double a = k * 3.14159265358979 / 360.0;
      const int cx = int(std::floor(W / 2.0 + R * std::cos(a))), cy = int(std::floor(H / 2.0 + R * std::sin(a)));
      bool found = false;
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dx = -1; dx <= 1 && !found; ++dx) found = px(img, cx + dx, cy + dy) == kInk;
      EXPECT_TRUE(found) << "width " << width << ": no line at " << k / 2.0 << " degrees";
    }
  }
}

// Hidden silhouettes are not drawn: a small sphere partly behind a big one emits its whole
// silhouette from the geometry stage, but only the part outside the big sphere's disk
// passes the depth test; inside the big disk there is no ink.
TEST(Filters, OutlinesHiddenByNearerSurfacesAreNotDrawn) {
  const Mesh big = sphere(128, 64), small = sphere(64, 32);
  const glm::mat4 behind = glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(1.4f, 0.0f, -1.6f)), glm::vec3(0.5f));
  const Mesh both = join({{big, glm::mat4(1.0f)}, {small, behind}});
  const int W = 240, H = 240;
  FrameScene scene = front_view(both);
  const double R = sphere_silhouette_radius(4.0, scene.camera.fov_y_degrees, H);
  FilterChain c = FilterChain::parse("diffuse+outlines");
  c.set("outlines.line_width=1");
  Renderer r(2);
  FrameStats alone_st, both_st;
  FrameScene alone = front_view(big);
  render_frame(r, alone, c, W, H, &alone_st);
  const Texture img = render_frame(r, scene, c, W, H, &both_st);
  EXPECT_GT(both_st.lines, alone_st.lines + 60) << "the small sphere's silhouette reaches the geometry stage";
  int outside = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (px(img, x, y) != kInk) continue;
      const double d = std::hypot(x + 0.5 - W / 2.0, y + 0.5 - H / 2.0);
      EXPECT_GE(d, R - 1.0) << "hidden line drawn at " << x << "," << y;
      if (d > R + 2.0) ++outside;
    }
  EXPECT_GT(outside, 40) << "the visible part of the small sphere's silhouette is drawn";
}

// Width in pixels, or scaled with the image: reference_height=240 gives the same
// drawing at 240 and 480 rows (twice the ink area at twice the size in each direction
// means 4x at twice the width), while plain line_width keeps 1 px lines.
TEST(Filters, OutlineWidthScalesWithTheImageOnRequest) {
  const Mesh m = sphere(128, 64);
  auto ink = [&](int size, const char* set) {
    FilterChain c = FilterChain::parse("diffuse+outlines");
    c.set("outlines.line_width=2");
    if (set) c.set(set);
    Renderer r(2);
    const Texture img = render_frame(r, front_view(m), c, size, size);
    int n = 0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) n += px(img, x, y) == kInk;
    return n;
  };
  const double fixed = double(ink(480, nullptr)) / ink(240, nullptr);
  const double scaled = double(ink(480, "outlines.reference_height=240")) / ink(240, "outlines.reference_height=240");
  EXPECT_NEAR(fixed, 2.0, 0.25);   // circumference doubles, width stays
  EXPECT_NEAR(scaled, 4.0, 0.5);   // and the width doubles too
}

// A model's colours (glTF base colour, COLOR_0) replace the filter's colour parameter,
// unless the frame is told to ignore them.
TEST(Filters, ModelColoursReplaceTheColourParameter) {
  Mesh m = sphere(48, 24);
  m.colors.assign(m.positions.size(), glm::vec3(0.0f, 1.0f, 0.0f));
  for (const char* name : {"diffuse", "toon", "rim", "gooch"}) {
    FilterChain c = FilterChain::parse(name);
    c.set(std::string(name) + ".diffuse=1,0,0");
    Renderer r(2);
    const glm::vec4 coloured = render_frame(r, front_view(m), c, 64, 64).read(36, 28);
    c.model_colors = false;
    const glm::vec4 plain = render_frame(r, front_view(m), c, 64, 64).read(36, 28);
    EXPECT_GT(coloured.g, coloured.r) << name;
    EXPECT_GT(plain.r, plain.g) << name;
  }
}

// The vertex buffer filled in blocks on a renderer's threads is the one filled on one:
// a mesh of several blocks, with and without its own colours and normals.
TEST(Filters, SurfaceVerticesOnThreadsAreTheSerialOnes) {
  Mesh m = sphere(400, 120);
  ASSERT_GT(m.positions.size(), 40000u);
  m.colors.resize(m.positions.size());
  for (size_t i = 0; i < m.colors.size(); ++i) m.colors[i] = glm::vec3(float(i % 7) / 7.0f, 0.5f, float(i % 3) / 3.0f);
  Renderer r(2);
  for (int variant = 0; variant < 2; ++variant) {
    if (variant == 1) m.normals.clear();  // the +z fallback
    std::vector<SurfaceAttribs<float>> serial, threaded;
    surface_vertices(m, variant == 0, glm::vec3(0.2f, 0.3f, 0.4f), serial);
    surface_vertices(m, variant == 0, glm::vec3(0.2f, 0.3f, 0.4f), threaded, &r);
    ASSERT_EQ(serial.size(), m.positions.size());
    ASSERT_EQ(threaded.size(), serial.size());
    EXPECT_EQ(std::memcmp(serial.data(), threaded.data(), serial.size() * sizeof(serial[0])), 0) << variant;
    EXPECT_EQ(threaded.back().position.x, m.positions.back().x);
  }
}

// What render_frame draws from, the mesh's own arrays (surface_arrays), holds the vertex
// buffer's values, bit for bit: with and without the model's colours, normals and uvs.
TEST(Filters, SurfaceArraysAreTheVertexBuffer) {
  Mesh m = sphere(60, 30);
  m.colors.resize(m.positions.size());
  for (size_t i = 0; i < m.colors.size(); ++i) m.colors[i] = glm::vec3(float(i % 7) / 7.0f, 0.5f, float(i % 3) / 3.0f);
  m.uvs.resize(m.positions.size());
  for (size_t i = 0; i < m.uvs.size(); ++i) m.uvs[i] = glm::vec2(float(i % 11) / 11.0f, -float(i % 5));
  for (int variant = 0; variant < 4; ++variant) {
    if (variant == 2) m.normals.clear();  // the +z fallback
    if (variant == 3) m.uvs.clear();      // the 0 fallback
    const bool own = variant % 2 == 0;
    std::vector<SurfaceAttribs<float>> buffer;
    surface_vertices(m, own, glm::vec3(0.2f, -0.0f, 0.4f), buffer);
    const VertexArrays<SurfaceAttribs<float>> va = surface_arrays(m, own, glm::vec3(0.2f, -0.0f, 0.4f));
    ASSERT_EQ(va.size(), buffer.size());
    size_t differ = 0;
    for (size_t v = 0; v < buffer.size(); ++v) {
      const SurfaceAttribs<float> a = va.vertex(v);
      differ += std::memcmp(&a, &buffer[v], sizeof(a)) != 0;
    }
    EXPECT_EQ(differ, 0u) << "variant " << variant;
    EXPECT_EQ(va.from_array(8), own) << "colour from the model's array";
  }
}

// Under an orthographic camera the silhouette of the unit sphere is its great circle: with
// ymag 2 its radius is a quarter of the image height. Facing uses +z, not the direction to
// a centre of projection (with the perspective rule the lines would fall inside).
TEST(Filters, OutlinesUnderAnOrthographicCamera) {
  const Mesh m = sphere(128, 64);
  const int W = 240, H = 240;
  FrameScene scene = front_view(m);
  scene.camera.orthographic = true;
  scene.camera.ortho_half_height = 2.0f;
  const double R = H / 4.0;
  FilterChain c = FilterChain::parse("diffuse+outlines");
  c.set("outlines.line_width=1");
  Renderer r(2);
  const Texture img = render_frame(r, scene, c, W, H);
  EXPECT_GT(ink_near_circle(img, R, 1.0), int(2.0 * 3.14159 * R * 0.7));
}

// A base colour texture reaches the surface filters (the BoxTextured logo: blue and green
// on grey), and --no-model-colors draws the filter's own colour instead.
TEST(Filters, BaseColourTextureIsDrawn) {
  const std::string file = std::string(CROSSHATCH_SOURCE_DIR) + "/../shared/models/BoxTextured/glTF/BoxTextured.gltf";
  if (!std::ifstream(file)) GTEST_SKIP() << "needs " << file << " (not in a user's clone)";
  const Mesh box = load_gltf(file).merged();
  FrameScene s;
  s.mesh = &box;
  s.camera = orbit_camera(box, 1.0f);
  Renderer r(2);
  for (const char* name : {"diffuse", "toon", "gooch"}) {
    FilterChain c = FilterChain::parse(name);
    c.set("toon.rim=false");  // a cube's side faces are all rim
    const Texture textured = render_frame(r, s, c, 128, 128);
    c.model_colors = false;
    const Texture plain = render_frame(r, s, c, 128, 128);
    int bluish = 0, greenish = 0, plain_bluish = 0, differ = 0;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const glm::vec4 t = textured.read(x, y), p = plain.read(x, y);
        bluish += t.b > t.r + 0.15f;
        greenish += t.g > std::max(t.r, t.b) + 0.03f;
        plain_bluish += p.b > p.r + 0.15f;
        differ += glm::length(t - p) > 0.1f;
      }
    EXPECT_GT(differ, 2000) << name;
    if (std::string(name) == "gooch") continue;  // its cool and warm tones tint everything
    EXPECT_GT(bluish, 200) << name;
    EXPECT_GT(greenish, 200) << name;
    EXPECT_EQ(plain_bluish, 0) << name;
  }
}

// Parameters: names, types and ranges are checked with one clear message.
TEST(Filters, ParametersParseAndRefuse) {
  FilterChain c = FilterChain::parse("toon+outlines+sobel");
  EXPECT_EQ(c.surface, "toon");
  EXPECT_TRUE(c.outlines);
  c.set("toon.num_divisions=7");
  EXPECT_EQ(c.toon.num_divisions, 7);
  c.set("gooch.coolColor=0.1,0.2,0.3");
  EXPECT_EQ(c.gooch.coolColor, glm::vec3(0.1f, 0.2f, 0.3f));
  c.set("sobel.source=normal");
  EXPECT_EQ(c.sobel.source, 1);
  for (const char* bad : {"toon.num_divisions=0", "toon.num_divisions=2.5", "toon.nope=1", "nofilter.x=1",
                          "toon.shininess=abc", "gooch.coolColor=1,2", "gooch.coolColor=0,0,2", "sobel.source=edges",
                          "toon.rim=maybe", "toon", "toon.num_divisions"}) {
    EXPECT_THROW(c.set(bad), Error) << bad;
  }
  EXPECT_THROW(FilterChain::parse("toon+gooch"), Error);
  EXPECT_THROW(FilterChain::parse("toon+toon"), Error);
  EXPECT_THROW(FilterChain::parse("watercolor"), Error);
  EXPECT_THROW(FilterChain::parse(""), Error);
}

std::vector<std::string> every_chain() {
  std::vector<std::string> v = {"diffuse", "toon", "rim", "gooch", "hatching", "diffuse+outlines",
                                "diffuse+sobel", "diffuse+pixelation", "toon+outlines", "gooch+sobel",
                                "hatching+outlines"};
  return v;
}

FilterChain chain_for(const std::string& name) {
  FilterChain c = FilterChain::parse(name);
  if (name == "gooch+sobel") c.set("sobel.source=normal");
  return c;
}

// Every filter gives the same bytes on 1, 2 and 16 threads, and on the scalar path.
TEST(Filters, EveryFilterIsDeterministicAcrossThreads) {
  const Mesh m = make_teapot(6);
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 4.0f / 3.0f);
  for (const std::string& name : every_chain()) {
    uint64_t ref = 0;
    for (int threads : {1, 2, 16}) {
      Renderer r(threads);
      FilterChain c = chain_for(name);
      const uint64_t h = fnv1a(render_frame(r, s, c, 160, 120));
      if (threads == 1) ref = h;
      EXPECT_EQ(h, ref) << name << " on " << threads << " threads";
    }
    Renderer r(2);
    r.set_shading_path(ShadingPath::scalar);
    FilterChain c = chain_for(name);
    EXPECT_EQ(fnv1a(render_frame(r, s, c, 160, 120)), ref) << name << " on the scalar path";
  }
}

// The highlight's exponent is a float parameter: a shininess that is not a whole number
// changes the image (the fast path once took pow's integer overload for it, truncating
// 32.5 to 32, while the reference path did not), and both paths give the same bytes for
// whole and fractional exponents.
TEST(Filters, FractionalShininessIsNotTruncated) {
  const Mesh m = make_teapot(6);
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 4.0f / 3.0f);
  for (const char* name : {"toon", "gooch"}) {
    uint64_t h[2][2] = {};  // [shininess 32, 32.5][fast, reference path]
    for (int e = 0; e < 2; ++e) {
      for (int path = 0; path < 2; ++path) {
        Renderer r(2);
        if (path == 1) r.set_shading_path(ShadingPath::scalar);
        FilterChain c = FilterChain::parse(name);
        c.set(std::string(name) + (e == 0 ? ".shininess=32" : ".shininess=32.5"));
        h[e][path] = fnv1a(render_frame(r, s, c, 160, 120));
      }
      EXPECT_EQ(h[e][0], h[e][1]) << name << (e == 0 ? " shininess 32" : " shininess 32.5") << ": the two paths";
    }
    EXPECT_NE(h[0][0], h[1][0]) << name << ": shininess 32.5 draws as 32";
  }
}

// Hatching samples textures, so its fast path shades the quads of partly covered blocks in
// batches (raster.h QuadBatch): it shades fewer groups of 16 lanes than the reference
// path's blocks, with the same bytes, on a teapot small enough that most blocks are
// edge blocks. (A batch that took a lane's inputs from the wrong quad, or wrote a slot to
// the wrong pixels, changes the bytes.)
TEST(Filters, QuadBatchesShadeFewerGroupsWithTheSameBytes) {
  const Mesh m = make_teapot(6);
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 4.0f / 3.0f);
  uint64_t hash[2] = {}, blocks[2] = {};
  for (int path = 0; path < 2; ++path) {
    Renderer r(2);
    if (path == 1) r.set_shading_path(ShadingPath::scalar);
    FilterChain c = chain_for("hatching");
    FrameStats st;
    hash[path] = fnv1a(render_frame(r, s, c, 160, 120, &st));
    for (const FrameStats::Pass& p : st.pass_stats) blocks[path] += p.draw.blocks;
  }
  EXPECT_EQ(hash[0], hash[1]);
  EXPECT_GT(blocks[1], 0u);
  EXPECT_LT(blocks[0] * 10, blocks[1] * 9) << "no quads were batched: " << blocks[0] << " groups against "
                                           << blocks[1] << " blocks";
}

// A FrameCache hands back targets holding the last frame's texels: every chain, in turn
// through one cache (twice round, at two sizes), gives the bytes of a fresh frame.
TEST(Filters, CachedBuffersGiveTheSameBytesAsFreshOnes) {
  const Mesh m = make_teapot(6), other = sphere(32, 16);
  FrameCache cache;
  Renderer r(2);
  for (int round = 0; round < 2; ++round)
    for (const std::string& name : every_chain())
      for (auto [mesh, w] : {std::pair{&m, 160}, std::pair{&other, 96}, std::pair{&m, 96}}) {
        FrameScene s;
        s.mesh = mesh;
        s.camera = orbit_camera(*mesh, float(w) / 120.0f);
        FilterChain a = chain_for(name), b = chain_for(name);
        const uint64_t fresh = fnv1a(render_frame(r, s, a, w, 120));
        Texture cached = render_frame(r, s, b, w, 120, nullptr, &cache);
        EXPECT_EQ(fnv1a(cached), fresh) << name << " round " << round << " width " << w;
        cache.recycle(std::move(cached));
      }
}

// Golden images by hash (the pipeline is exact): every filter on the teapot and on two
// shared models (Suzanne: creases and smooth areas; the Duck: an organic mesh with
// uvs), 320x240. The hashes are in tests/npr/golden.txt as
// "SCENE/CHAIN HASH". Regenerate after an intended change with
//   CROSSHATCH_UPDATE_GOLDEN=1 build/tests/crosshatch_tests --gtest_filter='Filters.Golden*'
// (each test rewrites its own lines); review the images with `crosshatch render --all`.
const std::string kGoldenPath = std::string(CROSSHATCH_SOURCE_DIR) + "/tests/npr/golden.txt";

std::map<std::string, std::string> read_golden() {
  std::map<std::string, std::string> want;
  std::ifstream in(kGoldenPath);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string k, v;
    ls >> k >> v;
    want[k] = v;
  }
  return want;
}

void check_golden(const std::string& scene_name, const Mesh& m) {
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 320.0f / 240.0f);
  Renderer r(2);
  std::map<std::string, std::string> got;
  for (const std::string& name : every_chain()) {
    FilterChain c = chain_for(name);
    char hex[17];
    std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(fnv1a(render_frame(r, s, c, 320, 240))));
    got[scene_name + "/" + name] = hex;
  }
  std::map<std::string, std::string> want = read_golden();
  if (std::getenv("CROSSHATCH_UPDATE_GOLDEN")) {
    for (auto it = want.begin(); it != want.end();) it = it->first.rfind(scene_name + "/", 0) == 0 ? want.erase(it) : std::next(it);
    want.insert(got.begin(), got.end());
    std::ofstream out(kGoldenPath);
    out << "# FNV-1a of the RGBA8 bytes of each filter on each scene, 320x240 (test_filters.cpp)\n";
    for (const auto& [k, v] : want) out << k << " " << v << "\n";
    GTEST_SKIP() << "rewrote the " << scene_name << " lines of " << kGoldenPath;
  }
  ASSERT_FALSE(want.empty()) << "missing " << kGoldenPath << " (run with CROSSHATCH_UPDATE_GOLDEN=1 to create it)";
  for (const auto& [k, v] : got) EXPECT_EQ(v, want[k]) << k;
}

TEST(Filters, GoldenHashesOnTheTeapot) { check_golden("teapot", make_teapot()); }

const std::string kSharedModels = std::string(CROSSHATCH_SOURCE_DIR) + "/../shared/models/";

Mesh shared_model(const std::string& rel) {
  Mesh m = load_gltf(kSharedModels + rel).merged();
  if (m.normals.empty()) generate_smooth_normals(m);
  return m;
}

#define REQUIRE_SHARED_MODEL(rel)                                                          \
  if (!std::ifstream(kSharedModels + rel)) GTEST_SKIP() << "needs " << kSharedModels << rel << " (not in a user's clone)"

TEST(Filters, GoldenHashesOnSuzanne) {
  REQUIRE_SHARED_MODEL("Suzanne/glTF/Suzanne.gltf");
  check_golden("Suzanne", shared_model("Suzanne/glTF/Suzanne.gltf"));
}

TEST(Filters, GoldenHashesOnTheDuck) {
  REQUIRE_SHARED_MODEL("Duck/glTF/Duck.gltf");
  check_golden("Duck", shared_model("Duck/glTF/Duck.gltf"));
}

// The per-pass counters (render --stats) add up to the frame's totals and name every pass.
TEST(Filters, PassStatsAddUpToTheFrame) {
  const Mesh m = make_teapot(4);
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 160.0f / 120.0f);
  Renderer r(2);
  FilterChain c = FilterChain::parse("toon+outlines+sobel+pixelation");
  c.set("sobel.source=normal");
  FrameStats st;
  render_frame(r, s, c, 160, 120, &st);
  std::vector<std::string> names;
  uint64_t fragments = 0, emitted = 0;
  for (const FrameStats::Pass& p : st.pass_stats) {
    names.push_back(p.name);
    fragments += p.draw.fragments;
    if (p.name == "outlines") emitted = p.draw.primitives_out;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"toon", "outlines", "gbuffer", "sobel", "pixelation mean", "pixelation upscale"}));
  EXPECT_EQ(fragments, st.fragments);
  EXPECT_EQ(emitted, st.lines);
  EXPECT_EQ(int(st.pass_stats.size()), st.passes);
  EXPECT_EQ(st.pass_stats[3].draw.fragments, 160u * 120u);  // a post pass shades every pixel once
}

}  // namespace
}  // namespace xh

namespace xh {
namespace {

// Sobel's fast path reads each block's 6x6 texels once and sums the kernels separably
// (sobel.h); the scalar path runs the GLSL expression over nine texelFetch calls. Both
// must give the same floats on every source, with and without the overlay, inside the
// image and along its edges (70x37: blocks cut by the right and top edges), on random
// texels: an rgba32f target shows any difference in the last bit.
// The second image is flat with sparse specks (one byte of a texel changed): most
// windows are one value, where the fast path skips the sums (PackedWindow3x3::uniform),
// and many differ from it in a single byte at every place in the window.
class SobelFastPath : public ::testing::TestWithParam<bool> {};
TEST_P(SobelFastPath, SeparableSumsMatchTheNineFetchKernel) {
  const bool specks = GetParam();
  constexpr int W = 70, H = 37;
  Texture color(Format::rgba8, W, H), gbuf(Format::rgba32f, W, H);
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      uint32_t c = uint32_t(rng());
      if (specks) c = rng() % 24 ? 0xFF9C6E3Bu : 0xFF9C6E3Bu ^ (uint32_t(1 + rng() % 255) << (8 * (rng() % 4)));
      color.texels<uint32_t>()[y * color.pitch() + x] = c;
      for (int c4 = 0; c4 < 4; ++c4) gbuf.texels<float>()[(y * gbuf.pitch() + x) * 4 + c4] = u(rng);
    }
  const MipTexture cv = MipTexture::view(color), gv = MipTexture::view(gbuf);
  Renderer r(2);
  int inked = 0;
  for (int source = 0; source < 3; ++source)
    for (bool overlay : {true, false}) {
      Sobel prog;
      prog.source = source;
      prog.overlay = overlay;
      prog.threshold = 1.0f;
      prog.image = Sampler2D{&cv, {}};
      prog.gbuffer = Sampler2D{&gv, {}};
      DrawState ps;
      ps.viewport = {0, 0, W, H};
      ps.textures = {&color, &gbuf};
      Texture fast(Format::rgba32f, W, H), ref(Format::rgba32f, W, H);
      Framebuffer fb;
      fb.color[0] = &fast;
      r.set_shading_path(ShadingPath::simd);
      r.post(ps, fb, prog);
      fb.color[0] = &ref;
      r.set_shading_path(ShadingPath::scalar);
      r.post(ps, fb, prog);
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          const glm::vec4 a = fast.read(x, y), b = ref.read(x, y);
          ASSERT_EQ(std::memcmp(&a, &b, sizeof(a)), 0)
              << "source " << source << (overlay ? " overlay" : "") << " at " << x << "," << y << ": " << a.x << " "
              << b.x;
          if (overlay && a == glm::vec4(0.0f, 0.0f, 0.0f, 1.0f)) ++inked;
        }
    }
  EXPECT_GT(inked, 0) << "the threshold inked nothing: the overlay went untested";
}
INSTANTIATE_TEST_SUITE_P(Filters, SobelFastPath, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? "FlatWithSpecks" : "RandomTexels"; });

// Sobel::prepare's threshold_dot: step(threshold, length(sobel)) must ink exactly where
// step(threshold_dot, dot(sobel, sobel)) does, for every dot product d >= 0, so it is
// checked at the bound and 3000 floats either side of it, at 0, the largest float, +inf
// and NaN, and at random d; over the parameter's range, the values that are awkward for
// a square (denormals, zero, exact squares) and out of it (negative, +inf, NaN). Where
// threshold * threshold is not the bound, that product would have inked wrongly.
TEST(Filters, SobelThresholdOnTheDotProductInksWhereTheLengthDoes) {
  std::mt19937 rng(23);
  std::vector<float> thresholds = {0.0f, 0.4f, 1.0f, 16.0f, 0.5f, 3.0f, 1e-45f, 1e-38f, 1e-20f,
                                   -1.0f, INFINITY, std::nanf("")};
  std::uniform_real_distribution<float> t16(0.0f, 16.0f);
  for (int i = 0; i < 300; ++i) thresholds.push_back(t16(rng));
  std::uniform_int_distribution<uint32_t> any_positive(0, 0x7F800000u);
  int product_wrong = 0;
  for (const float t : thresholds) {
    Sobel s;
    s.threshold = t;
    s.prepare();
    const float b = s.threshold_dot;
    std::vector<float> ds = {0.0f, FLT_MAX, INFINITY, std::nanf(""), t * t};
    if (b == b && b >= 0.0f) {
      const uint32_t bits = std::bit_cast<uint32_t>(b);
      for (uint32_t k = 0; k <= 3000; ++k) {
        if (bits >= k) ds.push_back(std::bit_cast<float>(bits - k));
        if (bits + k <= 0x7F800000u) ds.push_back(std::bit_cast<float>(bits + k));
      }
    }
    for (int i = 0; i < 2000; ++i) ds.push_back(std::bit_cast<float>(any_positive(rng)));
    for (const float d : ds) {
      const bool by_length = !(std::sqrt(d) < t), by_dot = !(d < b);  // step's 1: x < edge is false
      ASSERT_EQ(by_length, by_dot) << "threshold " << t << " (bound " << b << "), dot " << d;
      if (t == t && t * t >= 0.0f && !(std::sqrt(d) < t) != !(d < t * t)) ++product_wrong;
    }
  }
  EXPECT_GT(product_wrong, 0) << "threshold * threshold always agreed: the test never met a case it would get wrong";
}

}  // namespace
}  // namespace xh
