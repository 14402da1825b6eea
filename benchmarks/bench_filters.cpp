// Frame time per filter (issue 6): every filter chain on the built-in teapot (9216
// triangles) at 512x512 and 1920x1080, 1 and 2 threads, through render_frame (every pass),
// with the frame's buffers kept between frames. Run: build/benchmarks/bench_filters
// Mesa llvmpipe anchors (2 threads, 6k-triangle torus, 1920x1080, issue 10): toon 8.0 ms,
// toon + silhouettes 8.4 ms, Sobel 10.4 ms, toon + silhouettes + Sobel 21 ms.
#include <benchmark/benchmark.h>

#include "io/teapot.h"
#include "npr/frame.h"

namespace {

const char* kChains[] = {"diffuse", "toon", "rim", "gooch", "hatching", "toon+outlines", "diffuse+sobel",
                         "gooch+sobel", "diffuse+pixelation", "toon+outlines+sobel"};

void BM_Filter(benchmark::State& st) {
  const std::string name = kChains[st.range(0)];
  const int w = int(st.range(1)), h = int(st.range(2)), threads = int(st.range(3));
  static const xh::Mesh teapot = xh::make_teapot();
  xh::FrameScene scene;
  scene.mesh = &teapot;
  scene.camera = xh::orbit_camera(teapot, float(w) / float(h));
  xh::Renderer r(threads);
  xh::FilterChain chain = xh::FilterChain::parse(name);
  // Buffers kept between frames, as a GL application keeps its FBOs (frame.h, FrameCache).
  xh::FrameCache cache;
  cache.recycle(xh::render_frame(r, scene, chain, w, h, nullptr, &cache));  // warm: tonal art map, pool
  for (auto _ : st) {
    xh::Texture image = xh::render_frame(r, scene, chain, w, h, nullptr, &cache);
    benchmark::DoNotOptimize(image.data());
    cache.recycle(std::move(image));
  }
  st.SetLabel(name);
}

void args(benchmark::internal::Benchmark* b) {
  for (int c = 0; c < int(sizeof(kChains) / sizeof(kChains[0])); ++c)
    for (auto [w, h] : {std::pair{512, 512}, std::pair{1920, 1080}})
      for (int t : {1, 2}) b->Args({c, w, h, t});
}

}  // namespace

BENCHMARK(BM_Filter)->Apply(args)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
