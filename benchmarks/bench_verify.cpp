// The reference against the rasterizer (issue 7): the same primitive-id and depth buffers
// of the teapot (9216 triangles) at 1920x1080 from Embree (scene build + one ray per pixel
// centre in 16-ray packets) and from the rasterizer (one draw into R32UI + depth32f), 1 and
// 2 threads. Run: build/benchmarks/bench_verify; the label gives rays per second.
// For reference (issue 7): plain Embree primary rays ran at about 23 million rays/s one at
// a time and 87 million with ray streams on 2 threads of this kind of machine (6k triangles).
#include <benchmark/benchmark.h>

#include "io/teapot.h"
#include "npr/frame.h"
#include "rasterizer/reference/visibility.h"

namespace {

struct Scene {
  xh::Mesh mesh = xh::make_teapot();
  std::vector<glm::vec4> clip;
  Scene() {
    const xh::Camera cam = xh::orbit_camera(mesh, 1920.0f / 1080.0f);
    const xh::Transforms tf = xh::make_transforms(cam, glm::mat4(1.0f), 1920.0f / 1080.0f);
    for (const glm::vec3& p : mesh.positions) clip.push_back(tf.PVM * glm::vec4(p, 1.0f));
  }
  xh::VisibilityScene view() const { return {clip, mesh.indices, false}; }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

void BM_Reference(benchmark::State& st) {
  const int threads = int(st.range(0));
  const xh::VisibilityScene vs = scene().view();
  for (auto _ : st) benchmark::DoNotOptimize(xh::reference_visibility(vs, 1920, 1080, threads).prim.data());
  st.counters["rays/s"] = benchmark::Counter(1920.0 * 1080.0, benchmark::Counter::kIsIterationInvariantRate);
}

// The rays alone: scene built once, output buffers kept.
void BM_ReferenceRaysOnly(benchmark::State& st) {
  const int threads = int(st.range(0));
  const xh::VisibilityScene vs = scene().view();
  const xh::ReferenceScene ref(vs, threads);
  xh::VisibilityBuffers out;
  for (auto _ : st) {
    ref.visibility(1920, 1080, out);
    benchmark::DoNotOptimize(out.prim.data());
  }
  st.counters["rays/s"] = benchmark::Counter(1920.0 * 1080.0, benchmark::Counter::kIsIterationInvariantRate);
}

// Buffers allocated per call, as BM_Reference.
void BM_Rasterizer(benchmark::State& st) {
  xh::Renderer r(int(st.range(0)));
  const xh::VisibilityScene vs = scene().view();
  for (auto _ : st) benchmark::DoNotOptimize(xh::raster_visibility(r, vs, 1920, 1080).prim.data());
}

// Targets and output kept, as BM_ReferenceRaysOnly: clear, draw, read back.
void BM_RasterizerDrawOnly(benchmark::State& st) {
  xh::Renderer r(int(st.range(0)));
  const xh::VisibilityScene vs = scene().view();
  xh::VisibilityBuffers out;
  xh::VisibilityTargets targets;
  for (auto _ : st) {
    xh::raster_visibility(r, vs, 1920, 1080, out, targets);
    benchmark::DoNotOptimize(out.prim.data());
  }
}

}  // namespace

BENCHMARK(BM_Reference)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReferenceRaysOnly)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Rasterizer)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RasterizerDrawOnly)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
