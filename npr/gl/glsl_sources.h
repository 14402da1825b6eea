// The GLSL twins of the filters (npr/glsl/), built into the binary by glsl/embed.cmake.
#pragma once

#include <string>
#include <vector>

namespace xh {

struct GlslSource {
  const char* name;  // the file's name in npr/glsl/ ("toon.frag")
  const char* text;
};

const std::vector<GlslSource>& glsl_sources();

// The text of one file; throws xh::Error for an unknown name.
const char* glsl_source(const std::string& name);

}  // namespace xh
