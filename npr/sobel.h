// Sobel edges (seed report §7): a post pass; the 3x3 Sobel kernel over an earlier pass's
// target, thresholded into ink lines laid over the shaded image.
//
//   uniform sampler2D image;      // the shaded colour (source = color)
//   uniform sampler2D gbuffer;    // normal.xyz, distance.w (source = normal, depth)
//   // n[0..8]: the 3x3 neighbourhood, bottom row first (n[4] is the pixel)
//   vec4 sobel_edge_h = n[2] + (2.0*n[5]) + n[8] - (n[0] + (2.0*n[3]) + n[6]);
//   vec4 sobel_edge_v = n[0] + (2.0*n[1]) + n[2] - (n[6] + (2.0*n[7]) + n[8]);
//   vec4 sobel = sqrt((sobel_edge_h * sobel_edge_h) + (sobel_edge_v * sobel_edge_v));
//   overlay: color = mix(image, ink, step(threshold, length(sobel.rgb)))
//   else:    color = vec4(1.0 - sobel.rgb, 1.0)        // the seed's look
//
// The neighbourhood is read with texelFetch at clamped coordinates (GL's clamp-to-edge),
// so the image border is not an edge. The fast path reads each of a 4x4 block's 6x6
// texels once (texelWindow3x3) and forms the kernels as separable sums shared between
// neighbouring pixels: sobel_edge_h is the column sums (n[2] + (2.0*n[5]) + n[8]) of
// the right column minus the left's, sobel_edge_v the row sums of the bottom row minus
// the top's, so every pixel gets the float operations of the expression above, in its
// order: the same bits as nine fetches. The seed builds n[] from texture() at texCoord
// offsets and says its Sobel stayed broken; this one is exact per texel. For source =
// depth the kernel sees only the w channel, for normal only xyz.
//
// Two more shortcuts keep the bits. A block whose window is one RGBA8 value (a flat
// background: most of a rendered frame's blocks) has every kernel +0 and skips the sums
// and the square roots. And step(threshold, length(sobel)) compares dot(sobel, sobel)
// with a bound found once per pass (threshold_dot), without length's square root. On
// 2 threads at 1080p these and a cheaper ivec2(gl_FragCoord) took the pass from 3.24 to
// 2.05 ms over a shaded disc on white (68% background), and from 3.24 to 2.9 ms over
// hashed texels (bench_post: BM_SobelShadedDisc, BM_Sobel).
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

#include "npr/params.h"
#include "rasterizer/program.h"
#include "rasterizer/sampler.h"

namespace xh {

#define XH_SOBEL_PARAMS(X)                                                                        \
  X(choice, source, (0), 0, 0, "color|normal|depth: the target the kernel runs over")           \
  X(f32, threshold, (0.4f), 0, 16, "edge strength from which a pixel is inked (overlay)")       \
  X(color, ink, (0.0f, 0.0f, 0.0f), 0, 1, "line colour (overlay)")                              \
  X(flag, overlay, (true), 0, 1, "ink over the shaded image; false: the seed's 1 - |sobel| alone")

struct Sobel {
  static constexpr const char* name = "sobel";
  XH_PARAMS(XH_SOBEL_PARAMS)
  Sampler2D image;    // the shaded colour (always: overlay draws over it)
  Sampler2D gbuffer;  // normal + distance, for source = normal or depth

  // The least float d >= 0 whose square root is >= threshold, so that sqrt(d) < threshold
  // exactly where d < threshold_dot: sqrt is correctly rounded (IEEE 754), hence
  // monotonic, and every d >= 0 below the bound has a root below the threshold, every d at
  // or above it one at or above. (threshold * threshold is not that bound: rounded, its
  // root can differ from the threshold by an ulp.) A NaN dot product compares false either
  // way, so it is inked either way; a NaN threshold never compares, and its bound is NaN.
  // Found by bisection over the bit patterns of the floats from +0 to +inf, which are
  // ordered as their values.
  float threshold_dot = 0.0f;
  void prepare() {
    if (threshold != threshold) {
      threshold_dot = threshold;
      return;
    }
    uint32_t lo = 0, hi = 0x7F800000u;  // sqrt(+inf) = +inf, at or above any threshold
    while (lo < hi) {
      const uint32_t mid = lo + (hi - lo) / 2;
      if (std::sqrt(std::bit_cast<float>(mid)) >= threshold) hi = mid;
      else lo = mid + 1;
    }
    threshold_dot = std::bit_cast<float>(lo);
  }

  // ---- fragment stage (post) ----
  template <class T>
  XH_INLINE void fragment(const PostVaryings<T>&, const FragmentInputs<T, PostVaryings<T>>& gl,
                          FragmentOutputs<T, 1>& out) const {
    const Sampler2D& src = source == 0 ? image : gbuffer;
    const int_t<T> x = pixel_index(gl.gl_FragCoord.x), y = pixel_index(gl.gl_FragCoord.y);
    tvec4<T> sobel_edge_h, sobel_edge_v, centre;
    // flat: every kernel is +0 (edges), and so is sobel, as sqrt(+0) = +0.
    const bool flat = edges(src, x, y, source == 2, sobel_edge_h, sobel_edge_v, centre);
    if (source == 1) {  // normals: xyz only
      sobel_edge_h.w = sobel_edge_v.w = T(0.0f);
    } else if (source == 2) {  // distance: w only
      sobel_edge_h = tvec4<T>(sobel_edge_h.w, sobel_edge_h.w, sobel_edge_h.w, T(0.0f));
      sobel_edge_v = tvec4<T>(sobel_edge_v.w, sobel_edge_v.w, sobel_edge_v.w, T(0.0f));
    }
    tvec3<T> sobel(T(0.0f));
    if (!flat) {
      const tvec4<T> s2 = sobel_edge_h * sobel_edge_h + sobel_edge_v * sobel_edge_v;
      sobel = tvec3<T>(sqrt(s2.x), sqrt(s2.y), sqrt(s2.z));
    }
    if (overlay) {
      const tvec4<T> base = source == 0 ? centre : texelFetch<T>(image, x, y, 0);
      // step(threshold, length(sobel)) is step(threshold_dot, dot(sobel, sobel)): see
      // prepare. One square root a pixel fewer, the same bits.
      const T inked = source == 2 ? step(threshold, sobel.x) : step(threshold_dot, dot(sobel, sobel));
      out.color[0] = tvec4<T>(mix(base.xyz(), tvec3<T>(ink), inked), T(1.0f));
    } else {
      out.color[0] = tvec4<T>(T(1.0f) - sobel.x, T(1.0f) - sobel.y, T(1.0f) - sobel.z, T(1.0f));
    }
  }

  // The kernels of src at (x, y), and the texel itself (n[4]). The fast path forms only
  // the channels the source uses (w alone for depth, xyz otherwise), leaving the others 0.
  // True where it knows every kernel to be +0: the 36 texels its window reads are one
  // RGBA8 value, so each sum is X - X for one finite X (the sums are skipped).
  template <class T>
  XH_INLINE static bool edges(const Sampler2D& src, const int_t<T>& x, const int_t<T>& y, bool w_only, tvec4<T>& h,
                              tvec4<T>& v, tvec4<T>& centre) {
    if constexpr (!std::is_same_v<T, float>) {
      bool flat = false;
      // Per channel, with window rows in pairs (texelWindow3x3): output rows 0-1 and 2-3
      // of the block come from window rows 0-3 and 2-5.
      auto kernels = [](const vfloat (&r)[3], vfloat& hc, vfloat& vc, vfloat& cc) {
        // Rows 1-2 and 3-4: the middle rows of each output pair's neighbourhoods.
        const vfloat r12 = shift_lanes<8>(r[0], r[1]), r34 = shift_lanes<8>(r[1], r[2]);
        // Column sums, bottom + 2 middle + top: n[2] + (2.0*n[5]) + n[8] at each column.
        const vfloat c01 = r[0] + (r12 * 2.0f) + r[1], c23 = r[1] + (r34 * 2.0f) + r[2];
        // Row sums, left + 2 middle + right: n[0] + (2.0*n[1]) + n[2] at each row.
        auto row_sum = [](const vfloat q) { return q + (shift_lanes<1>(q, q) * 2.0f) + shift_lanes<2>(q, q); };
        const vfloat s0 = row_sum(r[0]), s1 = row_sum(r[1]), s2 = row_sum(r[2]);
        // Output lane 4 * row + col from the pair (row / 2), window column col (+1, +2).
        hc = permute2(c01, c23, kWindowCol2) - permute2(c01, c23, kWindowCol0);
        vc = permute2(s0 - s1, s1 - s2, kWindowCol0);
        cc = permute2(r12, r34, kWindowCol1);
      };
      auto from_window = [&](const auto& win) {
        h = v = centre = tvec4<T>(T(0.0f));
        if (vint one; win.uniform(one)) {  // every texel, the pixel included, is `one`
          const tvec4<vfloat> c = unpack_rgba8(one);
          if (w_only) centre.w = c.w;
          else centre = tvec4<vfloat>(c.x, c.y, c.z, vfloat(0.0f));
          flat = true;
          return;
        }
        vfloat r[3];
        if (w_only) {
          win.rows(3, r);
          kernels(r, h.w, v.w, centre.w);
        } else {
          win.rows(0, r);
          kernels(r, h.x, v.x, centre.x);
          win.rows(1, r);
          kernels(r, h.y, v.y, centre.y);
          win.rows(2, r);
          kernels(r, h.z, v.z, centre.z);
        }
      };
      if (texelWindow3x3(src, x, y, 0, from_window)) return flat;
    }
    tvec4<T> n[9];
    texelFetch3x3(src, x, y, 0, n);
    h = n[2] + (n[5] * 2.0f) + n[8] - (n[0] + (n[3] * 2.0f) + n[6]);
    v = n[0] + (n[1] * 2.0f) + n[2] - (n[6] + (n[7] * 2.0f) + n[8]);
    centre = n[4];
    return false;
  }
};

}  // namespace xh
