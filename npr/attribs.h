// The vertex attributes every surface filter reads (the seed's `in vec4 position;
// in vec3 normal;`, and `in vec2 texCoord0` for hatching), one type for all of them, so one vertex buffer feeds every pass of a
// frame (the shaded surface, its outlines, a G-buffer) without copies.
#pragma once

#include "rasterizer/glsl.h"

namespace xh {

template <class T> struct SurfaceAttribs {
  tvec3<T> position;
  tvec3<T> normal;
  tvec2<T> uv;
};

}  // namespace xh
