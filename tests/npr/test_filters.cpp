// The filters of issue 6: a property per filter (what the seed's formula promises),
// parameters that parse and refuse, every filter deterministic across thread counts, and
// golden hashes of every filter on the built-in teapot.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "io/teapot.h"
#include "npr/frame.h"
#include "npr/tonal_art_map.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

// A UV sphere of radius 1 with exact normals.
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
      m.indices.insert(m.indices.end(), {a, c, b, b, c, d});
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

// Golden images by hash (the pipeline is exact): every filter on the teapot, 320x240.
// Regenerate after an intended change with CROSSHATCH_UPDATE_GOLDEN=1 (it rewrites
// tests/npr/golden_teapot.txt; review the images with `crosshatch render --all`).
TEST(Filters, GoldenHashesOnTheTeapot) {
  const std::string path = std::string(CROSSHATCH_SOURCE_DIR) + "/tests/npr/golden_teapot.txt";
  const Mesh m = make_teapot();
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, 320.0f / 240.0f);
  Renderer r(2);
  std::map<std::string, std::string> got;
  for (const std::string& name : every_chain()) {
    FilterChain c = chain_for(name);
    char hex[17];
    std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(fnv1a(render_frame(r, s, c, 320, 240))));
    got[name] = hex;
  }
  if (std::getenv("CROSSHATCH_UPDATE_GOLDEN")) {
    std::ofstream out(path);
    out << "# FNV-1a of the RGBA8 bytes of each filter on the teapot, 320x240 (test_filters.cpp)\n";
    for (const auto& [k, v] : got) out << k << " " << v << "\n";
    GTEST_SKIP() << "rewrote " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing " << path << " (run with CROSSHATCH_UPDATE_GOLDEN=1 to create it)";
  std::map<std::string, std::string> want;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string k, v;
    ls >> k >> v;
    want[k] = v;
  }
  for (const auto& [k, v] : got) EXPECT_EQ(v, want[k]) << k;
  EXPECT_EQ(want.size(), got.size());
}

}  // namespace
}  // namespace xh
