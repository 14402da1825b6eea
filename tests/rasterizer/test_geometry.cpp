// Geometry stage and adjacency assembly, mirroring piglit's glsl-1.50 geometry tests
// (primitive-types, triangle-strip-adj-orientation, tri-strip-ordering-with-prim-restart)
// and arb_geometry_shader4's ignore-adjacent-vertices (../shared/CONFORMANCE_NOTES.md).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <vector>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// Records, per invocation, the 1-based vertex numbers its inputs came from (the vertex
// stage passes gl_VertexID + 1 through as a varying), as piglit's transform feedback does.
template <GeometryIn G>
struct Recorder {
  static constexpr GeometryIn geometry_in = G;
  static constexpr GeometryOut geometry_out = GeometryOut::points;
  static constexpr int max_vertices = 1;
  static constexpr int N = geometry_in_vertices(G);
  std::vector<std::array<int, 6>>* log = nullptr;
  std::atomic<int>* calls = nullptr;

  template <class T> struct Attribs {
    tvec4<T> position;
    T id;
  };
  template <class T> struct Varyings { T id; };
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    out.id = in.id;
    gl_Position = in.position;
  }
  void geometry(const GeometryInputs<Varyings<float>, N>& in, GeometryOutputs<Varyings<float>>&) const {
    std::array<int, 6>& e = (*log)[static_cast<size_t>(in.gl_PrimitiveIDIn)];
    for (int i = 0; i < N; ++i) e[static_cast<size_t>(i)] = static_cast<int>(in.v[i].id);
    calls->fetch_add(1);
  }
  template <class T>
  void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>&, FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(T(1.0f));
  }
};

template <GeometryIn G>
std::vector<std::vector<int>> record(Topology mode, int count, const std::vector<uint32_t>* indices = nullptr,
                                     PrimitiveRestart restart = PrimitiveRestart::off) {
  std::vector<typename Recorder<G>::template Attribs<float>> v(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    v[static_cast<size_t>(i)].position = tvec4<float>(0.01f * i, 0.02f * i, 0.0f, 1.0f);
    v[static_cast<size_t>(i)].id = static_cast<float>(i + 1);
  }
  std::vector<std::array<int, 6>> log(64);
  std::atomic<int> calls{0};
  Recorder<G> prog;
  prog.log = &log;
  prog.calls = &calls;
  CountTarget t(8, 8);
  t.state.restart = restart;
  Renderer r(2);
  Texture color(Format::rgba8, 8, 8);
  Framebuffer fb;
  fb.color[0] = &color;
  const std::span<const typename Recorder<G>::template Attribs<float>> sv(v);
  if (indices) {
    r.draw_elements(t.state, fb, prog, sv, mode, IndexBuffer{IndexType::u32, indices->data(), indices->size()});
  } else {
    r.draw_arrays(t.state, fb, prog, sv, mode, 0, v.size());
  }
  EXPECT_EQ(static_cast<uint64_t>(calls.load()), r.last_draw().geometry_invocations);
  std::vector<std::vector<int>> out;
  for (int p = 0; p < calls.load(); ++p) {
    out.emplace_back(log[static_cast<size_t>(p)].begin(),
                     log[static_cast<size_t>(p)].begin() + Recorder<G>::N);
  }
  return out;
}

using Prims = std::vector<std::vector<int>>;

TEST(GeometryStage, InvocationsAndVertexOrderPerMode) {
  EXPECT_EQ(record<GeometryIn::points>(Topology::points, 3), (Prims{{1}, {2}, {3}}));
  EXPECT_EQ(record<GeometryIn::lines>(Topology::lines, 5), (Prims{{1, 2}, {3, 4}}));
  EXPECT_EQ(record<GeometryIn::lines>(Topology::line_strip, 4), (Prims{{1, 2}, {2, 3}, {3, 4}}));
  EXPECT_EQ(record<GeometryIn::lines>(Topology::line_loop, 3), (Prims{{1, 2}, {2, 3}, {3, 1}}));
  EXPECT_EQ(record<GeometryIn::triangles>(Topology::triangles, 7), (Prims{{1, 2, 3}, {4, 5, 6}}));
  EXPECT_EQ(record<GeometryIn::triangles>(Topology::triangle_strip, 5), (Prims{{1, 2, 3}, {3, 2, 4}, {3, 4, 5}}));
  EXPECT_EQ(record<GeometryIn::triangles>(Topology::triangle_fan, 5), (Prims{{1, 2, 3}, {1, 3, 4}, {1, 4, 5}}));
  EXPECT_EQ(record<GeometryIn::lines_adjacency>(Topology::lines_adjacency, 9), (Prims{{1, 2, 3, 4}, {5, 6, 7, 8}}));
  EXPECT_EQ(record<GeometryIn::lines_adjacency>(Topology::line_strip_adjacency, 5), (Prims{{1, 2, 3, 4}, {2, 3, 4, 5}}));
  EXPECT_EQ(record<GeometryIn::lines_adjacency>(Topology::line_strip_adjacency, 3), Prims{});
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(Topology::triangles_adjacency, 6), (Prims{{1, 2, 3, 4, 5, 6}}));
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(Topology::triangles_adjacency, 11), (Prims{{1, 2, 3, 4, 5, 6}}));
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(Topology::triangles_adjacency, 12),
            (Prims{{1, 2, 3, 4, 5, 6}, {7, 8, 9, 10, 11, 12}}));
  // Triangle strips with adjacency: piglit primitive-types' expectations (spec table 10.2).
  constexpr auto TSA = Topology::triangle_strip_adjacency;
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(TSA, 5), Prims{});
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(TSA, 6), (Prims{{1, 2, 3, 6, 5, 4}}));
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(TSA, 7), (Prims{{1, 2, 3, 6, 5, 4}}));
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(TSA, 8), (Prims{{1, 2, 3, 7, 5, 4}, {5, 1, 3, 6, 7, 8}}));
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(TSA, 10),
            (Prims{{1, 2, 3, 7, 5, 4}, {5, 1, 3, 6, 7, 9}, {5, 3, 7, 10, 9, 8}}));
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(TSA, 12),
            (Prims{{1, 2, 3, 7, 5, 4}, {5, 1, 3, 6, 7, 9}, {5, 3, 7, 11, 9, 8}, {9, 5, 7, 10, 11, 12}}));
}

TEST(GeometryStage, StripParityRestartsAfterPrimitiveRestart) {
  // tri-strip-ordering-with-prim-restart: one draw, two 3-triangle strips.
  const uint32_t R = 0xFFFFFFFFu;
  const std::vector<uint32_t> idx = {0, 1, 2, 3, 4, R, 5, 6, 7, 8, 9};
  EXPECT_EQ(record<GeometryIn::triangles>(Topology::triangle_strip, 10, &idx, PrimitiveRestart::fixed_index),
            (Prims{{1, 2, 3}, {3, 2, 4}, {3, 4, 5}, {6, 7, 8}, {8, 7, 9}, {8, 9, 10}}));
  const std::vector<uint32_t> adj = {0, 1, 2, 3, 4, 5, R, 6, 7, 8, 9, 10, 11, 12, 13};
  EXPECT_EQ(record<GeometryIn::triangles_adjacency>(Topology::triangle_strip_adjacency, 14, &adj,
                                                     PrimitiveRestart::fixed_index),
            (Prims{{1, 2, 3, 6, 5, 4}, {7, 8, 9, 13, 11, 10}, {11, 7, 9, 12, 13, 14}}));
}

// 32-bit indices of a list mode without restart are the primitives as they stand, and the
// draw reads them in place (assemble_primitives); with restart on (and no restart value in
// them) the same indices go through assembly. Both give the primitives of the indices, in
// order, with the trailing indices of an incomplete primitive ignored.
TEST(GeometryStage, IndexedListsGiveTheSamePrimitivesReadInPlaceOrAssembled) {
  std::vector<uint32_t> idx;
  Prims points;
  for (uint32_t i = 13; i-- > 0;) {  // 12 .. 0: not the identity order
    idx.push_back(i);
    points.push_back({static_cast<int>(i) + 1});
  }
  for (PrimitiveRestart restart : {PrimitiveRestart::off, PrimitiveRestart::fixed_index}) {
    SCOPED_TRACE(restart == PrimitiveRestart::off ? "in place" : "assembled");
    EXPECT_EQ(record<GeometryIn::points>(Topology::points, 13, &idx, restart), points);
    EXPECT_EQ(record<GeometryIn::lines>(Topology::lines, 13, &idx, restart),
              (Prims{{13, 12}, {11, 10}, {9, 8}, {7, 6}, {5, 4}, {3, 2}}));
    EXPECT_EQ(record<GeometryIn::triangles>(Topology::triangles, 13, &idx, restart),
              (Prims{{13, 12, 11}, {10, 9, 8}, {7, 6, 5}, {4, 3, 2}}));
    EXPECT_EQ(record<GeometryIn::lines_adjacency>(Topology::lines_adjacency, 13, &idx, restart),
              (Prims{{13, 12, 11, 10}, {9, 8, 7, 6}, {5, 4, 3, 2}}));
    EXPECT_EQ(record<GeometryIn::triangles_adjacency>(Topology::triangles_adjacency, 13, &idx, restart),
              (Prims{{13, 12, 11, 10, 9, 8}, {7, 6, 5, 4, 3, 2}}));
  }
}

TEST(GeometryStage, ModeMustMatchTheInputPrimitive) {
  std::vector<std::array<int, 6>> log(64);
  std::atomic<int> calls{0};
  Recorder<GeometryIn::triangles_adjacency> prog;
  prog.log = &log;
  prog.calls = &calls;
  std::vector<Recorder<GeometryIn::triangles_adjacency>::Attribs<float>> v(6);
  Texture color(Format::rgba8, 8, 8);
  Framebuffer fb;
  fb.color[0] = &color;
  DrawState s;
  s.viewport = {0, 0, 8, 8};
  Renderer r(1);
  EXPECT_THROW(r.draw_arrays(s, fb, prog, std::span<const Recorder<GeometryIn::triangles_adjacency>::Attribs<float>>(v),
                             Topology::triangles, 0, 6),
               Error);
  EXPECT_EQ(calls.load(), 0);
}

// ---- Rasterizing what the geometry stage emits ----

// Emits, per input triangle, the triangle itself as a strip of 3 (pass-through), and
// optionally extra vertices beyond max_vertices or short strips.
struct PassThrough {
  static constexpr GeometryIn geometry_in = GeometryIn::triangles_adjacency;
  static constexpr GeometryOut geometry_out = GeometryOut::triangle_strip;
  static constexpr int max_vertices = 3;
  static constexpr int outputs = 2;
  int extra = 0;  // vertices emitted after the triangle (ignored beyond max_vertices)
  template <class T> struct Attribs { tvec4<T> position; };
  template <class T> struct Varyings {};
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>&, tvec4<T>& gl_Position) const {
    gl_Position = in.position;
  }
  void geometry(const GeometryInputs<Varyings<float>, 6>& in, GeometryOutputs<Varyings<float>>& out) const {
    for (int i = 0; i < 6; i += 2) {
      out.gl_Position = in.gl_in[i].gl_Position;
      out.EmitVertex();
    }
    for (int i = 0; i < extra; ++i) out.EmitVertex();
  }
  template <class T>
  void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 2>& out) const {
    // Red where back-facing; id + 1 in the second output.
    out.color[0] = tvec4<T>(select(mask_t<T>(gl.gl_FrontFacing), T(0.0f), T(1.0f)), T(0.0f), T(0.0f), T(1.0f));
    out.ucolor[1] = int_t<T>(gl.gl_PrimitiveID + 1);
  }
};
using PV = PassThrough::Attribs<float>;

// PassThrough's vertex and fragment stages without its geometry stage.
struct NoGs {
  static constexpr int outputs = 2;
  template <class T> using Attribs = PassThrough::Attribs<T>;
  template <class T> using Varyings = PassThrough::Varyings<T>;
  template <class T> void vertex(const Attribs<T>& in, Varyings<T>& o, tvec4<T>& p) const {
    PassThrough{}.vertex(in, o, p);
  }
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 2>& out) const {
    PassThrough{}.fragment(in, gl, out);
  }
};

// The 12-vertex strip of the spec figure laid out as piglit's triangle-strip-adj test:
// main vertices 0, 2, 4, ... alternate bottom and top rows; odd ones lie outside.
std::vector<PV> strip_adj_12(bool clockwise) {
  std::vector<PV> v(12);
  for (int k = 0; k < 6; ++k) {
    const float x = -0.8f + 0.3f * k;
    const float y = (k % 2 == 0) == clockwise ? -0.5f : 0.5f;
    v[static_cast<size_t>(2 * k)].position = tvec4<float>(x, y, 0.0f, 1.0f);
    v[static_cast<size_t>(2 * k + 1)].position = tvec4<float>(x + 0.15f, y * 1.8f, 0.0f, 1.0f);
  }
  return v;
}

TEST(GeometryStage, StripWithAdjacencyKeepsTheStripsWinding) {
  // triangle-strip-adj-orientation: all generated triangles are clockwise, so every
  // fragment is back-facing, with the geometry stage and without it.
  CountTarget t(64, 64);
  Texture color(Format::rgba8, 64, 64);
  Framebuffer fb;
  fb.color[0] = &color;
  fb.color[1] = &t.id;
  Renderer r(2);
  const std::vector<PV> v = strip_adj_12(true);
  for (int pass = 0; pass < 2; ++pass) {
    r.clear(color, glm::vec4(0.0f));
    r.clear_uint(t.id, 0);
    if (pass == 0) {
      r.draw_arrays(t.state, fb, PassThrough{}, std::span<const PV>(v), Topology::triangle_strip_adjacency, 0, 12);
    } else {
      // Without a geometry stage (a program without one, same fragment stage).
      r.draw_arrays(t.state, fb, NoGs{}, std::span<const PV>(v), Topology::triangle_strip_adjacency, 0, 12);
    }
    int drawn = 0;
    std::array<int, 5> per_id{};
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x) {
        const uint32_t id = t.id.read_uint(x, y);
        if (!id) continue;
        ++drawn;
        ASSERT_LT(id, 5u);
        ++per_id[id];
        EXPECT_EQ(color.read(x, y).r, 1.0f) << "front-facing fragment at " << x << "," << y << " pass " << pass;
      }
    }
    EXPECT_GT(drawn, 200);
    for (int i = 1; i <= 4; ++i) EXPECT_GT(per_id[static_cast<size_t>(i)], 10) << "triangle " << i - 1;
  }
}

TEST(GeometryStage, AdjacentVerticesIgnoredWithoutGeometryStage) {
  // ignore-adjacent-vertices: an adjacency draw rasterizes exactly as its base mode
  // drawn with the main vertices only.
  CountTarget a(48, 48), b(48, 48);
  Renderer r(2);
  std::vector<CountVertex> adj, base;
  for (int i = 0; i < 6; ++i) {
    const float x = -0.9f + 0.3f * i, y = (i % 2) ? 0.8f : -0.7f;
    adj.push_back(pv(x, y));
    adj.push_back(pv(123.0f, -77.0f));  // adjacent: far outside, must not matter
    base.push_back(pv(x, y));
  }
  draw(r, a.state, a.fb, CountProgram{}, adj, Topology::triangle_strip_adjacency);
  draw(r, b.state, b.fb, CountProgram{}, base, Topology::triangle_strip);
  EXPECT_EQ(hash(a.count), hash(b.count));
  EXPECT_GT(r.last_draw().fragments, 100u);
  // Triangles with adjacency: 0, 2, 4 of each six.
  CountTarget c(48, 48), d(48, 48);
  std::vector<CountVertex> tri_adj = {pv(-1, -1), pv(5, 5), pv(1, -1), pv(-5, 5), pv(0, 1), pv(9, 9)};
  draw(r, c.state, c.fb, CountProgram{}, tri_adj, Topology::triangles_adjacency);
  draw(r, d.state, d.fb, CountProgram{}, {pv(-1, -1), pv(1, -1), pv(0, 1)}, Topology::triangles);
  EXPECT_EQ(hash(c.count), hash(d.count));
  // Lines with adjacency: the middle two of each four.
  CountTarget e(48, 48), f(48, 48);
  draw(r, e.state, e.fb, CountProgram{}, {pv(9, 9), pv(-0.8f, -0.3f), pv(0.7f, 0.6f), pv(-9, 3)},
       Topology::lines_adjacency);
  draw(r, f.state, f.fb, CountProgram{}, {pv(-0.8f, -0.3f), pv(0.7f, 0.6f)}, Topology::lines);
  EXPECT_EQ(hash(e.count), hash(f.count));
  EXPECT_GT(r.last_draw().fragments, 30u);
}

TEST(GeometryStage, MaxVerticesEnforcedAndOrderKeptForAnyThreadCount) {
  // Many overlapping triangles with distinct ids; the last one drawn wins each pixel,
  // so any reordering of the emitted primitives changes the id image.
  std::vector<PV> v;
  for (int i = 0; i < 3000; ++i) {
    const float a = 0.37f * i, s = 0.3f + 0.6f * ((i * 7919) % 1000) / 1000.0f;
    for (int k = 0; k < 6; ++k) {
      const float ang = a + 2.0944f * (k / 2);
      PV p;
      p.position = tvec4<float>(s * std::cos(ang), s * std::sin(ang), 0.0f, 1.0f);
      v.push_back(p);
    }
  }
  uint64_t reference = 0;
  for (int threads : {1, 2, 16}) {
    CountTarget t(96, 96);
    Texture color(Format::rgba8, 96, 96);
    Framebuffer fb;
    fb.color[0] = &color;
    fb.color[1] = &t.id;
    Renderer r(threads);
    PassThrough prog;
    prog.extra = 5;  // ignored: max_vertices is 3
    r.draw_arrays(t.state, fb, prog, std::span<const PV>(v), Topology::triangles_adjacency, 0, v.size());
    EXPECT_EQ(r.last_draw().geometry_invocations, 3000u);
    EXPECT_EQ(r.last_draw().geometry_vertices, 9000u);
    EXPECT_EQ(r.last_draw().geometry_vertices_ignored, 15000u);
    EXPECT_EQ(r.last_draw().primitives_out, 3000u);
    const uint64_t h = hash(t.id);
    if (threads == 1) reference = h;
    EXPECT_EQ(h, reference) << threads << " threads";
  }
}

// Emits line strips and short strips: a strip of one vertex makes no line; the last strip
// ends by itself.
struct Strips {
  static constexpr GeometryIn geometry_in = GeometryIn::points;
  static constexpr GeometryOut geometry_out = GeometryOut::line_strip;
  static constexpr int max_vertices = 8;
  template <class T> struct Attribs { tvec4<T> position; };
  template <class T> struct Varyings {};
  template <class T> void vertex(const Attribs<T>& in, Varyings<T>&, tvec4<T>& p) const { p = in.position; }
  void geometry(const GeometryInputs<Varyings<float>, 1>& in, GeometryOutputs<Varyings<float>>& out) const {
    const tvec4<float> c = in.gl_in[0].gl_Position;
    out.gl_Position = c;  // a strip of one vertex: nothing
    out.EmitVertex();
    out.EndPrimitive();
    for (int i = 0; i < 3; ++i) {  // a strip of three: two segments
      out.gl_Position = tvec4<float>(c.x + 0.2f * i, c.y + 0.1f * (i % 2), 0.0f, 1.0f);
      out.EmitVertex();
    }
    out.EndPrimitive();
    out.gl_Position = tvec4<float>(c.x, c.y - 0.3f, 0.0f, 1.0f);  // two more, left open
    out.EmitVertex();
    out.gl_Position = tvec4<float>(c.x + 0.4f, c.y - 0.3f, 0.0f, 1.0f);
    out.EmitVertex();
  }
  template <class T>
  void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>&, FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(T(1.0f));
  }
};

TEST(GeometryStage, StripsTooShortAreDroppedAndTheLastEndsImplicitly) {
  Texture color(Format::rgba8, 64, 64);
  Framebuffer fb;
  fb.color[0] = &color;
  DrawState s;
  s.viewport = {0, 0, 64, 64};
  Renderer r(2);
  std::vector<Strips::Attribs<float>> v(2);
  v[0].position = tvec4<float>(-0.6f, 0.2f, 0.0f, 1.0f);
  v[1].position = tvec4<float>(0.1f, 0.5f, 0.0f, 1.0f);
  r.draw_arrays(s, fb, Strips{}, std::span<const Strips::Attribs<float>>(v), Topology::points, 0, 2);
  EXPECT_EQ(r.last_draw().geometry_vertices, 12u);
  EXPECT_EQ(r.last_draw().primitives_out, 6u);  // (2 + 1) segments per invocation
  EXPECT_GT(r.last_draw().fragments, 40u);
}

TEST(GeometryStage, EmittedTrianglesAreClippedLikeAnyOther) {
  // A triangle crossing the near plane, emitted by the geometry stage, draws exactly as
  // the same triangle drawn directly.
  std::vector<PV> adj(6);
  const tvec4<float> p[3] = {{-0.5f, -0.5f, -2.0f, 1.0f}, {0.9f, -0.2f, 0.5f, 1.0f}, {0.0f, 0.8f, 0.3f, 1.0f}};
  for (int i = 0; i < 3; ++i) adj[static_cast<size_t>(2 * i)].position = adj[static_cast<size_t>(2 * i + 1)].position = p[i];
  CountTarget a(40, 40), b(40, 40);
  Renderer r(2);
  a.fb.color[0] = nullptr;
  b.fb.color[0] = nullptr;
  r.draw_arrays(a.state, a.fb, PassThrough{}, std::span<const PV>(adj), Topology::triangles_adjacency, 0, 6);
  std::vector<CountVertex> direct = {pv(p[0].x, p[0].y, p[0].z), pv(p[1].x, p[1].y, p[1].z), pv(p[2].x, p[2].y, p[2].z)};
  draw(r, b.state, b.fb, CountProgram{}, direct);
  EXPECT_EQ(hash(a.id), hash(b.id));
  EXPECT_GT(r.last_draw().fragments, 100u);
}

}  // namespace
}  // namespace xh::test
