// The GL path against the CPU pipeline (issue 8): the GLSL twins are all built in, every
// parameter reaches both backends, and every filter agrees within its stated tolerance
// (npr/compare.cpp) on the teapot and on shared models. Where the build has no GL path, or
// no OpenGL 4.5 context can be made, the GL tests report skipped and say why.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "io/gltf.h"
#include "io/teapot.h"
#include "io/torus.h"
#include "npr/compare.h"
#include "npr/frame.h"
#include "rasterizer/error.h"
#if CROSSHATCH_HAS_GL
#include "npr/gl/gl_frame.h"
#include "npr/gl/glsl_sources.h"
#endif

namespace xh {
namespace {

// ---- without GL: the comparison and the tolerance table ----

Texture solid(int w, int h, uint8_t v) {
  Texture t(Format::rgba8, w, h);
  t.clear(glm::vec4(float(v) / 255.0f, float(v) / 255.0f, float(v) / 255.0f, 1.0f));
  return t;
}

TEST(Compare, CountsDifferencesBySize) {
  Texture a = solid(40, 30, 100), b = solid(40, 30, 100);
  const ImageDiff same = diff_images(a, b);
  EXPECT_TRUE(std::isinf(same.psnr));
  EXPECT_EQ(same.differing, 0u);
  // One pixel one step off, one pixel 50 steps off in one channel.
  b.texels<uint8_t>()[0] = 101;
  b.texels<uint8_t>()[(5 * size_t(b.pitch()) + 7) * 4 + 2] = 150;
  const ImageDiff d = diff_images(a, b);
  EXPECT_EQ(d.differing, 2u);
  EXPECT_EQ(d.over_one, 1u);
  EXPECT_EQ(d.max_abs, 50);
  const double mse = (1.0 + 2500.0) / (3.0 * 40 * 30);
  EXPECT_NEAR(d.psnr, 10.0 * std::log10(255.0 * 255.0 / mse), 1e-9);
  // The difference image: blue for one step, red for more, grey where equal.
  EXPECT_EQ(d.image.texels<uint8_t>()[2], 255);
  EXPECT_EQ(d.image.texels<uint8_t>()[(5 * size_t(b.pitch()) + 7) * 4 + 0] > 128, true);
  EXPECT_THROW(diff_images(a, solid(40, 31, 100)), Error);
}

TEST(Compare, EveryFilterHasAToleranceWithAReason) {
  for (const std::string& f : filter_names()) {
    const GlTolerance t = gl_tolerance(f);
    // 40 dB is the aim; the rows under it are ink-against-paper pixels (compare.cpp).
    EXPECT_GE(t.min_psnr, f == "outlines" || f == "sobel" ? 30.0 : f == "pixelation" ? 20.0 : 40.0) << f;
    EXPECT_GT(t.reason.size(), 40u) << f;
  }
  // A chain takes the loosest of its filters' rows.
  EXPECT_EQ(gl_tolerance("hatching+outlines").max_over_one, gl_tolerance("hatching").max_over_one);
  EXPECT_THROW(gl_tolerance("diffuse+watercolor"), Error);
}

#if CROSSHATCH_HAS_GL

// One context for the whole suite (llvmpipe only: the tolerances are for it), or why not.
GlRenderer* gl(std::string* why) {
  static std::unique_ptr<GlRenderer> r;
  static std::string error;
  static bool tried = false;
  if (!tried) {
    tried = true;
    try {
      GlContextOptions o;
      o.software_only = true;
      r = std::make_unique<GlRenderer>(o);
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  *why = error;
  return r.get();
}
#define REQUIRE_GL()                                                                                   \
  std::string why_no_gl;                                                                               \
  GlRenderer* glr = gl(&why_no_gl);                                                                    \
  if (!glr) GTEST_SKIP() << "no OpenGL 4.5 context (install the Mesa packages of scripts/setup.sh): " << why_no_gl

TEST(Glsl, EveryFileOfNprGlslIsBuiltIn) {
  const std::filesystem::path dir = std::filesystem::path(CROSSHATCH_SOURCE_DIR) / "npr" / "glsl";
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".vert" && ext != ".geom" && ext != ".frag" && ext != ".glsl") continue;
    ++files;
    std::ifstream in(e.path());
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(glsl_source(e.path().filename().string()), text.str()) << e.path() << " is not the built-in copy (npr/CMakeLists.txt)";
  }
  EXPECT_EQ(size_t(files), glsl_sources().size());
}

TEST(Gl, HostParametersAreRealParameters) {
  FilterChain c;
  std::set<std::string> names;
  for (const FilterChain::NamedParam& p : c.params()) names.insert(p.filter + "." + p.ref.name);
  for (const GlHostParam& h : gl_host_params()) EXPECT_TRUE(names.count(h.name)) << h.name << " is not a parameter";
  // The uniforms declared for toon: every parameter but its colour attribute.
  const std::string u = glsl_param_uniforms("toon", c.toon.params());
  EXPECT_NE(u.find("uniform int num_divisions;"), std::string::npos);
  EXPECT_NE(u.find("uniform bool rim;"), std::string::npos);
  EXPECT_NE(u.find("uniform vec3 rimColor;"), std::string::npos);
  EXPECT_EQ(u.find("diffuse"), std::string::npos);
}

// For every parameter: a value other than its default, and the settings under which it
// shows (crease_angle only counts with creases on). A parameter missing here fails the
// test, so a new one must be seen to reach both backends.
struct Perturbation {
  std::string chain;
  std::vector<std::string> context;
  std::string value;
};
const std::map<std::string, Perturbation>& perturbations() {
  static const std::map<std::string, Perturbation> p = {
      {"diffuse.diffuse", {"diffuse", {}, "0.2,0.9,0.4"}},
      {"diffuse.ambient", {"diffuse", {}, "0.8"}},
      {"toon.diffuse", {"toon", {}, "0.2,0.9,0.4"}},
      {"toon.specular", {"toon", {}, "1,0,1"}},
      {"toon.shininess", {"toon", {}, "2"}},
      {"toon.num_divisions", {"toon", {}, "2"}},
      {"toon.rim", {"toon", {}, "false"}},
      {"toon.rimLight", {"toon", {}, "0.2"}},
      {"toon.rimColor", {"toon", {}, "0,1,0"}},
      {"rim.diffuse", {"rim", {}, "0.2,0.9,0.4"}},
      {"rim.ambient", {"rim", {}, "0.8"}},
      {"rim.rimLight", {"rim", {}, "0.2"}},
      {"rim.rimColor", {"rim", {}, "0,1,0"}},
      {"gooch.diffuse", {"gooch", {}, "0.2,0.9,0.4"}},
      {"gooch.coolColor", {"gooch", {}, "0,1,0"}},
      {"gooch.warmColor", {"gooch", {}, "1,0,1"}},
      {"gooch.alpha", {"gooch", {}, "1"}},
      {"gooch.beta", {"gooch", {}, "0"}},
      {"gooch.specular", {"gooch", {}, "1,0,1"}},
      {"gooch.shininess", {"gooch", {}, "2"}},
      {"hatching.coords", {"hatching", {}, "screen"}},
      {"hatching.uv_scale", {"hatching", {}, "1"}},
      {"hatching.screen_scale", {"hatching", {"hatching.coords=screen"}, "3"}},
      {"hatching.ambient", {"hatching", {}, "0.6"}},
      {"hatching.ink", {"hatching", {}, "1,0,0"}},
      {"hatching.paper", {"hatching", {}, "1,1,0"}},
      {"outlines.line_color", {"diffuse+outlines", {}, "1,0,0"}},
      {"outlines.line_width", {"diffuse+outlines", {}, "5"}},
      {"outlines.reference_height", {"diffuse+outlines", {}, "48"}},
      {"outlines.borders", {"diffuse+outlines", {}, "false"}},
      {"outlines.creases", {"diffuse+outlines", {}, "true"}},
      {"outlines.crease_angle", {"diffuse+outlines", {"outlines.creases=true"}, "10"}},
      {"sobel.source", {"diffuse+sobel", {}, "normal"}},
      {"sobel.threshold", {"diffuse+sobel", {}, "0.05"}},
      {"sobel.ink", {"diffuse+sobel", {}, "1,0,0"}},
      {"sobel.overlay", {"diffuse+sobel", {}, "false"}},
      {"pixelation.pixelSize", {"diffuse+pixelation", {}, "3"}},
      {"pixelation.anchored", {"diffuse+pixelation", {}, "true"}},
  };
  return p;
}

FrameScene teapot_scene(const Mesh& m, int w, int h) {
  FrameScene s;
  s.mesh = &m;
  s.camera = orbit_camera(m, float(w) / float(h));
  return s;
}

void expect_within_tolerance(const Texture& cpu, const Texture& glimg, const std::string& chain, const std::string& what) {
  const ImageDiff d = diff_images(cpu, glimg);
  const GlTolerance t = gl_tolerance(chain);
  EXPECT_GE(d.psnr, t.min_psnr) << what << ": " << d.summary();
  EXPECT_LE(d.over_one_fraction(), t.max_over_one) << what << ": " << d.summary();
}

TEST(Gl, EveryParameterReachesBothBackends) {
  REQUIRE_GL();
  const Mesh teapot = make_teapot(4);
  const int w = 128, h = 96;
  const FrameScene s = teapot_scene(teapot, w, h);
  Renderer r(2);
  FilterChain all;
  for (const FilterChain::NamedParam& p : all.params()) {
    const std::string q = p.filter + "." + p.ref.name;
    auto it = perturbations().find(q);
    ASSERT_NE(it, perturbations().end()) << q << " has no perturbation in test_gl.cpp: add one";
    const Perturbation& pt = it->second;
    FilterChain base = FilterChain::parse(pt.chain);
    for (const std::string& c : pt.context) base.set(c);
    FilterChain changed = base;
    changed.set(q + "=" + pt.value);
    const Texture cpu0 = render_frame(r, s, base, w, h), cpu1 = render_frame(r, s, changed, w, h);
    const Texture gl0 = glr->render_frame(s, base, w, h), gl1 = glr->render_frame(s, changed, w, h);
    EXPECT_NE(cpu0.bytes(), cpu1.bytes()) << q << "=" << pt.value << " does not change the CPU image";
    EXPECT_NE(gl0.bytes(), gl1.bytes()) << q << "=" << pt.value << " does not change the GL image";
    expect_within_tolerance(cpu1, gl1, changed.name(), q + "=" + pt.value);
    // The value GL holds is the CPU's.
    bool seen = false;
    for (const GlParamCheck& k : glr->check_params(changed)) {
      if (k.filter != p.filter || k.name != p.ref.name) continue;
      seen = true;
      if (k.host) continue;
      EXPECT_TRUE(k.active) << q << " is not an active uniform of the GL program";
      FilterChain::NamedParam cpu_side;
      for (const FilterChain::NamedParam& cp : changed.params()) {
        if (cp.filter == p.filter && std::string(cp.ref.name) == p.ref.name) cpu_side = cp;
      }
      EXPECT_EQ(k.gl_value, param_value(cpu_side.ref)) << q;
    }
    EXPECT_TRUE(seen) << q;
  }
}

// Every chain of render --all, with and without the options that change the passes.
std::vector<std::pair<std::string, std::vector<std::string>>> compared_chains() {
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  for (const std::string& f : filter_names()) {
    out.push_back({f == "outlines" || f == "sobel" || f == "pixelation" ? "diffuse+" + f : f, {}});
  }
  out.push_back({"toon+outlines", {}});
  out.push_back({"gooch+sobel", {}});
  out.push_back({"gooch+sobel", {"sobel.source=normal"}});
  out.push_back({"hatching+outlines", {}});
  out.push_back({"diffuse+sobel", {"sobel.source=depth", "sobel.threshold=0.1"}});
  out.push_back({"toon+outlines+sobel+pixelation", {"pixelation.anchored=true"}});
  out.push_back({"diffuse+outlines", {"outlines.creases=true", "outlines.line_width=1"}});
  return out;
}

void compare_all(const Mesh& m, const FrameScene& s, int w, int h, const std::string& scene_name) {
  std::string why;
  GlRenderer* glr = gl(&why);
  Renderer r(2);
  for (const auto& [name, sets] : compared_chains()) {
    FilterChain c = FilterChain::parse(name);
    for (const std::string& a : sets) c.set(a);
    const Texture cpu = render_frame(r, s, c, w, h);
    const Texture glimg = glr->render_frame(s, c, w, h);
    std::string what = scene_name + " " + name;
    for (const std::string& a : sets) what += " " + a;
    expect_within_tolerance(cpu, glimg, name, what);
  }
  (void)m;
}

TEST(Gl, MatchesTheCpuOnTheTeapot) {
  REQUIRE_GL();
  const Mesh m = make_teapot();
  compare_all(m, teapot_scene(m, 400, 300), 400, 300, "teapot");
  // Culling, an orthographic camera, no model colours.
  FrameScene s = teapot_scene(m, 400, 300);
  s.camera.orthographic = true;
  s.camera.ortho_half_height = 3.0f;
  compare_all(m, s, 400, 300, "teapot (orthographic)");
}

TEST(Gl, MatchesTheCpuOnTheBenchmarkTorus) {
  REQUIRE_GL();
  const Mesh m = make_torus(60, 50);
  compare_all(m, torus_benchmark_scene(m), 480, 270, "torus");
}

const std::string kSharedModels = std::string(CROSSHATCH_SOURCE_DIR) + "/../shared/models/";

void compare_shared(const std::string& rel) {
  const GltfScene g = load_gltf(kSharedModels + rel);
  Mesh m = g.merged();
  if (m.normals.empty()) generate_normals(m, 60.0f);
  FrameScene s;
  s.mesh = &m;
  s.camera = g.cameras.empty() ? orbit_camera(m, 400.0f / 300.0f) : gltf_camera(g.cameras[0], m);
  compare_all(m, s, 400, 300, rel);
}

#define REQUIRE_SHARED_MODEL(rel) \
  if (!std::ifstream(kSharedModels + rel)) GTEST_SKIP() << "needs " << kSharedModels << rel << " (not in a user's clone)"

TEST(Gl, MatchesTheCpuOnTheDuck) {  // textured, with its own camera
  REQUIRE_GL();
  REQUIRE_SHARED_MODEL("Duck/glTF/Duck.gltf");
  compare_shared("Duck/glTF/Duck.gltf");
}

TEST(Gl, MatchesTheCpuOnSuzanne) {
  REQUIRE_GL();
  REQUIRE_SHARED_MODEL("Suzanne/glTF/Suzanne.gltf");
  compare_shared("Suzanne/glTF/Suzanne.gltf");
}

TEST(Gl, MatchesTheCpuOnBoxTextured) {  // a texture over large flat faces
  REQUIRE_GL();
  REQUIRE_SHARED_MODEL("BoxTextured/glTF/BoxTextured.gltf");
  compare_shared("BoxTextured/glTF/BoxTextured.gltf");
}

TEST(Gl, RefusesSizesOverTheDriversLimit) {
  REQUIRE_GL();
  const Mesh m = make_teapot(2);
  const FrameScene s = teapot_scene(m, 1, 1);
  FilterChain c;
  EXPECT_THROW(glr->render_frame(s, c, 40000, 8), Error);
  EXPECT_THROW(glr->render_frame(s, c, 0, 8), Error);
  // And keeps working after a refusal.
  EXPECT_EQ(glr->render_frame(s, c, 16, 8).width(), 16);
}

TEST(Gl, SameBytesFrameAfterFrame) {
  REQUIRE_GL();
  const Mesh a = make_teapot(3), b = make_torus(20, 10);
  FilterChain c = FilterChain::parse("toon+outlines+sobel");
  const Texture first = glr->render_frame(teapot_scene(a, 96, 64), c, 96, 64);
  glr->render_frame(teapot_scene(b, 64, 64), c, 64, 64);  // another mesh and size between
  EXPECT_EQ(glr->render_frame(teapot_scene(a, 96, 64), c, 96, 64).bytes(), first.bytes());
}

// With a cache the image is read back into a kept one (as bench does): every pixel is
// overwritten, whatever the kept image held, and an image of another size is not reused.
TEST(Gl, ReadsBackIntoAKeptImage) {
  REQUIRE_GL();
  const Mesh a = make_teapot(3);
  FilterChain c = FilterChain::parse("toon+outlines");
  const FrameScene s = teapot_scene(a, 96, 64);
  const Texture fresh = glr->render_frame(s, c, 96, 64);
  FrameCache cache;
  Texture kept(Format::rgba8, 96, 64);
  kept.clear(glm::vec4(0.25f, 0.5f, 0.75f, 0.0f));  // what the read-back must overwrite
  const std::byte* storage = kept.data();
  cache.recycle(std::move(kept));
  cache.recycle(Texture(Format::rgba8, 64, 64));
  const Texture image = glr->render_frame(s, c, 96, 64, nullptr, &cache);
  EXPECT_EQ(image.data(), storage) << "the kept image was not reused";
  EXPECT_EQ(image.bytes(), fresh.bytes());
}

// The GL path uploads the vertex buffer only when what it is made of changes: a mesh
// changed in place (the same object) is uploaded again, and draws as a fresh copy of it.
TEST(Gl, AMeshChangedInPlaceIsUploadedAgain) {
  REQUIRE_GL();
  Mesh a = make_teapot(3);
  const Mesh other = make_torus(20, 10);
  FilterChain c = FilterChain::parse("toon");
  const FrameScene s = teapot_scene(a, 96, 64);
  const Texture before = glr->render_frame(s, c, 96, 64);
  for (glm::vec3& p : a.positions) p *= 0.7f;
  const Texture after = glr->render_frame(s, c, 96, 64);
  EXPECT_NE(after.bytes(), before.bytes()) << "the old vertex buffer was drawn";
  Mesh copy = a;
  FrameScene fresh = s;
  fresh.mesh = &copy;
  glr->render_frame(teapot_scene(other, 64, 64), c, 64, 64);  // another mesh between
  EXPECT_EQ(glr->render_frame(fresh, c, 96, 64).bytes(), after.bytes());
  // The surface colour is part of the buffer too.
  c.set("toon.diffuse=0.9,0.2,0.1");
  EXPECT_NE(glr->render_frame(s, c, 96, 64).bytes(), after.bytes()) << "the old colour was drawn";
}

#else

TEST(Gl, Skipped) { GTEST_SKIP() << "this build has no GL path (EGL and OpenGL were not found when it was configured)"; }

#endif

}  // namespace
}  // namespace xh
