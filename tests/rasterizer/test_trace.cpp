// The per-stage counters of every draw (clipping, culling, helpers, depth rejects) and the
// draw trace (rasterizer/trace.h): each counter against a scene built to make it count,
// the trace's maps against the counters, and tracing against the image it must not change.
#include <gtest/gtest.h>

#include <numeric>

#include "rasterizer/adjacency.h"
#include "rasterizer/renderer.h"
#include "rasterizer/trace.h"
#include "helpers.h"

namespace xh {
namespace {

using test::ColorProgram;
using test::ColorVertex;
using test::cv;

struct Target {
  Texture color, depth;
  Framebuffer fb;
  Target(int w, int h) : color(Format::rgba8, w, h), depth(Format::depth32f, w, h) {
    color.clear(glm::vec4(0.0f));
    depth.clear_depth(1.0f);
    fb.color[0] = &color;
    fb.depth = &depth;
  }
};

DrawStats draw(Renderer& r, Target& t, const std::vector<ColorVertex>& v, DrawState s = {}) {
  s.viewport = {0, 0, t.color.width(), t.color.height()};
  r.draw_arrays(s, t.fb, ColorProgram{}, std::span<const ColorVertex>(v), Topology::triangles, 0, v.size());
  return r.last_draw();
}

TEST(Counters, ClippingCullingAndEmptyPrimitivesAreCountedApart) {
  Renderer r(2);
  Target t(32, 32);
  DrawState s;
  s.cull = CullFace::back;
  const std::vector<ColorVertex> v = {
      // inside, counter-clockwise: set up
      cv(-0.5f, -0.5f, 0, 1, 1, 0, 0), cv(0.5f, -0.5f, 0, 1, 1, 0, 0), cv(0, 0.5f, 0, 1, 1, 0, 0),
      // wholly beyond the far plane: clipped away
      cv(-0.5f, -0.5f, 2, 1, 1, 0, 0), cv(0.5f, -0.5f, 2, 1, 1, 0, 0), cv(0, 0.5f, 2, 1, 1, 0, 0),
      // right of the viewport but inside the guard band (setup.h): not clipped, and no
      // pixel centre of the render area inside: empty
      cv(2, 0, 0, 1, 1, 0, 0), cv(3, 0, 0, 1, 1, 0, 0), cv(2, 1, 0, 1, 1, 0, 0),
      // through the near plane: clipped, kept in pieces
      cv(-0.5f, -0.5f, -2, 1, 1, 0, 0), cv(0.5f, -0.5f, 0, 1, 1, 0, 0), cv(0, 0.5f, 0, 1, 1, 0, 0),
      // clockwise: culled
      cv(-0.5f, -0.5f, 0, 1, 1, 0, 0), cv(0, 0.5f, 0, 1, 1, 0, 0), cv(0.5f, -0.5f, 0, 1, 1, 0, 0),
      // zero area: empty
      cv(-0.5f, -0.5f, 0, 1, 1, 0, 0), cv(0, 0, 0, 1, 1, 0, 0), cv(0.5f, 0.5f, 0, 1, 1, 0, 0),
  };
  const DrawStats d = draw(r, t, v, s);
  EXPECT_EQ(d.primitives_in, 6u);
  EXPECT_EQ(d.primitives_clipped_away, 1u);
  EXPECT_EQ(d.primitives_clipped, 1u);
  EXPECT_EQ(d.primitives_culled, 1u);
  EXPECT_EQ(d.primitives_empty, 2u);
  EXPECT_GE(d.primitives_setup, 2u);  // the inside one and at least one piece of the clipped one
}

TEST(Counters, HelpersAreTheUncoveredLanesOfCoveredQuads) {
  Renderer r(1);
  Target t(8, 8);
  // A small triangle around the centre of pixel (1, 1) only: its quad (0..1, 0..1) runs
  // three helpers.
  const float x0 = test::ndc_x(1.3, 8), x1 = test::ndc_x(1.8, 8), y0 = test::ndc_y(1.3, 8), y1 = test::ndc_y(1.8, 8);
  const DrawStats d = draw(r, t, {cv(x0, y0, 0, 1, 1, 1, 1), cv(x1, y0, 0, 1, 1, 1, 1), cv(x0, y1, 0, 1, 1, 1, 1)});
  EXPECT_EQ(d.fragments, 1u);
  EXPECT_EQ(d.helper_fragments, 3u);
  EXPECT_EQ(d.fragments_written, 1u);
  // One triangle over the whole viewport: every quad full, no helpers.
  Target u(8, 8);
  const DrawStats f = draw(r, u, {cv(-1, -1, 0, 1, 1, 1, 1), cv(3, -1, 0, 1, 1, 1, 1), cv(-1, 3, 0, 1, 1, 1, 1)});
  EXPECT_EQ(f.fragments, 64u);
  EXPECT_EQ(f.helper_fragments, 0u);
  // The same square as two triangles: the quads the diagonal cuts run helpers in each.
  Target q(8, 8);
  const DrawStats g = draw(r, q, {cv(-1, -1, 0, 1, 1, 1, 1), cv(1, -1, 0, 1, 1, 1, 1), cv(1, 1, 0, 1, 1, 1, 1),
                                  cv(-1, -1, 0, 1, 1, 1, 1), cv(1, 1, 0, 1, 1, 1, 1), cv(-1, 1, 0, 1, 1, 1, 1)});
  EXPECT_EQ(g.fragments, 64u);
  EXPECT_EQ(g.helper_fragments, 16u);  // 4 quads on the diagonal, each 3 + 1: 1 helper in one draw, 3 in the other
  // A framebuffer of odd size: lanes outside it are neither fragments nor helpers.
  Target o(5, 3);
  const DrawStats k = draw(r, o, {cv(-1, -1, 0, 1, 1, 1, 1), cv(3, -1, 0, 1, 1, 1, 1), cv(-1, 3, 0, 1, 1, 1, 1)});
  EXPECT_EQ(k.fragments, 15u);
  EXPECT_EQ(k.helper_fragments, 0u);
}

// Writes gl_FragCoord.z + 0.5 as depth: the late depth test.
struct DepthWriter : ColorProgram {
  static constexpr bool writes_depth = true;
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 1>& out) const {
    out.color[0] = in.color;
    out.gl_FragDepth = gl.gl_FragCoord.z + T(0.25f);
  }
};

TEST(Counters, EarlyAndLateDepthRejectsAndWrites) {
  Renderer r(2);
  Target t(16, 16);
  const std::vector<ColorVertex> full = {cv(-1, -1, 0, 1, 1, 1, 1), cv(1, -1, 0, 1, 1, 1, 1), cv(1, 1, 0, 1, 1, 1, 1),
                                         cv(-1, -1, 0, 1, 1, 1, 1), cv(1, 1, 0, 1, 1, 1, 1), cv(-1, 1, 0, 1, 1, 1, 1)};
  DrawState s;
  s.depth_test = true;
  EXPECT_EQ(draw(r, t, full, s).fragments_written, 256u);
  // The same again, behind (z 0.5 > 0.5? no: equal fails GL_LESS): all rejected early.
  const DrawStats again = draw(r, t, full, s);
  EXPECT_EQ(again.early_depth_rejects, 256u);
  EXPECT_EQ(again.fragments, 0u);
  // A depth-writing program cannot be tested early: shaded, then rejected late.
  s.viewport = {0, 0, 16, 16};
  std::vector<ColorVertex> front = full;
  for (ColorVertex& v : front) v.position.z = -0.9f;  // window z 0.05, then +0.25 = 0.30 < 0.5
  r.draw_arrays(s, t.fb, DepthWriter{}, std::span<const ColorVertex>(front), Topology::triangles, 0, front.size());
  EXPECT_EQ(r.last_draw().fragments, 256u);
  EXPECT_EQ(r.last_draw().late_depth_rejects, 0u);
  EXPECT_EQ(r.last_draw().fragments_written, 256u);
  for (ColorVertex& v : front) v.position.z = 0.0f;  // window z 0.5 + 0.25 = 0.75 > 0.30: late reject
  r.draw_arrays(s, t.fb, DepthWriter{}, std::span<const ColorVertex>(front), Topology::triangles, 0, front.size());
  EXPECT_EQ(r.last_draw().fragments, 256u);
  EXPECT_EQ(r.last_draw().late_depth_rejects, 256u);
  EXPECT_EQ(r.last_draw().fragments_written, 0u);
}

// Random overlapping triangles, so pixels see several fragments of either fate.
std::vector<ColorVertex> scatter(int n) {
  std::vector<ColorVertex> v;
  uint32_t seed = 12345;
  auto rnd = [&] {
    seed = seed * 1664525u + 1013904223u;
    return float(seed >> 8) / float(1 << 24) * 2.4f - 1.2f;
  };
  for (int i = 0; i < 3 * n; ++i) {
    const float z = rnd() * 0.8f;
    v.push_back(cv(rnd(), rnd(), z, 1, rnd() * 0.5f + 0.5f, 0.3f, 0.6f));
  }
  return v;
}

uint64_t sum(const std::vector<uint32_t>& v) { return std::accumulate(v.begin(), v.end(), uint64_t(0)); }

TEST(Trace, MapsAddUpToTheCountersAndDoNotChangeTheImage) {
  const std::vector<ColorVertex> v = scatter(60);
  DrawState s;
  s.depth_test = true;
  Renderer r(2);
  Target plain(67, 45), traced(67, 45);
  draw(r, plain, v, s);
  DrawTrace tr;
  tr.probe_x = 30;
  tr.probe_y = 20;
  r.set_trace(&tr);
  const DrawStats d = draw(r, traced, v, s);
  r.set_trace(nullptr);
  EXPECT_EQ(test::hash(plain.color), test::hash(traced.color));
  EXPECT_EQ(test::hash(plain.depth), test::hash(traced.depth));
  ASSERT_EQ(tr.width, 67);
  ASSERT_EQ(tr.height, 45);
  EXPECT_EQ(tr.draws, 1);
  EXPECT_EQ(sum(tr.shaded), d.fragments);
  EXPECT_EQ(sum(tr.written), d.fragments_written);
  EXPECT_EQ(sum(tr.helpers), d.helper_fragments);
  EXPECT_EQ(sum(tr.rasterized), d.fragments + d.early_depth_rejects);
  EXPECT_GT(d.early_depth_rejects, 0u);
  // The probe: every fragment the coverage map counts there, in submission order (the
  // primitive ids grow), and the last one written is the pixel's colour and depth.
  const size_t p = size_t(20) * 67 + 30;
  ASSERT_EQ(tr.probe.size(), tr.rasterized[p]);
  ASSERT_GE(tr.probe.size(), 2u);
  const FragmentRecord* last = nullptr;
  for (size_t i = 0; i < tr.probe.size(); ++i) {
    if (i) {
      EXPECT_GT(tr.probe[i].primitive, tr.probe[i - 1].primitive);
    }
    if (tr.probe[i].fate == FragmentRecord::Fate::written) last = &tr.probe[i];
    EXPECT_EQ(tr.probe[i].frag_coord[0], 30.5f);
    EXPECT_EQ(tr.probe[i].frag_coord[1], 20.5f);
  }
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->primitive + 1, tr.primitive[p]);
  EXPECT_EQ(last->depth, traced.depth.read_depth(30, 20));
  ASSERT_EQ(last->varyings.size(), 4u);
  ASSERT_EQ(last->outputs.size(), 4u);
  const glm::vec4 c = traced.color.read(30, 20);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(float_to_unorm8(last->outputs[size_t(k)]), float_to_unorm8(c[k])) << k;
  // The vertex stage's outputs are kept: gl_Position and the colour of every vertex.
  ASSERT_EQ(tr.vertex_stride, 8);
  for (size_t i = 0; i < v.size(); ++i) {
    EXPECT_EQ(tr.vertex_out[i * 8 + 2], v[i].position.z);
    EXPECT_EQ(tr.vertex_out[i * 8 + 4], v[i].color.x);
  }
}

TEST(Trace, IsTheSameOnAnyThreadCountAndPath) {
  const std::vector<ColorVertex> v = scatter(40);
  DrawState s;
  s.depth_test = true;
  DrawTrace a, b, c;
  for (DrawTrace* t : {&a, &b, &c}) t->probe_x = 10, t->probe_y = 12;
  Renderer r1(1), r3(3), rs(2);
  rs.set_shading_path(ShadingPath::scalar);
  for (auto [r, t] : {std::pair{&r1, &a}, std::pair{&r3, &b}, std::pair{&rs, &c}}) {
    Target tg(40, 30);
    r->set_trace(t);
    draw(*r, tg, v, s);
    r->set_trace(nullptr);
  }
  for (const DrawTrace* t : {&b, &c}) {
    EXPECT_EQ(a.rasterized, t->rasterized);
    EXPECT_EQ(a.shaded, t->shaded);
    EXPECT_EQ(a.helpers, t->helpers);
    EXPECT_EQ(a.primitive, t->primitive);
    ASSERT_EQ(a.probe.size(), t->probe.size());
    for (size_t i = 0; i < a.probe.size(); ++i) {
      EXPECT_EQ(a.probe[i].primitive, t->probe[i].primitive);
      EXPECT_EQ(a.probe[i].fate, t->probe[i].fate);
      EXPECT_EQ(a.probe[i].varyings, t->probe[i].varyings);
      EXPECT_EQ(a.probe[i].outputs, t->probe[i].outputs);
    }
  }
}

TEST(Trace, RefusesADrawIntoAnotherSize) {
  Renderer r(1);
  DrawTrace tr;
  r.set_trace(&tr);
  Target a(8, 8), b(9, 8);
  draw(r, a, {cv(-1, -1, 0, 1, 1, 1, 1), cv(1, -1, 0, 1, 1, 1, 1), cv(1, 1, 0, 1, 1, 1, 1)});
  EXPECT_THROW(draw(r, b, {cv(-1, -1, 0, 1, 1, 1, 1), cv(1, -1, 0, 1, 1, 1, 1), cv(1, 1, 0, 1, 1, 1, 1)}), Error);
  // Two draws into one size accumulate.
  draw(r, a, {cv(-1, -1, 0, 1, 1, 1, 1), cv(1, -1, 0, 1, 1, 1, 1), cv(1, 1, 0, 1, 1, 1, 1)});
  r.set_trace(nullptr);
  EXPECT_EQ(tr.draws, 2);
  EXPECT_EQ(*std::max_element(tr.shaded.begin(), tr.shaded.end()), 2u);
}

TEST(Trace, GlslDeclarations) {
  static_assert(glsl_decl_floats("vec3 n; vec3 e; vec3 diffuse;") == 9);
  static_assert(glsl_decl_floats("flat float id; noperspective vec2 uv") == 3);
  static_assert(glsl_decl_floats("") == 0);
  static_assert(glsl_decl_floats("mat3 m;") == -1);
  static_assert(glsl_decl_floats("vec3 ;") == -1);
  EXPECT_EQ(glsl_decl_components("vec3 n; float t;"), (std::vector<std::string>{"n.x", "n.y", "n.z", "t"}));
  EXPECT_EQ(glsl_decl_components("flat vec2 uv;"), (std::vector<std::string>{"uv.x", "uv.y"}));
  EXPECT_TRUE(glsl_decl_components("mat4 m;").empty());
}

TEST(AdjacencyAudit, EveryEdgeOnceWithTheReportsCounts) {
  // Two quads side by side: the left one shares its vertices, the right one is joined to
  // it by duplicated vertices (a seam); a third triangle hangs off a border edge of the
  // left quad so that one edge is used three times; one degenerate triangle.
  const std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},   // 0-3 left quad
                                    {1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0},   // 4-7 right quad (4, 7 duplicate 1, 2)
                                    {0, 0, 1}, {5, 5, 5}};
  const std::vector<uint32_t> idx = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 0, 1, 8, 0, 1, 8, 9, 9, 0};
  std::vector<uint32_t> adj;
  std::vector<AdjacencyEdge> edges;
  const AdjacencyReport rep = build_adjacency(idx, p, adj, {}, &edges);
  size_t count[5] = {};
  for (const AdjacencyEdge& e : edges) ++count[int(e.kind)];
  EXPECT_EQ(count[int(EdgeKind::interior)] + count[int(EdgeKind::seam)], rep.interior_edges);
  EXPECT_EQ(count[int(EdgeKind::seam)], rep.seam_edges);
  EXPECT_EQ(count[int(EdgeKind::border)], rep.border_edges);
  EXPECT_EQ(count[int(EdgeKind::nonmanifold)], rep.nonmanifold_edges);
  EXPECT_EQ(count[int(EdgeKind::degenerate)], 3 * rep.degenerate_triangles);
  EXPECT_EQ(rep.seam_edges, 1u);         // 1-2 against 4-7
  EXPECT_EQ(rep.nonmanifold_edges, 1u);  // 0-1: the left quad and the two hanging triangles
  EXPECT_EQ(rep.degenerate_triangles, 1u);
  for (const AdjacencyEdge& e : edges) {
    if (e.kind != EdgeKind::seam) continue;
    EXPECT_NE(e.a, e.b);
    EXPECT_TRUE((p[e.a] == p[1] && p[e.b] == p[2]) || (p[e.a] == p[2] && p[e.b] == p[1]) || (p[e.a] == p[4] && p[e.b] == p[7]) ||
                (p[e.a] == p[7] && p[e.b] == p[4]));
  }
}

}  // namespace
}  // namespace xh
