// A filter's parameters (its GLSL uniforms), declared once. A filter lists them in one
// macro, each as X(type, name, (default), min, max, "help"):
//
//   #define XH_TOON_PARAMS(X) X(i32, num_divisions, (4), 1, 64, "diffuse bands") ...
//   struct Toon { XH_PARAMS(XH_TOON_PARAMS) ... };
//
// and XH_PARAMS expands the list twice: into the uniform members themselves (with the
// seed's defaults) and into params(), the table the CLI reads to parse and range-check
// `--set toon.num_divisions=3` and to print --help (and the GL path will read to declare
// its uniforms), so the three cannot drift apart.
//
// Types: f32 (float), i32 (int), flag (bool), color (glm::vec3, components in [min, max]),
// choice (int, an index into the help string's "a|b|c" list of names).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace xh {

enum class ParamType { f32, i32, flag, color, choice };

template <ParamType> struct param_storage;
template <> struct param_storage<ParamType::f32> { using type = float; };
template <> struct param_storage<ParamType::i32> { using type = int; };
template <> struct param_storage<ParamType::flag> { using type = bool; };
template <> struct param_storage<ParamType::color> { using type = glm::vec3; };
template <> struct param_storage<ParamType::choice> { using type = int; };
template <ParamType P> using param_t = typename param_storage<P>::type;

// One parameter of one filter instance: what it is, and where its value lives.
struct ParamRef {
  const char* name;
  ParamType type;
  float min, max;
  const char* help;  // for choice: "name|name|...: what it does"
  void* value;
};

#define XH_PARAM_FIELD(type, name, def, lo, hi, help) ::xh::param_t<::xh::ParamType::type> name = ::xh::param_t<::xh::ParamType::type> def;
#define XH_PARAM_REF(type, name, def, lo, hi, help) ::xh::ParamRef{#name, ::xh::ParamType::type, float(lo), float(hi), help, &name},
#define XH_PARAMS(LIST)  \
  LIST(XH_PARAM_FIELD)   \
  std::vector<::xh::ParamRef> params() { return {LIST(XH_PARAM_REF)}; }

// Sets a parameter from its command-line text ("3", "0.5", "true", "1,0.2,0", a choice's
// name). Throws xh::Error naming the parameter, the text and the accepted range.
void set_param(const ParamRef& p, const std::string& text, const std::string& qualified_name);
// The current value as text, in the form set_param accepts.
std::string param_value(const ParamRef& p);
// "[1, 64]", "0..1 per component", "color|depth|normal", "true|false".
std::string param_range(const ParamRef& p);
// A choice's names, from its help text.
std::vector<std::string> choice_names(const ParamRef& p);

}  // namespace xh
