// Pixel packing (raster.h PixelPack): on the fast path, a program without derivatives
// shades the covered pixels of partly covered blocks of successive triangles together,
// 16 lanes of up to 16 triangles. Each lane must see its own triangle's inputs (varyings,
// depth, gl_FrontFacing, gl_PrimitiveID), and every pixel its fragments in primitive
// order; the reference path shades one triangle's block at a time, so the two paths
// giving the same bytes on order-dependent work is the test. Programs with derivatives
// batch the partly covered quads of one triangle four at a time instead (QuadBatch): the
// same test, with the derivatives in the outputs.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// Colour (halved on back faces) to output 0 and an rgba32f output 2, blended; the
// primitive and its facing to output 1 (R32UI): 2 gl_PrimitiveID + 1 for front faces.
struct PackProbe : ColorProgram {  // ColorProgram's vertex stage
  static constexpr int outputs = 3;
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 3>& out) const {
    const T k = select(gl.gl_FrontFacing, T(1.0f), T(0.5f));
    out.color[0] = tvec4<T>(in.color.x * k, in.color.y * k, in.color.z * gl.gl_FragCoord.z, in.color.w);
    out.ucolor[1] = gl.gl_PrimitiveID * 2 + select(gl.gl_FrontFacing, int_t<T>(1), int_t<T>(0));
    out.color[2] = tvec4<T>(in.color.x, gl.gl_FragCoord.w, gl.gl_FragCoord.x * 0.001f, in.color.w);
  }
};
using ProbeVertex = ColorVertex;

// PackProbe's outputs, with the varyings' fine derivatives in them: each quad must see its
// own triangle's neighbours (helper lanes included).
struct QuadProbe : ColorProgram {
  static constexpr int outputs = 3;
  static constexpr bool uses_derivatives = true;
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 3>& out) const {
    const T k = select(gl.gl_FrontFacing, T(1.0f), T(0.5f));
    const tvec4<T> dx = gl.dFdx.color, dy = gl.dFdy.color;
    out.color[0] = tvec4<T>(in.color.x * k + abs(dx.x) * 8.0f, in.color.y + abs(dy.y) * 8.0f,
                            in.color.z * gl.gl_FragCoord.z, in.color.w);
    out.ucolor[1] = gl.gl_PrimitiveID * 2 + select(gl.gl_FrontFacing, int_t<T>(1), int_t<T>(0));
    out.color[2] = tvec4<T>(dx.x + dy.z, dy.x - dx.w, gl.gl_FragCoord.w, in.color.w);
  }
};

// Small triangles of both windings crowded into a 100x80 target, at random depths: most
// pixels are covered many times, by triangles a few pixels across. With `mixed`, one in
// three is some ten pixels across: whole blocks among the small ones' partial ones.
std::vector<ProbeVertex> crowd(int n, bool mixed) {
  std::mt19937 rng(20261222);
  std::uniform_real_distribution<float> pos(-0.95f, 0.95f), off(-0.05f, 0.05f), z(-0.9f, 0.9f), c(0.0f, 1.0f);
  std::vector<ProbeVertex> v;
  for (int i = 0; i < n; ++i) {
    const float x = pos(rng), y = pos(rng), size = mixed && i % 3 == 2 ? 4.0f : 1.0f;
    for (int k = 0; k < 3; ++k) {
      ProbeVertex p;
      const float w = 1.0f + 0.5f * c(rng);  // perspective: the varyings' weights differ per lane
      p.position = tvec4<float>((x + size * off(rng)) * w, (y + size * off(rng)) * w, z(rng) * w, w);
      p.color = tvec4<float>(c(rng), c(rng), c(rng), 0.25f + 0.5f * c(rng));
      v.push_back(p);
    }
  }
  return v;
}

// The probes' targets, cleared: colour (to `background`), ids, an rgba32f output and depth.
struct Targets {
  Texture color, ids, hdr, depth;
  Framebuffer fb;
  Targets(int w, int h, glm::vec4 background)
      : color(Format::rgba8, w, h), ids(Format::r32ui, w, h), hdr(Format::rgba32f, w, h), depth(Format::depth32f, w, h) {
    color.clear(background);
    ids.clear_uint(0);
    hdr.clear(glm::vec4(0.0f));
    depth.clear_depth(1.0f);
    fb.color[0] = &color;
    fb.color[1] = &ids;
    fb.color[2] = &hdr;
    fb.depth = &depth;
  }
};

struct Result {
  uint64_t color = 0, ids = 0, hdr = 0, depth = 0;
  DrawStats stats;
  int lit = 0;  // pixels with an id
};

// `masked_from`: the triangles from this vertex on are drawn in a second draw with depth
// writes off (glDepthMask(GL_FALSE)), tested against what the first wrote.
template <class Probe>
Result run(int threads, ShadingPath path, Isa isa, const std::vector<ProbeVertex>& v, size_t masked_from = SIZE_MAX) {
  const int w = 100, h = 80;
  Renderer r(threads);
  r.set_shading_path(path);
  r.set_isa(isa);
  Targets t(w, h, glm::vec4(0.2f, 0.4f, 0.6f, 1.0f));
  const Texture &color = t.color, &ids = t.ids, &hdr = t.hdr, &depth = t.depth;
  DrawState s;
  s.viewport = {0, 0, w, h};
  s.depth_test = true;
  s.depth_func = CompareFunc::lequal;
  s.blend[0] = BlendState::alpha();  // order-dependent: over is not commutative
  s.blend[2] = BlendState::alpha();
  if (masked_from >= v.size()) {
    draw(r, s, t.fb, Probe{}, v);
  } else {
    const auto from = v.begin() + static_cast<std::ptrdiff_t>(masked_from);
    draw(r, s, t.fb, Probe{}, std::vector<ProbeVertex>(v.begin(), from));
    s.depth_write = false;
    draw(r, s, t.fb, Probe{}, std::vector<ProbeVertex>(from, v.end()));
  }
  Result res{hash(color), hash(ids), hash(hdr), hash(depth), r.last_draw(), 0};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) res.lit += ids.texels<uint32_t>()[size_t(y) * ids.pitch() + x] != 0;
  return res;
}

// The fast path against the reference path, on 1, 2 and 16 threads and both builds;
// `fewer`: at most this share of the reference path's blocks are shaded groups.
template <class Probe> void expect_reference_bytes(bool mixed, double fewer) {
  const std::vector<ProbeVertex> v = crowd(30000, mixed);
  const Result ref = run<Probe>(1, ShadingPath::scalar, Isa::generic, v);
  // The work is what the test needs: mostly partial blocks, pixels drawn over many times.
  ASSERT_GT(ref.lit, 6000);
  ASSERT_GT(ref.stats.fragments_written, 2u * ref.lit) << "too little overdraw to test the order";
  ASSERT_GT(ref.stats.early_depth_rejects, 0u);
  for (Isa isa : {Isa::generic, Isa::automatic}) {
    for (int threads : {1, 2, 16}) {
      const Result fast = run<Probe>(threads, ShadingPath::simd, isa, v);
      const std::string what = std::string(mixed ? "mixed sizes, " : "small, ") +
                               (isa == Isa::generic ? "generic" : "automatic") + " build, " +
                               std::to_string(threads) + " threads";
      EXPECT_EQ(fast.color, ref.color) << what << ": the blended rgba8 output";
      EXPECT_EQ(fast.ids, ref.ids) << what << ": gl_PrimitiveID and gl_FrontFacing";
      EXPECT_EQ(fast.hdr, ref.hdr) << what << ": the blended rgba32f output";
      EXPECT_EQ(fast.depth, ref.depth) << what;
      EXPECT_EQ(fast.stats.fragments, ref.stats.fragments) << what;
      EXPECT_EQ(fast.stats.helper_fragments, ref.stats.helper_fragments) << what;
      EXPECT_EQ(fast.stats.early_depth_rejects, ref.stats.early_depth_rejects) << what;
      EXPECT_EQ(fast.stats.fragments_written, ref.stats.fragments_written) << what;
      // Packed: far fewer groups of 16 lanes than the reference path's blocks.
      EXPECT_LT(double(fast.stats.blocks), fewer * double(ref.stats.blocks))
          << what << ": " << fast.stats.blocks << " groups against " << ref.stats.blocks << " blocks";
    }
  }
}

TEST(PixelPacking, CrowdedSmallTrianglesGiveTheReferenceBytes) {
  expect_reference_bytes<PackProbe>(false, 1.0 / 3.0);
  expect_reference_bytes<PackProbe>(true, 0.5);
}
// A draw with depth writes off (GL 4.5 §17.4.2, DepthMask) still tests against the depth
// buffer and must leave it as it was, where the fast path tests blocks before packing
// their pixels: the first 20000 triangles with depth writes, the last 10000 without,
// against the reference path.
TEST(PixelPacking, DepthMaskedDrawOfManyPrimitivesGivesTheReferenceBytes) {
  const std::vector<ProbeVertex> v = crowd(30000, true);
  const size_t split = 3 * 20000;
  const Result ref = run<PackProbe>(1, ShadingPath::scalar, Isa::generic, v, split);
  const Result unmasked = run<PackProbe>(1, ShadingPath::scalar, Isa::generic, v);
  ASSERT_NE(ref.depth, unmasked.depth) << "the masked draw's triangles would have written depth";
  ASSERT_GT(ref.stats.early_depth_rejects, 0u) << "the masked draw is tested against the first";
  for (Isa isa : {Isa::generic, Isa::automatic}) {
    for (int threads : {1, 2}) {
      const Result fast = run<PackProbe>(threads, ShadingPath::simd, isa, v, split);
      const std::string what = std::string(isa == Isa::generic ? "generic" : "automatic") + " build, " +
                               std::to_string(threads) + " threads";
      EXPECT_EQ(fast.depth, ref.depth) << what << ": the first draw's depth, unchanged by the second";
      EXPECT_EQ(fast.color, ref.color) << what;
      EXPECT_EQ(fast.ids, ref.ids) << what;
      EXPECT_EQ(fast.hdr, ref.hdr) << what;
      EXPECT_EQ(fast.stats.early_depth_rejects, ref.stats.early_depth_rejects) << what;
      EXPECT_LT(fast.stats.blocks, ref.stats.blocks) << what << ": the pixels were packed";
    }
  }
}

// A program that declares its fragment stage costly packs the pixels of tiles with fewer
// primitives too (raster.h kPackTileMinCostly): here 400 small triangles, under 256 in each
// of the four tiles (the 100x80 target's tiles cover 4096, 2304, 1024 and 576 pixels). The
// same program without the hint shades every block whole.
struct CostlyProbe : PackProbe {
  static constexpr bool costly_fragment = true;
};
TEST(PixelPacking, CostlyFragmentStagesPackTilesOfFewerPrimitives) {
  const std::vector<ProbeVertex> v = crowd(400, false);
  const Result ref = run<PackProbe>(1, ShadingPath::scalar, Isa::generic, v);
  ASSERT_GT(ref.lit, 400);
  for (int threads : {1, 2}) {
    const Result plain = run<PackProbe>(threads, ShadingPath::simd, Isa::automatic, v);
    const Result costly = run<CostlyProbe>(threads, ShadingPath::simd, Isa::automatic, v);
    const std::string what = std::to_string(threads) + " threads";
    EXPECT_EQ(plain.stats.blocks, ref.stats.blocks) << what << ": no tile of 256 primitives, none packed";
    EXPECT_LT(double(costly.stats.blocks), 0.6 * double(ref.stats.blocks))
        << what << ": " << costly.stats.blocks << " groups against " << ref.stats.blocks << " blocks";
    for (const Result* fast : {&plain, &costly}) {
      EXPECT_EQ(fast->color, ref.color) << what;
      EXPECT_EQ(fast->ids, ref.ids) << what;
      EXPECT_EQ(fast->hdr, ref.hdr) << what;
      EXPECT_EQ(fast->depth, ref.depth) << what;
      EXPECT_EQ(fast->stats.fragments_written, ref.stats.fragments_written) << what;
    }
  }
}
// Batches hold one triangle's quads, so they save fewer groups (0.85 and 0.81 of the
// blocks here).
TEST(QuadBatching, CrowdedSmallTrianglesWithDerivativesGiveTheReferenceBytes) {
  expect_reference_bytes<QuadProbe>(false, 0.9);
  expect_reference_bytes<QuadProbe>(true, 0.9);
}

// Once a tile has rejected a fragment, a quad none of whose pixels pass the early depth
// test takes no slot of a batch (raster.h raster_block). A strip of two long,
// two-pixel-high triangles (every block of them partly covered) is drawn in front of a
// comb of occluders, and behind it, where the comb hides every other column of quads:
// behind, the visible quads fill about half the batches. A square hidden behind the comb
// is drawn first, so the tile has rejected fragments. Both give the reference path's bytes
// and counters.
TEST(QuadBatching, HiddenQuadsTakeNoSlot) {
  const int w = 64, h = 32;
  // The rectangle of pixels [x0, x1) x [y0, y1) at depth z, as two triangles.
  auto rect = [](std::vector<ProbeVertex>& v, float x0, float y0, float x1, float y1, float z) {
    auto at = [&](float x, float y) {
      ProbeVertex p;
      p.position = tvec4<float>(x / 32.0f - 1.0f, y / 16.0f - 1.0f, z, 1.0f);
      p.color = tvec4<float>(x / 64.0f, y / 32.0f, 0.5f, 1.0f);
      return p;
    };
    for (const auto& [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}}) v.push_back(at(x, y));
  };
  std::vector<ProbeVertex> comb;
  for (int k = 0; k < 16; ++k) rect(comb, 4.0f * float(k), 0.0f, 4.0f * float(k) + 2.0f, 32.0f, 0.0f);
  struct Out {
    uint64_t color, ids, depth;
    DrawStats strip;
  };
  auto frame = [&](ShadingPath path, Isa isa, float strip_z) {
    Renderer r(2);
    r.set_shading_path(path);
    r.set_isa(isa);
    Targets t(w, h, glm::vec4(0.0f));
    DrawState s;
    s.viewport = {0, 0, w, h};
    s.depth_test = true;
    draw(r, s, t.fb, QuadProbe{}, comb);
    std::vector<ProbeVertex> strip;
    rect(strip, 0.0f, 0.0f, 2.0f, 2.0f, 0.9f);  // hidden
    rect(strip, 0.0f, 8.0f, 64.0f, 10.0f, strip_z);
    draw(r, s, t.fb, QuadProbe{}, strip);
    return Out{hash(t.color), hash(t.ids), hash(t.depth), r.last_draw()};
  };
  uint64_t groups[2] = {};
  for (int behind = 0; behind < 2; ++behind) {
    const float z = behind ? 0.5f : -0.5f;
    const Out ref = frame(ShadingPath::scalar, Isa::generic, z);
    for (Isa isa : {Isa::generic, Isa::automatic}) {
      const Out fast = frame(ShadingPath::simd, isa, z);
      const std::string what = std::string(behind ? "behind" : "in front of") + " the comb, " +
                               (isa == Isa::generic ? "generic" : "automatic") + " build";
      EXPECT_EQ(fast.color, ref.color) << what;
      EXPECT_EQ(fast.ids, ref.ids) << what;
      EXPECT_EQ(fast.depth, ref.depth) << what;
      EXPECT_EQ(fast.strip.fragments, ref.strip.fragments) << what;
      EXPECT_EQ(fast.strip.helper_fragments, ref.strip.helper_fragments) << what;
      EXPECT_EQ(fast.strip.early_depth_rejects, ref.strip.early_depth_rejects) << what;
      EXPECT_EQ(fast.strip.fragments_written, ref.strip.fragments_written) << what;
      groups[behind] = fast.strip.blocks;
    }
    // The strip covers 128 pixels: in front, all are shaded; behind, the comb hides half.
    // The square's 4 are hidden.
    EXPECT_EQ(ref.strip.fragments, behind ? 64u : 128u);
    EXPECT_EQ(ref.strip.early_depth_rejects, behind ? 68u : 4u);
  }
  EXPECT_GE(groups[0], 8u) << "the strip's quads filled too few batches to tell";
  EXPECT_LE(groups[1] * 10, groups[0] * 6) << groups[1] << " groups behind the comb against " << groups[0] << " in front";
}

}  // namespace
}  // namespace xh::test
