// Geometry-stage throughput (issue 3): the outline filter's silhouette geometry functor
// over GL_TRIANGLES_ADJACENCY on the 100k and 1M-triangle benchmark torus at 1920x1080,
// 1 and 2 threads. Counters: input primitives per second and emitted vertices per second
// of the geometry stage alone, plus the whole silhouette draw's frame time (lines drawn
// depth-tested over the filled torus, which is drawn once outside the timed loop).
// Run: build/benchmarks/bench_geometry
#include <benchmark/benchmark.h>

#include "benchmarks/scenes.h"
#include "npr/outline.h"
#include "rasterizer/adjacency.h"

namespace {

void BM_Silhouettes(benchmark::State& st, int nu, int nv) {
  const int threads = static_cast<int>(st.range(0));
  xh::bench::TorusScene scene(nu, nv, 1920, 1080);
  std::vector<uint32_t> adj;
  xh::build_adjacency(scene.mesh.indices, scene.mesh.positions, adj);
  xh::Outline outline;
  const glm::mat4 model = xh::torus_benchmark_model();
  outline.set_transforms(xh::make_transforms(xh::Camera{}, model, 1920.0f / 1080.0f));
  xh::Renderer renderer(threads);
  scene.frame(renderer);  // the filled surface the lines are tested against
  xh::DrawState lines = scene.state;
  lines.cull = xh::CullFace::none;
  lines.depth_func = xh::CompareFunc::lequal;
  lines.depth_write = false;
  lines.line_width = 2.0f;
  const xh::IndexBuffer ib{xh::IndexType::u32, adj.data(), adj.size()};
  auto draw = [&] {
    renderer.draw_elements(lines, scene.fb, outline, std::span<const xh::SurfaceAttribs<float>>(scene.verts),
                           xh::Topology::triangles_adjacency, ib);
  };
  draw();
  double gs_seconds = 0.0;
  for (auto _ : st) {
    draw();
    gs_seconds += renderer.last_draw().seconds_geometry;
    benchmark::ClobberMemory();
  }
  const auto& s = renderer.last_draw();
  const double iters = static_cast<double>(st.iterations());
  st.counters["gs_prims/s"] = double(s.geometry_invocations) * iters / gs_seconds;
  st.counters["gs_verts/s"] = double(s.geometry_vertices) * iters / gs_seconds;
  st.counters["gs_ms"] = gs_seconds / iters * 1e3;
  st.counters["lines"] = double(s.primitives_out);
  st.counters["fragments"] = double(s.fragments);
}

}  // namespace

BENCHMARK_CAPTURE(BM_Silhouettes, 100k, 250, 200)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Silhouettes, 1M, 1000, 500)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
