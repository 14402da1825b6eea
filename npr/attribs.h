// The vertex attributes every surface filter reads (the seed's `in vec4 position;
// in vec3 normal;`, `in vec2 texCoord0` for hatching, and `in vec3 color`, the surface
// colour), one type for all of them, so one vertex buffer feeds every pass of a frame (the
// shaded surface, its outlines, a G-buffer) without copies.
//
// color is the model's per-vertex colour (Mesh::colors) when it has one. Otherwise it is
// the filter's colour parameter in every vertex: what GL reads from an attribute whose
// array is disabled, the current value set with glVertexAttrib3fv (GL 4.5 §10.2, §10.3.9).
#pragma once

#include "rasterizer/glsl.h"

namespace xh {

template <class T> struct SurfaceAttribs {
  tvec3<T> position;
  tvec3<T> normal;
  tvec2<T> uv;
  tvec3<T> color;
};

}  // namespace xh
