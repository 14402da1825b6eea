// Primitive assembly (GL 4.5 §10.1, §10.3.6): strips keep one winding, fans pivot on
// their first vertex, every index type draws the same, primitive restart equals
// separate draws (dEQP es3fPrimitiveRestartTests), and each referenced vertex is shaded
// exactly once.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// A zig-zag strip of n vertices across the window.
std::vector<CountVertex> strip(int n, float y0 = -0.9f, float y1 = 0.9f) {
  std::vector<CountVertex> v;
  for (int i = 0; i < n; ++i) v.push_back(pv(-0.95f + 1.9f * (i / 2) / float((n + 1) / 2), i % 2 ? y1 : y0));
  return v;
}

// piglit triangle-strip-adj-orientation's point, without adjacency: every triangle of a
// strip faces the same way, so back-face culling keeps all of them or none.
TEST(Assembly, StripTrianglesShareOneWinding) {
  for (CullFace cull : {CullFace::back, CullFace::front}) {
    CountTarget t(64, 32);
    t.state.cull = cull;
    Renderer r(1);
    draw(r, t.state, t.fb, CountProgram{}, strip(12), Topology::triangle_strip);
    int drawn = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 64; ++x) drawn += t.at(x, y) > 0;
    // The strip starts clockwise (up the left side, then down to the right), so every
    // triangle is a back face under glFrontFace(GL_CCW).
    if (cull == CullFace::front) EXPECT_GT(drawn, 800);
    else EXPECT_EQ(drawn, 0);
  }
}

TEST(Assembly, PrimitiveIdsCountTrianglesInOrder) {
  CountTarget t(64, 32);
  Renderer r(1);
  const auto v = strip(10);
  draw(r, t.state, t.fb, CountProgram{}, v, Topology::triangle_strip);
  EXPECT_EQ(r.last_draw().primitives_in, 8u);
  std::vector<bool> seen(9, false);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x)
      if (uint32_t id = t.id.read_uint(x, y)) seen.at(id - 1) = true;
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(seen[i]) << "primitive " << i;
}

template <class I>
IndexBuffer make_ib(const std::vector<I>& v) {
  IndexType type = sizeof(I) == 1 ? IndexType::u8 : sizeof(I) == 2 ? IndexType::u16 : IndexType::u32;
  return {type, v.data(), v.size()};
}

// Draws `indices` (with restart values) in one call and the same primitives as separate
// draws without restart; the images must be identical.
template <class I>
void check_restart(Topology mode, PrimitiveRestart how, uint32_t user_value) {
  const I restart = how == PrimitiveRestart::fixed_index ? static_cast<I>(~I(0)) : static_cast<I>(user_value);
  std::vector<CountVertex> verts;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-0.95f, 0.95f);
  for (int i = 0; i < 40; ++i) verts.push_back(pv(u(rng), u(rng)));
  // Runs of vertices separated by restarts: at the start, doubled, and at the end too.
  const std::vector<std::vector<I>> runs = {{0, 1, 2, 3, 4}, {5, 6, 7}, {8, 9}, {10, 11, 12, 13, 14, 15, 16}, {17, 18, 19, 20}};
  std::vector<I> joined = {restart};
  for (const auto& run : runs) {
    joined.insert(joined.end(), run.begin(), run.end());
    joined.push_back(restart);
    if (run.size() == 2) joined.push_back(restart);
  }
  CountTarget one(64, 64), separate(64, 64);
  one.state.restart = how;
  one.state.restart_index = user_value;
  Renderer r(2);
  r.draw_elements(one.state, one.fb, CountProgram{}, std::span<const CountVertex>(verts), mode, make_ib(joined));
  uint64_t separate_prims = 0;
  for (const auto& run : runs) {
    r.draw_elements(separate.state, separate.fb, CountProgram{}, std::span<const CountVertex>(verts), mode, make_ib(run));
    separate_prims += r.last_draw().primitives_in;
  }
  // The count image (not the id image: separate draws restart gl_PrimitiveID).
  EXPECT_EQ(hash(one.count), hash(separate.count)) << "mode " << int(mode) << " index bytes " << sizeof(I);
  EXPECT_GT(separate_prims, 3u);
}

TEST(Assembly, PrimitiveRestartEqualsSeparateDraws) {
  for (Topology mode : {Topology::triangles, Topology::triangle_strip, Topology::triangle_fan}) {
    check_restart<uint8_t>(mode, PrimitiveRestart::fixed_index, 0);
    check_restart<uint16_t>(mode, PrimitiveRestart::fixed_index, 0);
    check_restart<uint32_t>(mode, PrimitiveRestart::fixed_index, 0);
    check_restart<uint16_t>(mode, PrimitiveRestart::user_index, 39);  // a real vertex id
  }
}

TEST(Assembly, EveryIndexTypeDrawsTheSame) {
  std::vector<CountVertex> verts = strip(16);
  std::vector<uint8_t> i8;
  std::vector<uint16_t> i16;
  std::vector<uint32_t> i32;
  for (int i = 15; i >= 0; --i) {  // reversed: not the identity order
    i8.push_back(uint8_t(i));
    i16.push_back(uint16_t(i));
    i32.push_back(uint32_t(i));
  }
  // 32-bit indices of the list modes are read in place (assemble_primitives), the others
  // assembled; 16 indices leave one over for triangles.
  for (Topology mode : {Topology::triangle_strip, Topology::triangles, Topology::lines, Topology::points}) {
    uint64_t hashes[3];
    uint64_t prims[3];
    int k = 0;
    Renderer r(1);
    for (const IndexBuffer& ib : {make_ib(i8), make_ib(i16), make_ib(i32)}) {
      CountTarget t(64, 32);
      r.draw_elements(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(verts), mode, ib);
      prims[k] = r.last_draw().primitives_in;
      hashes[k++] = hash(t.id);
    }
    EXPECT_EQ(hashes[0], hashes[1]) << "mode " << int(mode);
    EXPECT_EQ(hashes[1], hashes[2]) << "mode " << int(mode);
    EXPECT_EQ(prims[0], prims[2]) << "mode " << int(mode);
    EXPECT_EQ(prims[2], mode == Topology::triangle_strip ? 14u : 16u / vertices_per_primitive(mode, false));
  }
}

// A list of separate triangles is read in groups of 16 (on AVX-512, whole vectors of
// indices: renderer.cpp corners_avx512), the rest of each setup chunk one by one. 420
// triangles of a 16 x 15 grid in a shuffled order, with 8-, 16- and 32-bit indices (the
// wider ones above 255, into a copy of the grid further along the vertex array), must
// draw exactly what the same triangles drawn as arrays draw: every pixel once (count) and
// by the same gl_PrimitiveID, on either instruction set and 1 or 2 threads.
TEST(Assembly, IndexedTriangleListsOfEveryTypeDrawAsTheArraysDo) {
  constexpr int kW = 16, kH = 15;
  constexpr uint32_t kBase = 300;  // the copy the 16- and 32-bit indices use
  std::vector<CountVertex> verts(kBase + kW * kH);
  for (int j = 0; j < kH; ++j) {
    for (int i = 0; i < kW; ++i) {
      const CountVertex v = pv(-0.93f + 1.86f * i / (kW - 1) + 0.01f * (j % 3), -0.91f + 1.82f * j / (kH - 1));
      verts[j * kW + i] = v;
      verts[kBase + j * kW + i] = v;
    }
  }
  std::vector<std::array<uint32_t, 3>> tris;
  for (int j = 0; j + 1 < kH; ++j) {
    for (int i = 0; i + 1 < kW; ++i) {
      const uint32_t a = j * kW + i, b = a + 1, c = a + kW, d = c + 1;
      tris.push_back({a, b, d});
      tris.push_back({a, d, c});
    }
  }
  std::mt19937 rng(420);
  std::shuffle(tris.begin(), tris.end(), rng);
  for (auto& t : tris) std::rotate(t.begin(), t.begin() + rng() % 3, t.end());
  ASSERT_EQ(tris.size(), 420u);  // 26 groups of 16 and 4 over
  std::vector<CountVertex> expanded;
  std::vector<uint8_t> i8;
  std::vector<uint16_t> i16;
  std::vector<uint32_t> i32;
  for (const auto& t : tris) {
    for (uint32_t v : t) {
      expanded.push_back(verts[v]);
      i8.push_back(static_cast<uint8_t>(v));
      i16.push_back(static_cast<uint16_t>(kBase + v));
      i32.push_back(kBase + v);
    }
  }
  std::vector<Isa> isas = {Isa::generic};
  if (cpu_has_avx512()) isas.push_back(Isa::avx512);
  else std::printf("note: this processor has no AVX-512; only the generic build is compared\n");
  Renderer ref(1);
  ref.set_isa(Isa::generic);
  CountTarget want(96, 96);
  draw(ref, want.state, want.fb, CountProgram{}, expanded);
  ASSERT_EQ(ref.last_draw().primitives_in, 420u);
  for (int threads : {1, 2}) {
    for (Isa isa : isas) {
      Renderer r(threads);
      r.set_isa(isa);
      for (const IndexBuffer& ib : {make_ib(i8), make_ib(i16), make_ib(i32)}) {
        CountTarget t(96, 96);
        r.draw_elements(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(verts), Topology::triangles, ib);
        const char* what = isa == Isa::generic ? "generic" : "avx512";
        EXPECT_EQ(r.last_draw().primitives_in, 420u) << what;
        EXPECT_EQ(hash(t.count), hash(want.count)) << what << ", " << threads << " threads, index type " << int(ib.type);
        EXPECT_EQ(hash(t.id), hash(want.id)) << what << ", " << threads << " threads, index type " << int(ib.type);
      }
    }
  }
  // Every pixel inside the grid drawn exactly once (a shared edge is drawn by one side).
  EXPECT_EQ(want.at(48, 48), 1.0f);
}

TEST(Assembly, EachReferencedVertexIsShadedOnce) {
  std::vector<CountVertex> verts = strip(100);
  std::vector<uint32_t> idx;
  for (int rep = 0; rep < 5; ++rep)
    for (uint32_t i = 10; i < 40; ++i) idx.insert(idx.end(), {i, i + 1, i + 2});
  CountTarget t(64, 32);
  for (ShadingPath path : {ShadingPath::simd, ShadingPath::scalar}) {
    Renderer r(2);
    r.set_shading_path(path);
    r.draw_elements(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(verts), Topology::triangles, make_ib(idx));
    EXPECT_EQ(r.last_draw().vertices_shaded, 32u) << "vertices 10..41";
    r.draw_arrays(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(verts), Topology::triangles, 7, 30);
    EXPECT_EQ(r.last_draw().vertices_shaded, 30u);
    EXPECT_EQ(r.last_draw().primitives_in, 10u);
  }
}

}  // namespace
}  // namespace xh::test
