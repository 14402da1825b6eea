// Bad input to the core: every invalid draw parameter gives an xh::Error with one clear
// line saying what and where, and draws nothing; never undefined behaviour.
#include <gtest/gtest.h>

#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// Runs f, expects an xh::Error whose message contains `what`, and that the target was
// not touched.
template <class F>
void expect_refused(F f, const std::string& what, const CountTarget& t) {
  const uint64_t before = hash(t.count);
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << what << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
  }
  EXPECT_EQ(hash(t.count), before) << "nothing drawn";
}

const std::vector<CountVertex> kTri = {pv(-1, -1), pv(1, -1), pv(-1, 1)};

TEST(Errors, IndexOutOfRange) {
  CountTarget t(8, 8);
  Renderer r(2);
  const std::vector<uint16_t> idx = {0, 1, 2, 0, 2, 3};
  expect_refused([&] {
    r.draw_elements(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(kTri), Topology::triangles,
                    IndexBuffer{IndexType::u16, idx.data(), idx.size()});
  }, "index 3 at position 5 is out of range for 3 vertices", t);
}

// Indices are checked in chunks on several threads, by their largest index first: the
// error still names the first bad position, wherever the chunks holding bad ones fall.
TEST(Errors, FirstBadIndexOfManyChunks) {
  CountTarget t(8, 8);
  Renderer r(2);
  std::vector<uint32_t> idx(3 * 100000);
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<uint32_t>(i % 3);
  idx[250000] = 7;
  idx[140001] = 5;
  idx[140002] = 9;
  expect_refused([&] {
    r.draw_elements(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(kTri), Topology::triangles,
                    IndexBuffer{IndexType::u32, idx.data(), idx.size()});
  }, "index 5 at position 140001 is out of range for 3 vertices", t);
}

TEST(Errors, ArrayRangeOutOfBounds) {
  CountTarget t(8, 8);
  Renderer r(1);
  expect_refused([&] {
    r.draw_arrays(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(kTri), Topology::triangles, 1, 3);
  }, "out of range for 3 vertices", t);
  expect_refused([&] {
    r.draw_arrays(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(kTri), Topology::triangles,
                  SIZE_MAX, 2);
  }, "out of range", t);
}

TEST(Errors, BadFramebufferAndState) {
  CountTarget t(8, 8);
  Renderer r(1);
  auto go = [&](const DrawState& s, Framebuffer fb) {
    return [&r, s, fb]() mutable { draw(r, s, fb, CountProgram{}, kTri); };
  };
  DrawState zero = t.state;
  zero.viewport = {0, 0, 0, 8};
  expect_refused(go(zero, t.fb), "viewport size 0x8", t);
  Texture small(Format::r32f, 4, 8);
  Framebuffer mismatched = t.fb;
  mismatched.color[2] = &small;
  expect_refused(go(t.state, mismatched), "colour attachment 2 is 4x8", t);
  Texture depth(Format::depth32f, 8, 8);
  Framebuffer depth_as_colour = t.fb;
  depth_as_colour.color[2] = &depth;
  expect_refused(go(t.state, depth_as_colour), "depth format", t);
  Framebuffer colour_as_depth = t.fb;
  colour_as_depth.depth = &t.count;
  expect_refused(go(t.state, colour_as_depth), "depth attachment has the colour format", t);
  expect_refused(go(t.state, Framebuffer{}), "no attachment", t);
  Texture empty;
  Framebuffer with_empty = t.fb;
  with_empty.color[3] = &empty;
  expect_refused(go(t.state, with_empty), "empty texture", t);
  DrawState nan_range = t.state;
  nan_range.depth_far = NAN;
  expect_refused(go(nan_range, t.fb), "depth range", t);
}

TEST(Errors, UnsupportedModesAndFormats) {
  CountTarget t(8, 8);
  Renderer r(1);
  DrawState wide = t.state;
  wide.line_width = 0.0f;
  expect_refused([&] { draw(r, wide, t.fb, CountProgram{}, kTri, Topology::lines); }, "line width", t);
  wide.line_width = 1.0f;
  wide.point_size = 1e9f;
  expect_refused([&] { draw(r, wide, t.fb, CountProgram{}, kTri, Topology::points); }, "point size", t);
  expect_refused([&] { draw(r, t.state, t.fb, CountProgram{}, kTri, static_cast<Topology>(77)); },
                 "unknown primitive mode 77", t);
  expect_refused([&] {
    const uint32_t idx[3] = {0, 1, 2};
    r.draw_elements(t.state, t.fb, CountProgram{}, std::span<const CountVertex>(kTri), Topology::triangles,
                    IndexBuffer{static_cast<IndexType>(9), idx, 3});
  }, "unsupported index type", t);
  EXPECT_THROW(Texture(static_cast<Format>(42), 4, 4), Error);
  EXPECT_THROW(Texture(Format::rgba8, 0, 4), Error);
  EXPECT_THROW(Texture(Format::rgba8, 4, kMaxTextureSize + 1), Error);
  EXPECT_THROW(Renderer(-1), Error);
}

TEST(Errors, EmptyDrawsAreNotErrors) {
  CountTarget t(8, 8);
  Renderer r(1);
  std::vector<CountVertex> none;
  draw(r, t.state, t.fb, CountProgram{}, none);
  draw(r, t.state, t.fb, CountProgram{}, {pv(0, 0), pv(1, 1)});  // an incomplete triangle
  EXPECT_EQ(r.last_draw().primitives_in, 0u);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) EXPECT_EQ(t.at(x, y), 0.0f);
}

}  // namespace
}  // namespace xh::test
