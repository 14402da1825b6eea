// Tracing a draw (Renderer::set_trace): what each stage produced, for teaching and for
// following one pixel. A GL tool shows the framebuffer at the end of a draw; a CPU
// pipeline can also show what happened on the way: which samples each primitive covered,
// how often each pixel was shaded, which lanes of a 2x2 quad ran only as helpers, and the
// fate of every fragment that reached one pixel.
//
// A trace accumulates over the draws it is attached to (a mesh drawn in parts is one
// trace), and costs nothing when none is attached: only the reference shading path (one
// fragment at a time) has the hooks, and a traced draw takes that path. Traced draws give
// the same image as untraced ones, as the two paths do.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rasterizer/setup.h"

namespace xh {

// One fragment that reached the probed pixel, in the order the pipeline processed it.
struct FragmentRecord {
  enum class Fate : uint8_t {
    early_depth_fail,  // the early depth test rejected it before the fragment stage
    discarded,         // the fragment stage discarded it
    late_depth_fail,   // the depth test after the fragment stage rejected it
    written,           // it reached the output merge: blended and written
  };
  int draw = 0;            // index of the draw within the trace
  uint32_t primitive = 0;  // gl_PrimitiveID
  PrimKind kind = PrimKind::triangle;
  bool front = true;       // gl_FrontFacing
  bool helpers_in_quad = false;  // its 2x2 quad ran helper lanes (uncovered neighbours)
  float frag_coord[4] = {};      // gl_FragCoord
  bool depth_tested = false;
  float depth_before = 0.0f;  // the depth buffer's value when it arrived
  float depth = 0.0f;         // the depth it was tested with (gl_FragCoord.z or gl_FragDepth)
  Fate fate = Fate::written;
  std::vector<float> varyings;  // the fragment stage's inputs, interpolated (empty if not shaded)
  std::vector<float> outputs;   // 4 per colour output, as the fragment stage wrote them
};

const char* fate_name(FragmentRecord::Fate f);

struct DrawTrace {
  // ---- set by the caller ----
  // The pixel to follow, in window coordinates of the draws' framebuffer (y up); -1: none.
  int probe_x = -1, probe_y = -1;

  // ---- filled by the draws ----
  int draws = 0;
  int width = 0, height = 0;  // of the framebuffer, the size of every map
  // Per pixel (row-major, bottom row first, as the framebuffer):
  std::vector<uint32_t> rasterized;  // samples covered by some primitive (before any depth test)
  std::vector<uint32_t> shaded;      // fragments the fragment stage ran for (overdraw)
  std::vector<uint32_t> helpers;     // helper invocations: uncovered lanes of a covered 2x2 quad
  std::vector<uint32_t> written;     // fragments that passed every test and were merged
  std::vector<uint32_t> primitive;   // gl_PrimitiveID + 1 of the last fragment written (0: none)
  std::vector<uint32_t> draw;        // draw index + 1 of that fragment
  std::vector<FragmentRecord> probe;

  // The vertex stage's outputs: vertex_stride floats per vertex of the vertex buffer
  // (gl_Position, then the varyings in declaration order); vertex_shaded[v] != 0 for the
  // vertices some draw referenced (the others hold zeros).
  int vertex_stride = 0;
  std::vector<float> vertex_out;
  std::vector<uint8_t> vertex_shaded;
  // GLSL declarations of the vertex stage's outputs and the fragment stage's inputs
  // ("vec3 n; vec3 e;"), from the program's varying_decl / fragment_decl where it has them.
  std::string vertex_decl, fragment_decl;

  // The geometry stage's output, over every traced draw that had one: geometry_stride
  // floats per emitted vertex (gl_Position, then its outputs), geometry_per_prim vertex
  // indices per emitted primitive, and the input primitive each came from.
  uint64_t geometry_inputs = 0;  // invocations
  int geometry_stride = 0, geometry_per_prim = 0;
  std::vector<float> geometry_out;
  std::vector<uint32_t> geometry_prims, geometry_source;
};

// One shaded 4x4 block as the tile loop saw it: lane i is pixel (bx + i % 4, by + i / 4).
// Masks have bit i for lane i. Only built while a trace is attached.
struct BlockTrace {
  const SetupTri* tri = nullptr;
  int bx = 0, by = 0;
  uint32_t rasterized = 0;  // covered by the primitive
  uint32_t shaded = 0;      // after the early depth test
  uint32_t helpers = 0;     // uncovered lanes of quads with a shaded lane
  uint32_t kept = 0;        // after discard
  uint32_t written = 0;     // after the late depth test: merged
  bool depth_tested = false;
  const float* z = nullptr;             // 16: gl_FragCoord.z
  const float* depth_before = nullptr;  // 16, or null without a depth test
  const float* depth = nullptr;         // 16: the depth tested (gl_FragDepth after a late test)
  const float* frag_w = nullptr;        // 16: gl_FragCoord.w
  const float* varyings = nullptr;      // K x 16 (lane-major per component), or null if not shaded
  int K = 0;
  const float* colors = nullptr;        // N x 4 x 16, or null if not shaded
  int N = 0;
};

// Adds one block to the trace (out of line: the tile loop only calls it when tracing).
void trace_block(DrawTrace& trace, int draw, const BlockTrace& b);

// The float components of GLSL declarations "vec3 n; float t;": 3 + 1 (types float,
// vec2, vec3, vec4, each optionally flat, smooth or noperspective; a trailing ';'
// optional). -1 for
// anything else. Programs' declarations are checked against their structs with it.
constexpr int glsl_decl_floats(const char* s) {
  int total = 0;
  while (*s) {
    while (*s == ' ' || *s == ';' || *s == '\n') ++s;
    if (!*s) break;
    auto starts = [&](const char* w) {
      int i = 0;
      for (; w[i]; ++i)
        if (s[i] != w[i]) return 0;
      return s[i] == ' ' ? i : 0;
    };
    int n = 0, len = 0;
    if ((len = starts("flat")) || (len = starts("smooth")) || (len = starts("noperspective"))) {
      s += len;
      while (*s == ' ') ++s;
    }
    if ((len = starts("float"))) n = 1;
    else if ((len = starts("vec2"))) n = 2;
    else if ((len = starts("vec3"))) n = 3;
    else if ((len = starts("vec4"))) n = 4;
    else return -1;
    s += len;
    while (*s == ' ') ++s;
    if (!*s || *s == ';') return -1;  // no name
    while (*s && *s != ';') ++s;
    total += n;
  }
  return total;
}

// The component names of such declarations: "n.x", "n.y", "n.z", "t".
std::vector<std::string> glsl_decl_components(const std::string& decl);

}  // namespace xh
