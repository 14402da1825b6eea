// A draw's attributes from separate arrays and constants (vertex_arrays.h) against the same
// values in one interleaved array.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// Every float of every attribute reaches the image: the colour mixes them, and `sign`
// says whether the vertex stage saw `s` as -0 (1 / s is -inf) or +0.
struct Mix {
  template <class T> struct Attribs {
    tvec4<T> position;  // clip space
    tvec3<T> normal;
    tvec2<T> uv;
    T s;
  };
  template <class T> struct Varyings {
    tvec4<T> c;
    T sign;
  };
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    gl_Position = in.position;
    out.c = tvec4<T>(in.normal.x + in.uv.x, in.normal.y * in.uv.y, in.normal.z, in.s);
    out.sign = clamp(T(1.0f) / in.s, -1.0f, 1.0f);
  }
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&, FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(in.c.x, in.c.y, in.c.z + in.c.w, in.sign);
  }
};
using MixVertex = Mix::Attribs<float>;

struct P3 {
  float x, y, z;
};
struct P2 {
  float x, y;
};

// A grid of triangles with values that differ per vertex, over several vertex chunks.
struct Grid {
  static constexpr int kN = 48;  // (kN + 1)^2 = 2401 vertices: three chunks of 1024
  std::vector<glm::vec4> pos;
  std::vector<P3> normal;
  std::vector<P2> uv;
  std::vector<uint32_t> idx;
  Grid() {
    for (int j = 0; j <= kN; ++j) {
      for (int i = 0; i <= kN; ++i) {
        const float x = float(i) / kN * 2.0f - 1.0f, y = float(j) / kN * 2.0f - 1.0f;
        pos.push_back(glm::vec4(x + 0.01f * std::sin(float(7 * j)), y, 0.3f * x * y, 1.0f + 0.1f * x));
        normal.push_back({std::sin(float(i + 3 * j)), std::cos(float(2 * i - j)), 0.25f + 0.001f * float(i * j)});
        uv.push_back({float(i) / 7.0f, float(j) / 3.0f});
      }
    }
    for (int j = 0; j < kN; ++j) {
      for (int i = 0; i < kN; ++i) {
        const uint32_t a = uint32_t(j * (kN + 1) + i), b = a + 1, c = a + kN + 1, d = c + 1;
        idx.insert(idx.end(), {a, b, d, a, d, c});
      }
    }
  }
  size_t size() const { return pos.size(); }
  // The same values from separate arrays, with s[v] as vertex v's s (s must outlive them).
  VertexArrays<MixVertex> arrays(const std::vector<float>& s) const {
    VertexArrays<MixVertex> va(size());
    va.array(&MixVertex::position, std::span<const glm::vec4>(pos))
        .array(&MixVertex::normal, std::span<const P3>(normal))
        .array(&MixVertex::uv, std::span<const P2>(uv))
        .array(&MixVertex::s, std::span<const float>(s));
    return va;
  }
  // The indices with two of every five rows of quads left out: the row of 49 vertices
  // between them is unreferenced, so the runs after it start at vertices that are not
  // multiples of 16.
  std::vector<uint32_t> without_rows() const {
    std::vector<uint32_t> out;
    for (size_t q = 0; q < idx.size() / 6; ++q) {
      const size_t row = q / kN;
      if (row % 5 == 1 || row % 5 == 2) continue;
      out.insert(out.end(), idx.begin() + std::ptrdiff_t(6 * q), idx.begin() + std::ptrdiff_t(6 * q + 6));
    }
    return out;
  }
  // The same values as one interleaved array, with s[v] as vertex v's s.
  std::vector<MixVertex> interleaved(const std::vector<float>& s) const {
    std::vector<MixVertex> out(size());
    for (size_t v = 0; v < size(); ++v) {
      out[v].position = tvec4<float>(pos[v].x, pos[v].y, pos[v].z, pos[v].w);
      out[v].normal = tvec3<float>(normal[v].x, normal[v].y, normal[v].z);
      out[v].uv = tvec2<float>(uv[v].x, uv[v].y);
      out[v].s = s[v];
    }
    return out;
  }
};

// Two targets of one size, cleared alike: the interleaved array's draw goes to a, the
// arrays' to b.
struct Targets {
  static constexpr int w = 150, h = 90;
  Texture a{Format::rgba32f, w, h}, b{Format::rgba32f, w, h};
  Framebuffer fa, fb;
  DrawState s;
  Targets() {
    s.viewport = {0, 0, w, h};
    fa.color[0] = &a;
    fb.color[0] = &b;
    clear();
  }
  void clear() {
    a.clear(glm::vec4(5.0f));
    b.clear(glm::vec4(5.0f));
  }
};

TEST(VertexArrays, DrawTheBytesOfTheSameValuesInterleaved) {
  const Grid g;
  const float s_value = -0.0f;  // a constant's sign bit survives
  const std::vector<MixVertex> inter = g.interleaved(std::vector<float>(g.size(), s_value));
  VertexArrays<MixVertex> va(g.size());
  va.array(&MixVertex::position, std::span<const glm::vec4>(g.pos))
      .array(&MixVertex::normal, std::span<const P3>(g.normal))
      .array(&MixVertex::uv, std::span<const P2>(g.uv))
      .constant(&MixVertex::s, s_value);
  for (size_t v : {size_t(0), size_t(1234), g.size() - 1}) {
    const MixVertex a = va.vertex(v);
    EXPECT_EQ(std::memcmp(&a, &inter[v], sizeof(a)), 0) << "vertex " << v;
  }
  const IndexBuffer ib{IndexType::u32, g.idx.data(), g.idx.size()};
  const int w = Targets::w, h = Targets::h;
  for (ShadingPath path : {ShadingPath::simd, ShadingPath::scalar}) {
    for (int threads : {1, 2}) {
      Renderer r(threads);
      r.set_shading_path(path);
      Targets t;
      const Texture &a = t.a, &b = t.b;
      const DrawState& s = t.s;
      Framebuffer &fa = t.fa, &fb = t.fb;
      r.draw_elements(s, fa, Mix{}, std::span<const MixVertex>(inter), Topology::triangles, ib);
      const DrawStats da = r.last_draw();
      r.draw_elements(s, fb, Mix{}, va, Topology::triangles, ib);
      const DrawStats db = r.last_draw();
      EXPECT_EQ(hash(a), hash(b)) << "path " << int(path) << ", " << threads << " threads";
      EXPECT_EQ(da.vertices_shaded, db.vertices_shaded);
      EXPECT_EQ(da.fragments, db.fragments);
      EXPECT_GT(db.fragments, uint64_t(w * h / 2));
      // The vertex stage saw -0 (1 / s = -inf, clamped to -1), from both.
      EXPECT_EQ(b.read(w / 2, h / 2).a, -1.0f);
      // Arrays drawn by glDrawArrays too: the first 300 vertices as points.
      t.clear();
      r.draw_arrays(s, fa, Mix{}, std::span<const MixVertex>(inter), Topology::points, 0, 300);
      r.draw_arrays(s, fb, Mix{}, va, Topology::points, 0, 300);
      EXPECT_EQ(hash(a), hash(b)) << "points, path " << int(path);
      EXPECT_GT(r.last_draw().fragments, 100u);
    }
  }
}

// The vertex stage reads 16 consecutive vertices from the arrays with whole-vector loads
// (consecutive_lanes, with AVX-512) and other groups lane by lane: an array of one float
// too, and an index buffer that leaves vertices out (so some groups have gaps, and others
// are runs that start at any vertex), give the interleaved array's bytes.
TEST(VertexArrays, RunsAndGapsDrawTheBytesOfTheSameValuesInterleaved) {
  const Grid g;
  std::vector<float> sv(g.size());
  for (size_t v = 0; v < g.size(); ++v) sv[v] = v % 3 == 0 ? -0.0f : 0.5f + 0.001f * float(v);
  const std::vector<MixVertex> inter = g.interleaved(sv);
  const VertexArrays<MixVertex> va = g.arrays(sv);
  const std::vector<uint32_t> idx = g.without_rows();
  std::vector<bool> used(g.size(), false);
  for (uint32_t i : idx) used[i] = true;
  const uint64_t referenced = uint64_t(std::count(used.begin(), used.end(), true));
  EXPECT_EQ(referenced, g.size() - 11 * (Grid::kN + 1));  // rows 2, 7, ..., 47 and the top row
  const IndexBuffer ib{IndexType::u32, idx.data(), idx.size()};
  const int w = Targets::w, h = Targets::h;
  for (int threads : {1, 2}) {
    Renderer r(threads);
    Targets t;
    const Texture& b = t.b;
    r.draw_elements(t.s, t.fa, Mix{}, std::span<const MixVertex>(inter), Topology::triangles, ib);
    const DrawStats da = r.last_draw();
    r.draw_elements(t.s, t.fb, Mix{}, va, Topology::triangles, ib);
    const DrawStats db = r.last_draw();
    EXPECT_EQ(hash(t.a), hash(b)) << threads << " threads";
    EXPECT_EQ(da.vertices_shaded, db.vertices_shaded);
    EXPECT_EQ(db.vertices_shaded, referenced);
    EXPECT_GT(db.fragments, uint64_t(w * h / 3));
    // The arrays' -0s reached the vertex stage as -0 (1 / s = -inf, clamped to -1: some
    // pixels' interpolated sign is negative), their other values as positive (+1).
    bool neg = false, pos = false;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float sign = b.read(x, y).a;
        neg = neg || sign < 0.0f;
        pos = pos || (sign > 0.0f && sign <= 1.0f);
      }
    }
    EXPECT_TRUE(neg && pos);
  }
}

// N varying floats, each a different mix of the attributes: records of 4 + N floats.
template <int N>
struct Spread {
  template <class T> using Attribs = Mix::Attribs<T>;
  template <class T> struct Varyings {
    T v[N];
  };
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    gl_Position = in.position;
    for (int i = 0; i < N; ++i) out.v[i] = in.normal.x * float(i + 1) + in.uv.y - in.s * float(3 * i);
  }
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&, FragmentOutputs<T, 1>& out) const {
    out.color[0] = tvec4<T>(in.v[0], in.v[N - 1], T(0.0f), T(1.0f));
  }
};

// The AVX-512 vertex stage writes each vertex's record whole (one masked store per 16
// floats), and runs of 16 consecutive vertices that start at a multiple of 16 with
// streaming stores of whole lines (stream_run_avx512). Every record width across the 16-float
// boundaries, from arrays and from an interleaved array, with every vertex referenced (the
// runs streamed) and with rows left out (runs at any vertex, and gaps), gives the bytes of
// the lane-by-lane stores of the portable build and of the reference path.
template <int N>
void expect_records_match() {
  const Grid g;
  std::vector<float> sv(g.size());
  for (size_t v = 0; v < g.size(); ++v) sv[v] = 0.25f + 0.001f * float(v);
  const std::vector<MixVertex> inter = g.interleaved(sv);
  const VertexArrays<MixVertex> va = g.arrays(sv);
  const std::vector<uint32_t> gaps = g.without_rows();
  const std::vector<uint32_t>* lists[] = {&g.idx, &gaps};
  for (const std::vector<uint32_t>* idx : lists) {
    const IndexBuffer ib{IndexType::u32, idx->data(), idx->size()};
    for (bool arrays : {true, false}) {
      auto records = [&](Isa isa, ShadingPath path) {
        Renderer r(2);
        r.set_isa(isa);
        r.set_shading_path(path);
        Targets t;
        DrawTrace tr;
        r.set_trace(&tr);
        if (arrays) r.draw_elements(t.s, t.fa, Spread<N>{}, va, Topology::triangles, ib);
        else r.draw_elements(t.s, t.fa, Spread<N>{}, std::span<const MixVertex>(inter), Topology::triangles, ib);
        r.set_trace(nullptr);
        EXPECT_EQ(tr.vertex_stride, 4 + N);
        return std::make_pair(tr.vertex_out, tr.vertex_shaded);
      };
      const auto wide = records(Isa::avx512, ShadingPath::simd);
      const auto generic = records(Isa::generic, ShadingPath::simd);
      const auto reference = records(Isa::generic, ShadingPath::scalar);
      const std::string what = std::to_string(4 + N) + "-float records, " + (arrays ? "arrays" : "interleaved") +
                               (idx == &gaps ? ", rows left out" : ", every vertex");
      ASSERT_EQ(wide.first.size(), g.size() * (4 + N)) << what;
      EXPECT_EQ(wide.second, generic.second) << what;
      EXPECT_EQ(wide.second, reference.second) << what;
      EXPECT_EQ(std::count(wide.second.begin(), wide.second.end(), uint8_t(1)),
                idx == &gaps ? std::ptrdiff_t(g.size() - 11 * (Grid::kN + 1)) : std::ptrdiff_t(g.size()))
          << what;
      EXPECT_EQ(std::memcmp(wide.first.data(), generic.first.data(), wide.first.size() * sizeof(float)), 0) << what;
      EXPECT_EQ(std::memcmp(wide.first.data(), reference.first.data(), wide.first.size() * sizeof(float)), 0) << what;
    }
  }
}

TEST(VertexArrays, RecordsOfEveryWidthAreStoredAsTheReferencePathStoresThem) {
  if (!cpu_has_avx512()) {
    GTEST_SKIP() << "this processor has no AVX-512 (F, BW, DQ, VL): only the portable stores can run here";
  }
  expect_records_match<1>();   // 5 floats
  expect_records_match<12>();  // 16: one whole store
  expect_records_match<13>();  // 17: a second store of one float
  expect_records_match<29>();  // 33: three stores
}

TEST(VertexArrays, TheLastBindingOfAnAttributeIsWhatItReads) {
  std::vector<glm::vec4> pos = {glm::vec4(1, 2, 3, 4), glm::vec4(5, 6, 7, 8)};
  std::vector<P2> uv = {{0.5f, 0.25f}, {0.75f, 1.5f}};
  VertexArrays<MixVertex> va(2);
  // Unbound floats are 0.
  EXPECT_EQ(va.vertex(1).normal.y, 0.0f);
  EXPECT_EQ(va.vertex(1).s, 0.0f);
  va.array(&MixVertex::position, std::span<const glm::vec4>(pos)).constant(&MixVertex::uv, P2{9.0f, 8.0f});
  EXPECT_EQ(va.vertex(1).position.z, 7.0f);
  EXPECT_EQ(va.vertex(1).uv.x, 9.0f);
  EXPECT_FALSE(va.from_array(4 + 3));  // uv.x: floats 0-3 position, 4-6 normal, 7-8 uv
  va.array(&MixVertex::uv, std::span<const P2>(uv));  // enabled: the array replaces the constant
  EXPECT_TRUE(va.from_array(7));
  EXPECT_EQ(va.vertex(1).uv.y, 1.5f);
  va.constant(&MixVertex::position, glm::vec4(-1.0f));  // disabled: back to a constant
  EXPECT_EQ(va.vertex(1).position.z, -1.0f);
  EXPECT_EQ(va.arrays(), 1);
  EXPECT_EQ(va.vertex(0).uv.x, 0.5f);
}

// An array shorter than the vertices drawn from is refused, with what and how many.
TEST(VertexArrays, AShortArrayIsRefused) {
  std::vector<glm::vec4> pos(3, glm::vec4(0.0f));
  VertexArrays<MixVertex> va(4);
  try {
    va.array(&MixVertex::position, std::span<const glm::vec4>(pos));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("floats 0..3 holds 3 vertices, fewer than the 4"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(va.arrays(), 0);
}

// Indices are checked against the arrays' vertex count, as against an interleaved array's.
TEST(VertexArrays, IndicesAreCheckedAgainstTheVertexCount) {
  std::vector<glm::vec4> pos(3, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f));
  VertexArrays<MixVertex> va(3);
  va.array(&MixVertex::position, std::span<const glm::vec4>(pos));
  const std::vector<uint32_t> idx = {0, 1, 3};
  const IndexBuffer ib{IndexType::u32, idx.data(), idx.size()};
  Texture t(Format::rgba32f, 8, 8);
  Framebuffer fb;
  fb.color[0] = &t;
  DrawState s;
  s.viewport = {0, 0, 8, 8};
  Renderer r(1);
  try {
    r.draw_elements(s, fb, Mix{}, va, Topology::triangles, ib);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("index 3 at position 2 is out of range for 3 vertices"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace xh::test
