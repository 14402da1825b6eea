// Shared test programs and helpers: programs that take clip-space positions directly
// (so a test controls x, y, z and w exactly), and hashing of render targets.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "rasterizer/renderer.h"

namespace xh::test {

// Passes clip-space positions through and interpolates a vec4 colour.
struct ColorProgram {
  template <class T> struct Attribs {
    tvec4<T> position;  // clip space
    tvec4<T> color;
  };
  template <class T> struct Varyings { tvec4<T> color; };
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    out.color = in.color;
    gl_Position = in.position;
  }
  template <class T>
  void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>&,
                FragmentOutputs<T, 1>& out) const {
    out.color[0] = in.color;
  }
};
using ColorVertex = ColorProgram::Attribs<float>;

// Writes 1 to output 0 (for additive overdraw counts in an R32F target) and
// gl_PrimitiveID + 1 to output 1 (an R32UI id target; 0 = nothing drawn).
struct CountProgram {
  static constexpr int outputs = 2;
  template <class T> struct Attribs { tvec4<T> position; };
  template <class T> struct Varyings {};
  template <class T>
  void vertex(const Attribs<T>& in, Varyings<T>&, tvec4<T>& gl_Position) const {
    gl_Position = in.position;
  }
  template <class T>
  void fragment(const Varyings<T>&, const FragmentInputs<T, Varyings<T>>& gl,
                FragmentOutputs<T, 2>& out) const {
    out.color[0] = tvec4<T>(T(1.0f));
    out.ucolor[1] = int_t<T>(gl.gl_PrimitiveID + 1);
  }
};
using CountVertex = CountProgram::Attribs<float>;

inline ColorVertex cv(float x, float y, float z, float w, float r, float g, float b, float a = 1.0f) {
  ColorVertex v;
  v.position = tvec4<float>(x, y, z, w);
  v.color = tvec4<float>(r, g, b, a);
  return v;
}
inline CountVertex pv(float x, float y, float z = 0.0f, float w = 1.0f) {
  CountVertex v;
  v.position = tvec4<float>(x, y, z, w);
  return v;
}

// NDC of a window position for a viewport of size w x h at the origin.
inline float ndc_x(double x, int w) { return static_cast<float>(x / w * 2.0 - 1.0); }
inline float ndc_y(double y, int h) { return static_cast<float>(y / h * 2.0 - 1.0); }

// FNV-1a over a texture's visible bytes: golden values and equality checks.
inline uint64_t hash(const Texture& t) {
  uint64_t h = 1469598103934665603ull;
  for (std::byte b : t.bytes()) {
    h ^= static_cast<uint8_t>(b);
    h *= 1099511628211ull;
  }
  return h;
}

// A count target (R32F, additive) plus an id target (R32UI) of one size.
struct CountTarget {
  Texture count, id;
  Framebuffer fb;
  DrawState state;
  CountTarget(int w, int h) : count(Format::r32f, w, h), id(Format::r32ui, w, h) {
    count.clear(glm::vec4(0.0f));
    id.clear_uint(0);
    fb.color[0] = &count;
    fb.color[1] = &id;
    state.viewport = {0, 0, w, h};
    state.blend[0] = BlendState::additive();
  }
  float at(int x, int y) const { return count.read(x, y).r; }
};

template <class P>
void draw(Renderer& r, const DrawState& s, Framebuffer& fb, const P& prog,
          const std::vector<attribs_t<P>>& v, Topology mode = Topology::triangles) {
  r.draw_arrays(s, fb, prog, std::span<const attribs_t<P>>(v), mode, 0, v.size());
}

}  // namespace xh::test
