// Core pipeline throughput on the benchmark torus (issue 2): frame time, shaded
// fragments per second and input triangles per second, at 1920x1080, 1 and 2 threads,
// on both shading paths. Run: build/benchmarks/bench_pipeline
#include <benchmark/benchmark.h>

#include <memory>

#include "benchmarks/scenes.h"

namespace {

void BM_Torus(benchmark::State& st, int nu, int nv, xh::ShadingPath path) {
  const int threads = static_cast<int>(st.range(0));
  xh::bench::TorusScene scene(nu, nv, 1920, 1080);
  xh::Renderer renderer(threads);
  renderer.set_shading_path(path);
  scene.frame(renderer);  // warm: buffers reach their size once
  for (auto _ : st) {
    scene.frame(renderer);
    benchmark::ClobberMemory();
  }
  const auto& s = renderer.last_draw();
  st.counters["fragments/s"] =
      benchmark::Counter(double(s.fragments), benchmark::Counter::kIsIterationInvariantRate);
  st.counters["triangles/s"] =
      benchmark::Counter(double(s.primitives_in), benchmark::Counter::kIsIterationInvariantRate);
  st.counters["fragments"] = double(s.fragments);
  st.counters["vertex_ms"] = s.seconds_vertex * 1e3;
  st.counters["setup_ms"] = s.seconds_setup * 1e3;
  st.counters["raster_ms"] = s.seconds_raster * 1e3;
}

}  // namespace

BENCHMARK_CAPTURE(BM_Torus, 6k_simd, 60, 50, xh::ShadingPath::simd)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Torus, 6k_scalar, 60, 50, xh::ShadingPath::scalar)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Torus, 100k_simd, 250, 200, xh::ShadingPath::simd)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Torus, 1M_simd, 1000, 500, xh::ShadingPath::simd)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
