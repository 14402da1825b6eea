// What a shader program is to the core: one struct, read like a GLSL program, whose
// stages are member templates over the number type T (float or vfloat):
//
//   struct Lambert {
//     glm::mat4 PVM; glm::vec3 l_dir;                          // uniforms
//     template <class T> struct Attribs  { tvec3<T> position; tvec3<T> normal; };
//     template <class T> struct Varyings { tvec3<T> n; };
//     template <class T>                                        // vertex stage
//     void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const;
//     template <class T>                                        // fragment stage
//     void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl,
//                   FragmentOutputs<T, 1>& out) const;
//   };
//
// Optional members, with their defaults:
//   static constexpr int outputs = 1;               // colour outputs (layout location 0..)
//   static constexpr bool discards = false;         // fragment() may call out.discard_if;
//                                                   // false allows the early depth test
//   static constexpr bool writes_depth = false;     // fragment() sets out.gl_FragDepth
//   static constexpr bool uses_derivatives = false; // fills gl.dFdx / gl.dFdy
//   static constexpr Interp interpolation(int c);   // qualifier of varying float c
//
// Attribs and Varyings hold floats only (tvecN<T> and T members): the core moves and
// interpolates them as arrays of floats, which the static_asserts below enforce.
#pragma once

#include <cstddef>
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
  bool gl_FrontFacing = true;
  int gl_PrimitiveID = 0;  // primitives since the start of the draw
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

}  // namespace xh
