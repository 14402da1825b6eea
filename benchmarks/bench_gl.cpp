// CPU against GL, side by side (issue 8): each filter on the teapot and on the 6k benchmark
// torus, at 512x512 and 1920x1080, 1 and 2 threads (LP_NUM_THREADS for llvmpipe, the
// Renderer's threads for the CPU). Every iteration renders one frame on each backend,
// alternately, each into host memory (GL: glReadPixels), so the machine's noise falls on
// both alike; the counters are the mean frame times and their ratio gl/cpu (above 1: the
// CPU pipeline is faster).
//
//   build/benchmarks/bench_gl                                   # everything (a few minutes)
//   build/benchmarks/bench_gl --benchmark_filter='toon/.*/1920' # a subset
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "io/teapot.h"
#include "io/torus.h"
#include "npr/frame.h"
#include "npr/gl/gl_frame.h"

namespace {

const char* kChains[] = {"diffuse",        "toon",          "rim",
                         "gooch",          "hatching",      "diffuse+outlines",
                         "toon+outlines",  "diffuse+sobel", "diffuse+pixelation",
                         "toon+outlines+sobel"};

// One GL context at a time: llvmpipe reads LP_NUM_THREADS when its device opens.
xh::GlRenderer* gl_for(int threads, std::string* why) {
  static std::unique_ptr<xh::GlRenderer> r;
  static int current = -1;
  if (current != threads) {
    r.reset();
    current = threads;
    try {
      xh::steady_heap_for_benchmark();  // llvmpipe at its best in every run (context.h)
      xh::GlContextOptions o;
      o.threads = threads;
      r = std::make_unique<xh::GlRenderer>(o);
    } catch (const std::exception& e) {
      *why = e.what();
    }
  }
  return r.get();
}

void BM_CpuAgainstGl(benchmark::State& st) {
  const bool torus = st.range(0) == 1;
  const std::string name = kChains[st.range(1)];
  const int w = int(st.range(2)), h = int(st.range(3)), threads = int(st.range(4));
  static const xh::Mesh teapot = xh::make_teapot();
  static const xh::Mesh ring = xh::make_torus(60, 50);
  xh::FrameScene scene = xh::torus_benchmark_scene(ring);  // issue 10's scene
  if (!torus) {
    scene = xh::FrameScene{};
    scene.mesh = &teapot;
    scene.camera = xh::orbit_camera(teapot, float(w) / float(h));
  }
  std::string why;
  xh::GlRenderer* gl = gl_for(threads, &why);
  if (!gl) {
    st.SkipWithError(("no GL context: " + why).c_str());
    return;
  }
  xh::Renderer r(threads);
  xh::FilterChain chain = xh::FilterChain::parse(name);
  xh::FrameCache cache;
  cache.recycle(xh::render_frame(r, scene, chain, w, h, nullptr, &cache));  // warm: tonal art map, pool
  xh::FrameCache gl_cache;  // the read-back image, kept as the CPU path's is
  gl_cache.recycle(gl->render_frame(scene, chain, w, h, nullptr, &gl_cache));  // warm: programs, buffers
  double cpu_s = 0.0, gl_s = 0.0;
  using clock = std::chrono::steady_clock;
  for (auto _ : st) {
    const auto t0 = clock::now();
    xh::Texture image = xh::render_frame(r, scene, chain, w, h, nullptr, &cache);
    const auto t1 = clock::now();
    xh::Texture glimage = gl->render_frame(scene, chain, w, h, nullptr, &gl_cache);
    const auto t2 = clock::now();
    benchmark::DoNotOptimize(image.data());
    benchmark::DoNotOptimize(glimage.data());
    cache.recycle(std::move(image));
    gl_cache.recycle(std::move(glimage));
    cpu_s += std::chrono::duration<double>(t1 - t0).count();
    gl_s += std::chrono::duration<double>(t2 - t1).count();
  }
  const double n = double(st.iterations());
  st.counters["cpu_ms"] = 1e3 * cpu_s / n;
  st.counters["gl_ms"] = 1e3 * gl_s / n;
  st.counters["gl/cpu"] = gl_s / cpu_s;
  st.SetLabel(std::string(torus ? "torus:60x50 " : "teapot ") + name);
}

void args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"torus", "chain", "w", "h", "threads"});
  for (int scene : {0, 1})
    for (int c = 0; c < int(sizeof(kChains) / sizeof(kChains[0])); ++c)
      for (auto [w, h] : {std::pair{512, 512}, std::pair{1920, 1080}})
        for (int t : {1, 2}) b->Args({scene, c, w, h, t});
}

}  // namespace

BENCHMARK(BM_CpuAgainstGl)->Apply(args)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3);
BENCHMARK_MAIN();
