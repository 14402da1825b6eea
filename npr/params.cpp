// Parsing and printing filter parameters (see params.h).
#include "npr/params.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "rasterizer/error.h"

namespace xh {
namespace {

std::string num(float v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%g", double(v));
  return b;
}

std::string interval(float lo, float hi) {
  std::string s = "[";
  s += num(lo);
  s += ", ";
  s += num(hi);
  s += ']';
  return s;
}

// A whole-string float, finite.
bool parse_float(const std::string& s, float& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  const float v = std::strtof(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

}  // namespace

std::vector<std::string> choice_names(const ParamRef& p) {
  std::vector<std::string> names;
  const std::string h = p.help;
  const std::string list = h.substr(0, h.find(':'));
  std::stringstream ss(list);
  for (std::string n; std::getline(ss, n, '|');) names.push_back(n);
  return names;
}

std::string param_range(const ParamRef& p) {
  switch (p.type) {
    case ParamType::flag: return "true|false";
    case ParamType::color: return "r,g,b each in " + interval(p.min, p.max);
    case ParamType::choice: {
      std::string r;
      for (const std::string& n : choice_names(p)) {
        if (!r.empty()) r += '|';
        r += n;
      }
      return r;
    }
    default: return interval(p.min, p.max);
  }
}

std::string param_value(const ParamRef& p) {
  switch (p.type) {
    case ParamType::f32: return num(*static_cast<float*>(p.value));
    case ParamType::i32: return std::to_string(*static_cast<int*>(p.value));
    case ParamType::flag: return *static_cast<bool*>(p.value) ? "true" : "false";
    case ParamType::color: {
      const glm::vec3 c = *static_cast<glm::vec3*>(p.value);
      return num(c.r) + "," + num(c.g) + "," + num(c.b);
    }
    case ParamType::choice: return choice_names(p).at(size_t(*static_cast<int*>(p.value)));
  }
  return "";
}

void set_param(const ParamRef& p, const std::string& text, const std::string& qualified_name) {
  const std::string what = "--set " + qualified_name + "=" + text + ": expected ";
  switch (p.type) {
    case ParamType::f32: {
      float v = 0.0f;
      if (!parse_float(text, v) || v < p.min || v > p.max) throw Error(what + "a number in " + param_range(p));
      *static_cast<float*>(p.value) = v;
      return;
    }
    case ParamType::i32: {
      float v = 0.0f;
      if (!parse_float(text, v) || v != std::floor(v) || v < p.min || v > p.max) {
        throw Error(what + "an integer in " + param_range(p));
      }
      *static_cast<int*>(p.value) = int(v);
      return;
    }
    case ParamType::flag:
      if (text == "true" || text == "1" || text == "on") *static_cast<bool*>(p.value) = true;
      else if (text == "false" || text == "0" || text == "off") *static_cast<bool*>(p.value) = false;
      else throw Error(what + "true or false");
      return;
    case ParamType::color: {
      glm::vec3 c(0.0f);
      std::stringstream ss(text);
      std::string part;
      int n = 0;
      bool ok = true;
      while (std::getline(ss, part, ',')) {
        float v = 0.0f;
        if (n >= 3 || !parse_float(part, v) || v < p.min || v > p.max) ok = false;
        else c[n] = v;
        ++n;
      }
      if (!ok || n != 3 || text.back() == ',') throw Error(what + param_range(p));
      *static_cast<glm::vec3*>(p.value) = c;
      return;
    }
    case ParamType::choice: {
      const std::vector<std::string> names = choice_names(p);
      for (size_t i = 0; i < names.size(); ++i) {
        if (names[i] == text) {
          *static_cast<int*>(p.value) = int(i);
          return;
        }
      }
      throw Error(what + "one of " + param_range(p));
    }
  }
}

}  // namespace xh
