// Post-stage throughput (issue 4): a full-screen pass reading a 3x3 neighbourhood of an
// RGBA8 target with texelFetch (a box blur, the access pattern of Sobel), at 1920x1080 and
// 3840x2160, 1 and 2 threads, against the memory-bandwidth floor measured in the same run:
// a plain copy of the same bytes (read the input, write the output). The counter x_copy is
// post time / copy time. The seed's post passes (Sobel, pixelation's two passes) run the
// same way on the same image (Sobel also over a shaded disc on white), so that their 1-
// and 2-thread times are seen without the frame's surface pass before them.
// Run: build/benchmarks/bench_post
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstring>

#include "npr/pixelation.h"
#include "npr/sobel.h"
#include "rasterizer/renderer.h"
#include "rasterizer/sampler.h"

namespace {

struct Box3x3 {
  xh::Sampler2D tex;
  template <class T>
  XH_INLINE void fragment(const xh::PostVaryings<T>&, const xh::FragmentInputs<T, xh::PostVaryings<T>>& gl,
                xh::FragmentOutputs<T, 1>& out) const {
    const xh::int_t<T> x = xh::pixel_index(gl.gl_FragCoord.x), y = xh::pixel_index(gl.gl_FragCoord.y);
    xh::tvec4<T> sum(T(0.0f));
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i) sum = sum + xh::texelFetch<T>(tex, x + i, y + j, 0);
    out.color[0] = sum * T(1.0f / 9.0f);
  }
};

double copy_seconds(const xh::Texture& src, xh::Texture& dst) {
  const size_t bytes = static_cast<size_t>(src.pitch()) * src.storage_rows() * 4;
  double best = 1e9;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), src.data(), bytes);
    benchmark::ClobberMemory();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// Texels that differ from their neighbours everywhere: no window is flat.
uint32_t hashed_texel(int x, int y, int, int) { return uint32_t(x * 2654435761u ^ y * 40503u); }

// A smoothly shaded disc, some 32% of the image, on a white background: a rendered frame's
// mix of flat and shaded blocks, where Sobel skips the sums of the flat ones.
uint32_t shaded_disc_texel(int x, int y, int w, int h) {
  const float dx = (float(x) - 0.5f * float(w)) / (0.5f * float(h)), dy = (float(y) - 0.5f * float(h)) / (0.5f * float(h));
  const float d2 = dx * dx + dy * dy;
  if (d2 > 0.72f) return 0xFFFFFFFFu;  // radius 0.85 of the half height: 32% of 1920x1080
  const float l = 1.0f - d2;
  const auto r = uint32_t(l * 200.0f), g = uint32_t(l * 120.0f + dx * 40.0f + 60.0f), b = uint32_t(40.0f + 100.0f * l * l);
  return r | g << 8 | b << 16 | 0xFF000000u;
}

// A full-screen pass of `prog` reading src (an RGBA8 image of w x h, texels from `texel`)
// into an RGBA8 target of dw x dh, timed against the copy of src.
template <class Prog>
void run_pass(benchmark::State& st, Prog& prog, xh::Sampler2D Prog::*sampler, int w, int h, int dw, int dh,
              uint32_t (*texel)(int, int, int, int) = hashed_texel) {
  const int threads = static_cast<int>(st.range(2));
  xh::Texture src(xh::Format::rgba8, w, h), dst(xh::Format::rgba8, dw, dh);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) src.texels<uint32_t>()[y * src.pitch() + x] = texel(x, y, w, h);
  const xh::MipTexture view = xh::MipTexture::view(src);
  prog.*sampler = xh::Sampler2D{&view, {}};
  xh::Framebuffer fb;
  fb.color[0] = &dst;
  xh::DrawState ps;
  ps.viewport = {0, 0, dw, dh};
  ps.textures[0] = &src;
  xh::Renderer r(threads);
  r.post(ps, fb, prog);
  const double copy = copy_seconds(src, src.width() == dw ? dst : src);
  double total = 0.0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    r.post(ps, fb, prog);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  st.counters["copy_ms"] = copy * 1e3;
  st.counters["x_copy"] = total / double(st.iterations()) / copy;
  st.counters["Mpixels/s"] = double(dw) * dh * double(st.iterations()) / total * 1e-6;
}

void BM_Post3x3(benchmark::State& st) {
  const int w = static_cast<int>(st.range(0)), h = static_cast<int>(st.range(1));
  Box3x3 prog;
  run_pass(st, prog, &Box3x3::tex, w, h, w, h);
}

// Sobel over the colour, inked over it (the filter's defaults): over hashed texels, and
// over a shaded disc on white.
void BM_Sobel(benchmark::State& st) {
  const int w = static_cast<int>(st.range(0)), h = static_cast<int>(st.range(1));
  xh::Sobel prog;
  run_pass(st, prog, &xh::Sobel::image, w, h, w, h);
}
void BM_SobelShadedDisc(benchmark::State& st) {
  const int w = static_cast<int>(st.range(0)), h = static_cast<int>(st.range(1));
  xh::Sobel prog;
  run_pass(st, prog, &xh::Sobel::image, w, h, w, h, shaded_disc_texel);
}

// Pixelation's passes at the default 9-pixel blocks: the block means, and the upscale
// of a means image back to full size.
void BM_PixelationMean(benchmark::State& st) {
  const int w = static_cast<int>(st.range(0)), h = static_cast<int>(st.range(1));
  xh::PixelationMean prog;
  const int ps = prog.pixelSize;
  run_pass(st, prog, &xh::PixelationMean::image, w, h, (w + ps - 1) / ps, (h + ps - 1) / ps);
}
void BM_PixelationUpscale(benchmark::State& st) {
  const int w = static_cast<int>(st.range(0)), h = static_cast<int>(st.range(1));
  xh::PixelationUpscale prog;
  const int ps = prog.pixelSize;
  run_pass(st, prog, &xh::PixelationUpscale::means, (w + ps - 1) / ps, (h + ps - 1) / ps, w, h);
}

}  // namespace

BENCHMARK(BM_Post3x3)
    ->Args({1920, 1080, 1})->Args({1920, 1080, 2})->Args({3840, 2160, 1})->Args({3840, 2160, 2})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Sobel)->Args({1920, 1080, 1})->Args({1920, 1080, 2})->Args({512, 512, 1})->Args({512, 512, 2})->Args({256, 256, 1})->Args({256, 256, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SobelShadedDisc)->Args({1920, 1080, 1})->Args({1920, 1080, 2})->Args({512, 512, 1})->Args({512, 512, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PixelationMean)->Args({1920, 1080, 1})->Args({1920, 1080, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PixelationUpscale)->Args({1920, 1080, 1})->Args({1920, 1080, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
