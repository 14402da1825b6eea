// The base colour texture of a model's material, as a shader variant of any surface
// filter: what a GL engine compiles with `#define BASE_COLOR_TEXTURE`. The vertex stage
// also passes the texture coordinate; the fragment stage multiplies the surface colour
// (the `diffuse` varying: the material's base colour, surface.h) by the texture, then
// runs the filter's own fragment stage unchanged:
//
//   #ifdef BASE_COLOR_TEXTURE
//   uniform sampler2D baseColorTexture;  in vec2 uv;
//   diffuse *= texture(baseColorTexture, uv).rgb;
//   #endif
//
// The texture holds the file's sRGB-encoded bytes as plain RGBA8 (not GL_SRGB8_ALPHA8):
// the filters' colours are display values (the seed writes them to a non-sRGB
// framebuffer), so encoded texel times encoded factor is the display colour. That product
// is exact when either is white (a texture with the default factor) and within 1% of
// encoding the linear product otherwise (sRGB is close to a power law).
#pragma once

#include "rasterizer/program.h"
#include "rasterizer/sampler.h"

namespace xh {

template <class Surface>
struct BaseColorTextured : Surface {
  static constexpr bool uses_derivatives = true;  // texture()'s level of detail
  Sampler2D baseColorTexture;

  explicit BaseColorTextured(const Surface& s) : Surface(s) {}

  template <class T> using SurfaceVaryings = typename Surface::template Varyings<T>;
  template <class T> struct Varyings {
    SurfaceVaryings<T> surface;
    tvec2<T> uv;
  };
  // The seed surface's outputs (every filter drawn textured has them), then uv.
  static constexpr const char* varying_decl = "vec3 n; vec3 e; vec3 diffuse; vec2 uv;";

  // ---- vertex stage: the filter's, plus the texture coordinate ----
  template <class T>
  XH_INLINE void vertex(const typename Surface::template Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    Surface::vertex(in, out.surface, gl_Position);
    out.uv = in.uv;
  }

  // ---- fragment stage: the colour times the texture, then the filter's ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl, FragmentOutputs<T, 1>& out) const {
    SurfaceVaryings<T> v = in.surface;
    v.diffuse = v.diffuse * texture(baseColorTexture, in.uv, gl.dFdx.uv, gl.dFdy.uv).xyz();
    FragmentInputs<T, SurfaceVaryings<T>> sgl;
    sgl.gl_FragCoord = gl.gl_FragCoord;
    sgl.gl_FrontFacing = gl.gl_FrontFacing;
    sgl.gl_PrimitiveID = gl.gl_PrimitiveID;
    sgl.dFdx = gl.dFdx.surface;
    sgl.dFdy = gl.dFdy.surface;
    Surface::fragment(v, sgl, out);
  }
};

}  // namespace xh
