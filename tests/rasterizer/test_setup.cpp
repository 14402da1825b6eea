// Setup's batches of interpolation planes (setup.h, PlaneBatch): a triangle's record and
// bins do not depend on the batch it was set up in, nor on the instruction set the batch
// ran with, and a degenerate triangle is dropped without moving the ones after it. And
// the groups of sixteen that AVX-512 triages (setup_triangles) drop, count and keep what
// setup_triangle does one triangle at a time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "rasterizer/setup.h"
#include "rasterizer/simd.h"

namespace xh::test {
namespace {

constexpr int kSize = 256;

// Small random triangles over a kSize x kSize target, with a varying clip w (perspective),
// projected as the Renderer would.
struct Scene {
  std::vector<float> pt;  // clip positions, 4 floats per vertex
  std::vector<WinVertex> win;
  SetupParams sp;
};

Scene make_scene(int triangles, uint32_t seed, bool offset, float size = 0.08f) {
  DrawState s;
  s.viewport = {0, 0, kSize, kSize};
  s.polygon_offset = offset;
  s.offset_factor = 1.5f;
  s.offset_units = 2.0f;
  Scene sc;
  sc.sp = make_setup_params(s, kSize, kSize, 4);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> centre(-0.9f, 0.9f), spread(-size, size), w(0.5f, 2.0f), z(-0.9f, 0.9f);
  for (int t = 0; t < triangles; ++t) {
    const float cx = centre(rng), cy = centre(rng);
    for (int k = 0; k < 3; ++k) {
      const float ww = w(rng);
      sc.pt.insert(sc.pt.end(), {(cx + spread(rng)) * ww, (cy + spread(rng)) * ww, z(rng) * ww, ww});
    }
  }
  sc.win.resize(sc.pt.size() / 4);
  project_vertices(sc.pt.data(), 0, sc.win.size(), sc.sp, sc.win.data());
  return sc;
}

// Makes triangle t's planes degenerate while its window vertices stay a proper triangle:
// three equal clip positions give three equal rows of M, so det = 0 exactly.
void make_degenerate(Scene& sc, int t) {
  for (int k = 1; k < 3; ++k) std::memcpy(&sc.pt[(3 * t + k) * 4], &sc.pt[3 * t * 4], 4 * sizeof(float));
}

// Every field a triangle's record defines (not the union's line fields or padding).
void expect_same_record(const SetupTri& a, const SetupTri& b, const std::string& what) {
  auto bits = [](float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
  };
  EXPECT_EQ(a.kind, b.kind) << what;
  EXPECT_EQ(a.front, b.front) << what;
  EXPECT_EQ(a.prim_id, b.prim_id) << what;
  EXPECT_EQ(a.x0, b.x0) << what;
  EXPECT_EQ(a.y0, b.y0) << what;
  EXPECT_EQ(a.x1, b.x1) << what;
  EXPECT_EQ(a.y1, b.y1) << what;
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.A[k], b.A[k]) << what;
    EXPECT_EQ(a.B[k], b.B[k]) << what;
    EXPECT_EQ(a.C[k], b.C[k]) << what;
    EXPECT_EQ(a.v[k], b.v[k]) << what;
    EXPECT_EQ(bits(a.a1[k]), bits(b.a1[k])) << what << " a1[" << k << "]";
    EXPECT_EQ(bits(a.a2[k]), bits(b.a2[k])) << what << " a2[" << k << "]";
    EXPECT_EQ(bits(a.q[k]), bits(b.q[k])) << what << " q[" << k << "]";
    EXPECT_EQ(bits(a.z[k]), bits(b.z[k])) << what << " z[" << k << "]";
  }
}

int tiles(const SetupParams& sp) { return sp.tiles_x * sp.tiles_y; }

// All of the scene's triangles through one chunk.
void setup_all(const Scene& sc, const SetupParams& sp, Chunk& chunk) {
  reset_chunk(chunk, tiles(sp));
  const int n = static_cast<int>(sc.win.size() / 3);
  for (int t = 0; t < n; ++t) {
    const uint32_t r = static_cast<uint32_t>(3 * t);
    setup_triangle(sc.pt.data(), sc.win.data(), r, r + 1, r + 2, static_cast<uint32_t>(t), sp, chunk);
  }
  finish_chunk(sp, chunk);
}

// Each triangle of the scene alone in a chunk (a batch of one) against all of them in one
// chunk (batches of eight, the degenerate ones in the middle of two of them).
void expect_batches_match_singles(bool offset) {
  constexpr int kTriangles = 45;
  Scene sc = make_scene(kTriangles, offset ? 7u : 3u, offset);
  make_degenerate(sc, 3);
  make_degenerate(sc, 12);
  Chunk all;
  setup_all(sc, sc.sp, all);
  EXPECT_EQ(all.counters.empty, kTriangles - all.tris.size() - all.counters.culled);
  ASSERT_GE(all.tris.size(), 30u) << "too few triangles covered a pixel centre for the test to mean much";

  std::vector<std::vector<uint32_t>> bins(tiles(sc.sp));  // prim ids per tile, from the singles
  size_t next = 0, singles_empty = 0;
  for (int t = 0; t < kTriangles; ++t) {
    Chunk one;
    reset_chunk(one, tiles(sc.sp));
    const uint32_t r = static_cast<uint32_t>(3 * t);
    setup_triangle(sc.pt.data(), sc.win.data(), r, r + 1, r + 2, static_cast<uint32_t>(t), sc.sp, one);
    finish_chunk(sc.sp, one);
    singles_empty += one.counters.empty;
    if (t == 3 || t == 12) {
      EXPECT_TRUE(one.tris.empty()) << "triangle " << t << " has degenerate planes and must be dropped";
      EXPECT_EQ(one.counters.empty, 1u) << "triangle " << t;
    }
    if (one.tris.empty()) continue;
    ASSERT_EQ(one.tris.size(), 1u);
    ASSERT_LT(next, all.tris.size());
    expect_same_record(all.tris[next], one.tris[0], "triangle " + std::to_string(t));
    ++next;
    for (int i = 0; i < tiles(sc.sp); ++i) {
      if (!one.bins[i].empty()) bins[i].push_back(static_cast<uint32_t>(t));
    }
  }
  EXPECT_EQ(next, all.tris.size());
  EXPECT_EQ(singles_empty, all.counters.empty);
  for (int i = 0; i < tiles(sc.sp); ++i) {
    std::vector<uint32_t> ids;
    for (uint32_t index : all.bins[i]) ids.push_back(all.tris[index].prim_id);
    EXPECT_EQ(ids, bins[i]) << "bin of tile " << i;
  }
}

TEST(Setup, BatchedPlanesMatchOneTriangleAtATime) { expect_batches_match_singles(false); }
TEST(Setup, BatchedPlanesMatchOneTriangleAtATimeWithPolygonOffset) { expect_batches_match_singles(true); }

TEST(Setup, PlaneBatchesGiveTheSameBitsOnEitherInstructionSet) {
  if (!cpu_has_avx512()) {
    GTEST_SKIP() << "this processor has no AVX-512 (F, BW, DQ, VL): only the generic batches can run here";
  }
  Scene sc = make_scene(61, 11u, true);
  make_degenerate(sc, 9);
  SetupParams generic = sc.sp, wide = sc.sp;
  generic.wide = false;
  wide.wide = true;
  Chunk a, b;
  setup_all(sc, generic, a);
  setup_all(sc, wide, b);
  ASSERT_EQ(a.tris.size(), b.tris.size());
  ASSERT_GE(a.tris.size(), 40u);
  for (size_t i = 0; i < a.tris.size(); ++i) expect_same_record(a.tris[i], b.tris[i], "record " + std::to_string(i));
  EXPECT_EQ(a.counters.empty, b.counters.empty);
  EXPECT_EQ(a.bins, b.bins);
}

// Projection (project_vertices) gives the same window vertices and outcodes, bit for bit,
// in eight-vertex vectors (AVX-512) as one vertex at a time: ordinary vertices, ones on
// the snapping's rounding boundaries, outside each clip plane and the guard band, with
// w = 0 and w < 0, and with NaN and infinite coordinates; with varyings between the
// positions (stride 7), over ranges that are not whole vectors; and so does the vertex
// stage's projection of the lanes it shades (project_lanes).
TEST(Setup, ProjectionGivesTheSameVerticesOnEitherInstructionSet) {
  if (!cpu_has_avx512()) {
    GTEST_SKIP() << "this processor has no AVX-512 (F, BW, DQ, VL): only the generic projection can run here";
  }
  DrawState s;
  s.viewport = {3, -5, 300, 200};
  constexpr int kStride = 7, kVertices = 1203;
  SetupParams generic = make_setup_params(s, 320, 240, kStride), wide = generic;
  generic.wide = false;
  wide.wide = true;
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(-1.2f, 1.2f), ww(0.2f, 3.0f);
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> pt(size_t(kVertices) * kStride, 0.5f);
  for (int i = 0; i < kVertices; ++i) {
    float* v = &pt[size_t(i) * kStride];
    const float w = ww(rng);
    v[0] = u(rng) * w;
    v[1] = u(rng) * w;
    v[2] = u(rng) * w;
    v[3] = w;
    switch (i % 16) {
      case 0: v[3] = 0.0f; v[0] = v[1] = v[2] = 0.0f; break;  // the eye point
      case 1: v[3] = -w; break;
      case 2: v[0] = nan; break;
      case 3: v[1] = inf; break;
      case 4: v[2] = -inf; break;
      case 5: v[3] = nan; break;
      case 6: v[0] = 1e6f * w; break;  // beyond the guard band
      case 7: v[2] = 1.5f * w; break;  // beyond the far plane
      case 8:  // window x = 3 + (x / w + 1) 150 on a half sub-pixel: x / w = k / 76800 - 1
        v[3] = 1.0f;
        v[0] = float(int(rng() % 153600) + 0.5) / 76800.0f - 1.0f;
        break;
      case 9: v[3] = 1e-30f; v[0] = v[1] = v[2] = 0.0f; break;  // tiny w
      default: break;
    }
  }
  std::vector<WinVertex> a(kVertices), b(kVertices);
  for (size_t begin : {size_t(0), size_t(5)}) {
    for (size_t end : {size_t(kVertices), size_t(kVertices - 6), size_t(begin + 3)}) {
      project_vertices(pt.data(), begin, end, generic, a.data());
      project_vertices(pt.data(), begin, end, wide, b.data());
      for (size_t i = begin; i < end; ++i) {
        EXPECT_EQ(a[i].X, b[i].X) << "vertex " << i;
        EXPECT_EQ(a[i].Y, b[i].Y) << "vertex " << i;
        EXPECT_EQ(a[i].outcode, b[i].outcode) << "vertex " << i;
      }
    }
  }
  // The vertex stage's projection of the lanes it has shaded (project_lanes): groups of 1
  // to 16 vertices in any order, each written where its id says and nothing else. The
  // groups go last to first: a lane past a group's count written (from the zeros there)
  // would overwrite a vertex of the next group, already right.
  project_vertices(pt.data(), 0, kVertices, generic, a.data());
  std::vector<uint32_t> order(kVertices);
  for (int i = 0; i < kVertices; ++i) order[size_t(i)] = uint32_t(i);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::pair<size_t, int>> groups;  // first, count
  for (size_t first = 0, n = 1; first < order.size(); first += n, n = n % 16 + 1) {
    groups.emplace_back(first, int(std::min(n, order.size() - first)));
  }
  std::fill(b.begin(), b.end(), WinVertex{-7, -7, 7, 7});
  for (auto g = groups.rbegin(); g != groups.rend(); ++g) {
    const auto [first, lanes] = *g;
    alignas(64) float clip[4][16] = {};
    for (int l = 0; l < lanes; ++l) {
      for (int k = 0; k < 4; ++k) clip[k][l] = pt[size_t(order[first + size_t(l)]) * kStride + size_t(k)];
    }
    project_lanes(clip, order.data() + first, lanes, wide, b.data());
  }
  for (int i = 0; i < kVertices; ++i) {
    EXPECT_EQ(a[size_t(i)].X, b[size_t(i)].X) << "vertex " << i;
    EXPECT_EQ(a[size_t(i)].Y, b[size_t(i)].Y) << "vertex " << i;
    EXPECT_EQ(a[size_t(i)].outcode, b[size_t(i)].outcode) << "vertex " << i;
  }
  // Each kind of vertex occurred.
  int projected = 0, outside = 0, nonfinite = 0;
  for (const WinVertex& v : a) {
    projected += v.outcode == 0;
    nonfinite += v.outcode == kNonFinite;
    outside += v.outcode != 0 && v.outcode != kNonFinite;
  }
  EXPECT_GT(projected, 300);
  EXPECT_GT(outside, 100);
  EXPECT_GT(nonfinite, 200);
}

// Triangles of a pixel or two, the most a triage decides: boxes of no centre to a few
// dozen, zero-area ones (a repeated corner, three corners in a line), both windings, some
// over the edges of the target and some cut by the near plane or wholly behind the eye.
Scene make_tiny_scene(int triangles, uint32_t seed) {
  Scene sc = make_scene(triangles, seed, false, 0.012f);
  std::mt19937 rng(seed + 1);
  for (int t = 0; t < triangles; ++t) {
    float* v = &sc.pt[3 * t * 4];
    switch (rng() % 15) {
      case 0: std::memcpy(v + 8, v, 4 * sizeof(float)); break;  // corner 2 = corner 0
      case 1:                                                    // corner 2 between 0 and 1
        for (int c = 0; c < 4; ++c) v[8 + c] = 0.5f * (v[c] + v[4 + c]);
        break;
      case 2:  // over the left edge of the target
        for (int k = 0; k < 3; ++k) v[4 * k] = (-1.01f + 0.015f * float(k)) * v[4 * k + 3];
        break;
      case 8:  // over the bottom edge
        for (int k = 0; k < 3; ++k) v[4 * k + 1] = (-1.01f + 0.015f * float(k == 1)) * v[4 * k + 3];
        break;
      case 9:  // over the right edge (where the box is cut short of the triangle's)
        for (int k = 0; k < 3; ++k) v[4 * k] = (1.01f - 0.015f * float(k)) * v[4 * k + 3];
        break;
      case 10:  // over the top edge
        for (int k = 0; k < 3; ++k) v[4 * k + 1] = (1.01f - 0.015f * float(k == 2)) * v[4 * k + 3];
        break;
      case 6:
      case 7: {  // corners on the half-pixel lattice: centres on edges, boxes on centres
        const int px = static_cast<int>(rng() % (2 * kSize - 16)), py = static_cast<int>(rng() % (2 * kSize - 16));
        for (int k = 0; k < 3; ++k) {
          const float hx = float(px + static_cast<int>(rng() % 7)) * 0.5f, hy = float(py + static_cast<int>(rng() % 7)) * 0.5f;
          v[4 * k] = hx * (2.0f / kSize) - 1.0f;  // window x = hx exactly (w = 1)
          v[4 * k + 1] = hy * (2.0f / kSize) - 1.0f;
          v[4 * k + 3] = 1.0f;
        }
        break;
      }
      case 3: v[2] = -2.0f * v[3]; break;  // corner 0 beyond the near plane: clipped
      case 4:                              // wholly beyond the near plane
        for (int k = 0; k < 3; ++k) v[4 * k + 2] = -2.0f * v[4 * k + 3];
        break;
      case 5:  // larger: a box of more than 4 x 4 centres
        for (int c = 0; c < 2; ++c) v[4 + c] += 0.1f * v[7];
        break;
      default: break;
    }
  }
  project_vertices(sc.pt.data(), 0, sc.win.size(), sc.sp, sc.win.data());
  return sc;
}

TEST(Setup, TriagedGroupsDropAndKeepWhatOneTriangleAtATimeDoes) {
  if (!cpu_has_avx512()) {
    GTEST_SKIP() << "this processor has no AVX-512 (F, BW, DQ, VL): setup_triangles does not triage here";
  }
  constexpr int kTriangles = 16 * 40 + 7;  // a last group of seven
  const Scene sc = make_tiny_scene(kTriangles, 6u);
  for (CullFace cull : {CullFace::none, CullFace::back, CullFace::front, CullFace::front_and_back}) {
    for (FrontFace ff : {FrontFace::ccw, FrontFace::cw}) {
      const std::string what = "cull " + std::to_string(int(cull)) + " front face " + std::to_string(int(ff));
      SetupParams one_sp = sc.sp, group_sp = sc.sp;
      one_sp.cull = group_sp.cull = cull;
      one_sp.front_face = group_sp.front_face = ff;
      one_sp.wide = false;
      group_sp.wide = true;
      Chunk one, grouped;
      setup_all(sc, one_sp, one);
      reset_chunk(grouped, tiles(group_sp));
      TriangleGroup g;
      for (int t = 0; t < kTriangles; ++t) {
        for (int k = 0; k < 3; ++k) g.r[k][g.n] = static_cast<uint32_t>(3 * t + k);
        g.id[g.n] = static_cast<uint32_t>(t);
        if (++g.n == kSetupGroup || t + 1 == kTriangles) {
          setup_triangles(sc.pt.data(), sc.win.data(), g, group_sp, grouped);
          g.n = 0;
        }
      }
      finish_chunk(group_sp, grouped);
      EXPECT_EQ(one.counters.culled, grouped.counters.culled) << what;
      EXPECT_EQ(one.counters.empty, grouped.counters.empty) << what;
      EXPECT_EQ(one.counters.clipped, grouped.counters.clipped) << what;
      EXPECT_EQ(one.counters.clipped_away, grouped.counters.clipped_away) << what;
      ASSERT_EQ(one.tris.size(), grouped.tris.size()) << what;
      for (size_t i = 0; i < one.tris.size(); ++i) {
        expect_same_record(one.tris[i], grouped.tris[i], what + ", record " + std::to_string(i));
      }
      EXPECT_EQ(one.bins, grouped.bins) << what;
      if (cull == CullFace::back && ff == FrontFace::ccw) {
        // The test means something only if every way out is taken.
        EXPECT_GT(one.counters.culled, 100u);
        EXPECT_GT(one.counters.empty, 100u);
        EXPECT_GT(one.counters.clipped, 10u);
        EXPECT_GT(one.counters.clipped_away, 10u);
        EXPECT_GT(one.tris.size(), 100u);
      }
      if (cull == CullFace::front_and_back) {
        EXPECT_TRUE(grouped.tris.empty()) << what;
      }
    }
  }
}

}  // namespace
}  // namespace xh::test
