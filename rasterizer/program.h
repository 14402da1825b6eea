// What a shader program is to the core: one struct, read like a GLSL program, whose
// stages are member templates over the number type T (float or vfloat):
//
//   struct Lambert {
//     glm::mat4 PVM; glm::vec3 l_dir;                          // uniforms
//     template <class T> struct Attribs  { tvec3<T> position; tvec3<T> normal; };
//     template <class T> struct Varyings { tvec3<T> n; };
//     template <class T>                                        // vertex stage
//     XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const;
//     template <class T>                                        // fragment stage
//     XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl,
//                             FragmentOutputs<T, 1>& out) const;
//   };
//
// Optional members, with their defaults:
//   static constexpr int outputs = 1;               // colour outputs (layout location 0..)
//   static constexpr bool discards = false;         // fragment() may call out.discard_if;
//                                                   // false allows the early depth test
//   static constexpr bool writes_depth = false;     // fragment() sets out.gl_FragDepth
//   static constexpr bool uses_derivatives = false; // fills gl.dFdx / gl.dFdy
//   static constexpr bool costly_fragment = false;  // a hint, for speed only (the bytes are
//                                                   // the same): the fragment stage costs
//                                                   // several normalizations and a pow or
//                                                   // more, and the fast path packs the pixels
//                                                   // of more tiles for it (raster.h)
//   static constexpr Interp interpolation(int c);   // qualifier of fragment input float c
//   void prepare();  // the uniform expressions: each draw calls it once, on its own copy
//                    // of the program (made after the uniforms are set), where GLSL
//                    // evaluates them in every invocation
//   static constexpr const char* varying_decl = "vec3 n; vec3 e;";  // Varyings as GLSL
//                                                   // (names for traces, trace.h; checked
//                                                   // against the struct's floats)
//
// A geometry stage (GL 4.5 §11.3) is optional; a program that has one declares
//   static constexpr GeometryIn geometry_in = GeometryIn::triangles_adjacency;
//   static constexpr GeometryOut geometry_out = GeometryOut::line_strip;
//   static constexpr int max_vertices = 6;
//   template <class T> struct GeomVaryings { ... };  // its outputs (default: Varyings)
//   static constexpr const char* geom_varying_decl = "...";  // optional, as varying_decl
//   void geometry(const GeometryInputs<Varyings<float>, 6>& in,
//                 GeometryOutputs<GeomVaryings<float>>& out) const;
// and then its fragment stage reads GeomVaryings. The geometry stage runs one primitive
// at a time in float (it branches per primitive, as GPU geometry shaders do).
//
// Stages are declared XH_INLINE (always inline). The core compiles each program's lane
// code twice, into a baseline x86-64 tile loop and an AVX-512 one; GCC only inlines a
// stage into both when told to. Left to itself it may compile a large stage once, for
// baseline x86-64 (16 lanes as four SSE registers), and call it from the AVX-512 loop:
// a 3x3 post pass measured 2.5x slower that way (benchmarks/bench_post).
//
// Attribs and Varyings hold floats only (tvecN<T> and T members): the core moves and
// interpolates them as arrays of floats, which the static_asserts below enforce.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>
#include <type_traits>

#include "rasterizer/glsl.h"
#include "rasterizer/state.h"

namespace xh {

// GLSL interpolation qualifiers (GL 4.5 §14.6.1 and §15.2.3 "flat", "noperspective").
enum class Interp : uint8_t {
  smooth,         // perspective-correct (the default)
  noperspective,  // linear in window space
  flat,           // the provoking vertex's value: the last vertex of the primitive
};

// The first float component of a member of a Varyings struct, for interpolation():
//   static constexpr Interp interpolation(int c) {
//     return c >= XH_COMPONENT(Varyings, id) ? Interp::flat : Interp::smooth; }
#define XH_COMPONENT(Struct, member) \
  static_cast<int>(offsetof(Struct<float>, member) / sizeof(float))

// Built-in inputs of the fragment stage (GLSL 4.50 §7.1.2).
template <class T, class V>
struct FragmentInputs {
  tvec4<T> gl_FragCoord;   // window x, y (pixel centres at .5, origin lower left), z, 1/w
  // Per invocation, as in GLSL (a bool and an int of each lane): the fast path may shade
  // pixels of several primitives in one group of lanes (raster.h, PixelPack).
  mask_t<T> gl_FrontFacing = mask_t<T>(true);
  int_t<T> gl_PrimitiveID = int_t<T>(0);  // primitives since the start of the draw
  V dFdx{}, dFdy{};        // fine derivatives of the varyings within the 2x2 quad
};

// Outputs of the fragment stage: one vec4 per colour output (float and normalized
// targets) and one 32-bit integer per output for R32UI targets (GLSL `out uint`).
template <class T, int N>
struct FragmentOutputs {
  tvec4<T> color[N];
  int_t<T> ucolor[N] = {};
  T gl_FragDepth = T(0.0f);  // preset to gl_FragCoord.z
  mask_t<T> discarded = mask_t<T>(false);
  // GLSL `if (c) discard;`
  XH_INLINE void discard_if(mask_t<T> c) { discarded = discarded || c; }
};

// ---- Geometry stage (GL 4.5 §11.3) ----

// layout(<input primitive>) in; the draw's mode must match (GL 4.5 §11.3.4.1).
enum class GeometryIn : uint8_t { points, lines, lines_adjacency, triangles, triangles_adjacency };
// layout(<output primitive>, max_vertices = N) out;
enum class GeometryOut : uint8_t { points, line_strip, triangle_strip };

constexpr int geometry_in_vertices(GeometryIn g) {
  switch (g) {
    case GeometryIn::points: return 1;
    case GeometryIn::lines: return 2;
    case GeometryIn::lines_adjacency: return 4;
    case GeometryIn::triangles: return 3;
    case GeometryIn::triangles_adjacency: return 6;
  }
  return 0;
}

// Vertices per primitive of an output primitive type, once assembled: a line strip's
// segments are lines, a triangle strip's triangles.
constexpr int geometry_out_vertices(GeometryOut g) {
  return g == GeometryOut::points ? 1 : g == GeometryOut::line_strip ? 2 : 3;
}

// GL_MAX_GEOMETRY_OUTPUT_VERTICES (GL 4.5 requires at least 256).
inline constexpr int kMaxGeometryOutputVertices = 1024;

// What one invocation reads: gl_in[i].gl_Position, the vertex stage's outputs as arrays
// (GLSL `in vec3 n[];` is in.v[i].n here) and gl_PrimitiveIDIn.
template <class V, int N>
struct GeometryInputs {
  struct PerVertex {
    tvec4<float> gl_Position;
  };
  PerVertex gl_in[N];
  V v[N];
  int gl_PrimitiveIDIn = 0;
  static constexpr int length() { return N; }  // gl_in.length()
};

// Where emitted vertices go (the renderer's per-chunk buffers): `floats` per vertex
// (gl_Position then the varyings), and the output primitives as vertex indices into it.
struct GeometrySink {
  std::vector<float> verts;
  std::vector<uint32_t> prims;     // 1, 2 or 3 indices per primitive, by the output type
  std::vector<uint32_t> prim_ids;  // gl_PrimitiveID of each output primitive
  uint64_t invocations = 0, emitted = 0, ignored = 0;
  void clear() {
    verts.clear();
    prims.clear();
    prim_ids.clear();
    invocations = emitted = ignored = 0;
  }
};

// The geometry stage's output variables and EmitVertex / EndPrimitive (GLSL 4.50 §8.16).
// As in GLSL, EmitVertex captures the current values of the outputs, which keep their
// values afterwards here (GLSL leaves them undefined); vertices beyond max_vertices are
// ignored; a strip too short for one primitive produces none, and the last strip of an
// invocation ends by itself.
template <class GV>
class GeometryOutputs {
 public:
  tvec4<float> gl_Position{0.0f};
  GV v{};
  int gl_PrimitiveID = 0;  // preset to gl_PrimitiveIDIn; read at the provoking vertex

  GeometryOutputs(GeometrySink& sink, GeometryOut type, int max_vertices, int primitive_id)
      : gl_PrimitiveID(primitive_id), sink_(sink), type_(type), max_(max_vertices) {}

  void EmitVertex() {
    if (count_ >= max_) {
      ++sink_.ignored;
      return;
    }
    ++count_;
    ++sink_.emitted;
    const uint32_t idx = static_cast<uint32_t>(sink_.verts.size() / (4 + kFloats));
    sink_.verts.insert(sink_.verts.end(), {gl_Position.x, gl_Position.y, gl_Position.z, gl_Position.w});
    if constexpr (kFloats > 0) {
      const float* f = reinterpret_cast<const float*>(&v);
      sink_.verts.insert(sink_.verts.end(), f, f + kFloats);
    }
    ++strip_;
    const uint32_t id = static_cast<uint32_t>(gl_PrimitiveID);
    switch (type_) {
      case GeometryOut::points:
        sink_.prims.push_back(idx);
        sink_.prim_ids.push_back(id);
        break;
      case GeometryOut::line_strip:
        if (strip_ >= 2) {
          sink_.prims.insert(sink_.prims.end(), {idx - 1, idx});
          sink_.prim_ids.push_back(id);
        }
        break;
      case GeometryOut::triangle_strip:
        if (strip_ >= 3) {
          // As a drawn strip: odd triangles swap their first two vertices.
          if ((strip_ - 3) % 2 == 0) sink_.prims.insert(sink_.prims.end(), {idx - 2, idx - 1, idx});
          else sink_.prims.insert(sink_.prims.end(), {idx - 1, idx - 2, idx});
          sink_.prim_ids.push_back(id);
        }
        break;
    }
  }
  void EndPrimitive() { strip_ = 0; }

 private:
  static constexpr int kFloats = std::is_empty_v<GV> ? 0 : int(sizeof(GV) / sizeof(float));
  GeometrySink& sink_;
  GeometryOut type_;
  int max_;
  int count_ = 0, strip_ = 0;
};

// ---- Program traits: the optional members above, with their defaults ----
template <class P> constexpr int program_outputs() {
  if constexpr (requires { P::outputs; }) return P::outputs;
  else return 1;
}
template <class P> constexpr bool program_discards() {
  if constexpr (requires { P::discards; }) return P::discards;
  else return false;
}
template <class P> constexpr bool program_writes_depth() {
  if constexpr (requires { P::writes_depth; }) return P::writes_depth;
  else return false;
}
template <class P> constexpr bool program_uses_derivatives() {
  if constexpr (requires { P::uses_derivatives; }) return P::uses_derivatives;
  else return false;
}
template <class P> constexpr bool program_prepares() {
  return requires(P& p) { p.prepare(); };
}
// The program a draw or a post pass runs: `given` itself, or, where it has a prepare(), a
// copy of it in `copy`, prepared.
template <class P> const P& prepared_program(const P& given, std::optional<P>& copy) {
  if constexpr (program_prepares<P>()) {
    copy.emplace(given);
    copy->prepare();
    return *copy;
  } else {
    return given;
  }
}
template <class P> constexpr bool program_costly_fragment() {
  if constexpr (requires { P::costly_fragment; }) return P::costly_fragment;
  else return false;
}
template <class P> constexpr Interp program_interpolation(int c) {
  if constexpr (requires { P::interpolation(0); }) return P::interpolation(c);
  else return Interp::smooth;
}

// Number of floats in a struct of floats (0 for an empty struct).
template <template <class> class S> constexpr int float_count() {
  if constexpr (std::is_empty_v<S<float>>) return 0;
  else return static_cast<int>(sizeof(S<float>) / sizeof(float));
}

// The shape every Attribs / Varyings struct must have to be moved as floats.
template <template <class> class S> constexpr bool check_float_struct() {
  static_assert(std::is_trivially_copyable_v<S<float>> && std::is_standard_layout_v<S<float>>,
                "Attribs/Varyings must be plain structs of tvecN<T> and T members");
  static_assert(std::is_empty_v<S<float>> || sizeof(S<float>) % sizeof(float) == 0,
                "Attribs/Varyings may hold floats only");
  static_assert(std::is_empty_v<S<float>> ||
                    sizeof(S<vfloat>) == sizeof(S<float>) / sizeof(float) * sizeof(vfloat),
                "Attribs/Varyings: every member must be a T or a tvecN<T> (no padding, no ints)");
  return true;
}

template <class P> using attribs_t = typename P::template Attribs<float>;

// ---- Post stage ----
// A post pass is a fragment stage over the whole viewport, as a GLSL full-screen quad
// draws it: its one input is texCoord, (0, 0) at the viewport's lower-left corner and
// (1, 1) at its upper-right, so a pixel centre has texCoord = (x + 1/2, y + 1/2) / size;
// gl_FragCoord is as in any pass. A post program declares only
//   template <class T> XH_INLINE void fragment(const PostVaryings<T>& in,
//       const FragmentInputs<T, PostVaryings<T>>& gl, FragmentOutputs<T, N>& out) const;
// (and the optional members of any program: outputs, discards, uses_derivatives, prepare).
template <class T> struct PostVaryings {
  tvec2<T> texCoord;
};

// The full-screen triangle that runs a post program (Renderer::post).
template <class Post>
struct PostPass {
  const Post* post = nullptr;
  static constexpr int outputs = program_outputs<Post>();
  static constexpr bool discards = program_discards<Post>();
  static constexpr bool writes_depth = program_writes_depth<Post>();
  static constexpr bool uses_derivatives = program_uses_derivatives<Post>();
  template <class T> struct Attribs {
    tvec4<T> position;
    tvec2<T> texCoord;
  };
  template <class T> using Varyings = PostVaryings<T>;
  static constexpr const char* varying_decl = "vec2 texCoord;";
  template <class T>
  XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    out.texCoord = in.texCoord;
    gl_Position = in.position;
  }
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl,
                          FragmentOutputs<T, outputs>& out) const {
    post->fragment(in, gl, out);
  }
};

template <class P> inline constexpr bool is_post_pass = false;
template <class Post> inline constexpr bool is_post_pass<PostPass<Post>> = true;

template <class P> constexpr bool program_has_geometry() {
  return requires { P::geometry_in; };
}

// The fragment stage's inputs: the geometry stage's outputs if there is one (GeomVaryings,
// or Varyings when it declares none), else the vertex stage's Varyings.
template <class P> struct fragment_in {
  template <class T> using type = typename P::template Varyings<T>;
};
template <class P>
  requires requires { typename P::template GeomVaryings<float>; }
struct fragment_in<P> {
  template <class T> using type = typename P::template GeomVaryings<T>;
};
template <class P, class T> using fragment_varyings_t = typename fragment_in<P>::template type<T>;

// The GLSL declarations of the vertex stage's outputs and of the fragment stage's inputs
// (trace.h names them with these), "" where the program declares none.
template <class P> constexpr const char* program_varying_decl() {
  if constexpr (requires { P::varying_decl; }) return P::varying_decl;
  else return "";
}
template <class P> constexpr const char* program_fragment_decl() {
  if constexpr (requires { typename P::template GeomVaryings<float>; }) {
    if constexpr (requires { P::geom_varying_decl; }) return P::geom_varying_decl;
    else return "";
  } else {
    return program_varying_decl<P>();
  }
}

}  // namespace xh
