// Cross hatching (seed report §6): the light intensity picks, and blends between, six
// hatch tones of rising density, in steps of 1/6, as the seed's listing does:
//
//   float step = 1. / 6.;
//   if (i <= step)                      c = mix(tex5, tex4, 6. * i);
//   if (i > step && i <= 2. * step)     c = mix(tex4, tex3, 6. * (i - step));
//   ...
//   if (i > 5. * step)                  c = mix(tex0, vec4(1.), 6. * (i - 5. * step));
//
// Written with x = 6 i, that chain gives tone k the weight max(0, 1 - |x - (5 - k)|) and
// paper the weight max(0, 1 - |x - 6|): a tent per tone, two non-zero at any x. The code
// below computes those weights, on two samples of the packed tones (tonal_art_map.h).
// Tone textures are sampled with mipmaps (trilinear, from the 2x2-quad derivatives of the
// texture coordinate, as GL's texture() does), and every level keeps its stroke density.
//
// Texture coordinates: the mesh's uvs times uv_scale, or, for meshes without uvs (or
// chosen with coords=screen), screen space: gl_FragCoord.xy / (the map's size) times
// screen_scale, so strokes keep a fixed size on screen. The seed's i is the clamped
// diffuse term; ambient lifts it so faces turned away from the light are not solid ink.
// Of the six tones only the two whose tents are not zero are sampled (see fragment).
#pragma once

#include "npr/params.h"
#include "npr/surface.h"
#include "npr/tonal_art_map.h"
#include "rasterizer/sampler.h"

namespace xh {

#define XH_HATCHING_PARAMS(X)                                                                  \
  X(choice, coords, (0), 0, 0, "mesh|screen: texture coordinates from the mesh's uvs, or screen space") \
  X(f32, uv_scale, (4.0f), 0.01, 1000, "hatch texture repeats per unit of mesh uv")            \
  X(f32, screen_scale, (1.0f), 0.01, 100, "texels per pixel in screen space")                  \
  X(f32, ambient, (0.1f), 0, 1, "light added to i, so faces away from the light keep some paper") \
  X(color, ink, (0.1f, 0.1f, 0.15f), 0, 1, "stroke colour")                                    \
  X(color, paper, (1.0f, 1.0f, 1.0f), 0, 1, "paper colour")

struct Hatching : SeedSurface {
  static constexpr const char* name = "hatching";
  static constexpr bool uses_derivatives = true;
  XH_PARAMS(XH_HATCHING_PARAMS)
  Sampler2D light_tones, dark_tones;  // tones 0-2 and 3-5 (set by use_map)

  void use_map(const TonalArtMap& tam) {
    SamplerState s;
    s.min_filter = Filter::linear;
    s.mag_filter = Filter::linear;
    s.mip_filter = MipFilter::linear;
    s.wrap_s = s.wrap_t = Wrap::repeat;
    light_tones = Sampler2D{&tam.light, s};
    dark_tones = Sampler2D{&tam.dark, s};
  }

  template <class T> struct Varyings {
    tvec3<T> n;
    tvec3<T> e;
    tvec2<T> uv;
  };
  static constexpr const char* varying_decl = "vec3 n; vec3 e; vec2 uv;";

  // ---- vertex stage: the seed's, plus the texture coordinate ----
  template <class T>
  XH_INLINE void vertex(const Attribs<T>& in, Varyings<T>& out, tvec4<T>& gl_Position) const {
    typename SeedSurface::Varyings<T> s;
    SeedSurface::vertex(in, s, gl_Position);
    out.n = s.n;
    out.e = s.e;
    out.uv = in.uv * T(uv_scale);
  }

  // ---- fragment stage ----
  template <class T>
  XH_INLINE void fragment(const Varyings<T>& in, const FragmentInputs<T, Varyings<T>>& gl,
                          FragmentOutputs<T, 1>& out) const {
    const tvec3<T> l(light());
    const tvec3<T> nn = normalize(in.n);
    const T i = min(max(dot(l, nn), T(0.0f)) + T(ambient), T(1.0f));
    tvec2<T> uv = in.uv, dx = gl.dFdx.uv, dy = gl.dFdy.uv;
    if (coords == 1) {
      const float k = screen_scale / float(light_tones.texture ? light_tones.texture->level(0).width() : 1);
      uv = tvec2<T>(gl.gl_FragCoord.x * k, gl.gl_FragCoord.y * k);
      dx = tvec2<T>(T(k), T(0.0f));
      dy = tvec2<T>(T(0.0f), T(k));
    }
    // The seed's chain as a tent per tone (hatching.frag writes this sum out):
    //   c = t012.x tent(5) + t012.y tent(4) + t012.z tent(3) + t345.x tent(2) + t345.y tent(1)
    //       + t345.z tent(0) + tent(6).
    // For x in [0, 6] only the tents centred on lo = min(floor(x), 5) and lo + 1 are not 0;
    // every other term is +0 (a tone in [0, 1] times +0) and adding +0 changes no sum, so c
    // is those two terms' sum, with the same bits. So only the two tones they weight are
    // sampled: tone 5 - centre (paper, 1, for centre 6), which is channel k % 3 of
    // light_tones (k < 3) or dark_tones. A NaN x (a zero normal) takes lo = 5, and both
    // sums are that NaN.
    const T x = i * 6.0f;
    auto tent = [&](T centre) { return max(T(1.0f) - abs(x - centre), T(0.0f)); };
    using I = int_t<T>;
    const I lo = to_int(select(x < T(6.0f), x, T(5.0f)));  // x >= 0: truncation is floor
    const mask_t<T> paper_above = lo == I(5);  // centre lo + 1 = 6 weights the paper
    auto channel_of = [](I k) { return k + select(I(2) < k, I(1), I(0)); };  // 4 (k / 3) + k % 3
    const I which[2] = {channel_of(I(5) - lo), channel_of(select(paper_above, I(0), I(4) - lo))};
    T tone[2];
    texture_channels(light_tones, dark_tones, uv, dx, dy, which, tone);
    const T centre = to_float(lo);
    const T c = tone[0] * tent(centre) + select(paper_above, T(1.0f), tone[1]) * tent(centre + 1.0f);
    out.color[0] = tvec4<T>(mix(tvec3<T>(ink), tvec3<T>(paper), c), T(1.0f));
  }
};

}  // namespace xh
