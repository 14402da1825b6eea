# Writes OUT: a C++ source holding every GLSL file of FILES (';'-separated) as a string,
# so the binary carries its shaders and needs no install path.
set(body "// Generated from npr/glsl by embed.cmake: do not edit.\n#include \"npr/gl/glsl_sources.h\"\n\nnamespace xh {\n\nconst std::vector<GlslSource>& glsl_sources() {\n  static const std::vector<GlslSource> sources = {\n")
foreach(f ${FILES})
  file(READ ${f} text)
  get_filename_component(name ${f} NAME)
  string(APPEND body "    {\"${name}\", R\"glsl(${text})glsl\"},\n")
endforeach()
string(APPEND body "  };\n  return sources;\n}\n\n}  // namespace xh\n")
file(WRITE ${OUT}.tmp "${body}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
