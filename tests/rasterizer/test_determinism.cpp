// The determinism contract (DESIGN.md): the same draws give the same bytes with 1, 2 and
// 16 threads, run after run, on the float (reference) and SIMD shading paths, and with
// the generic and the AVX-512 build of the fast path; and the thread pool's hand-out of
// items, which the contract relies on to run every item once whatever the thread count.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>
#include <vector>

#include "io/torus.h"
#include "npr/camera.h"
#include "npr/diffuse.h"
#include "rasterizer/thread_pool.h"
#include "tests/rasterizer/helpers.h"

namespace xh::test {
namespace {

// A frame whose result depends on fragment order: the lit torus under depth test, then
// many overlapping translucent triangles alpha-blended over it, into rgba8 and rgba32f.
struct Frame {
  Texture color, hdr, depth;
  explicit Frame(int w, int h)
      : color(Format::rgba8, w, h), hdr(Format::rgba32f, w, h), depth(Format::depth32f, w, h) {}
};

void render(Renderer& r, Frame& f) {
  const int w = f.color.width(), h = f.color.height();
  f.color.clear(glm::vec4(1.0f));
  f.hdr.clear(glm::vec4(0.0f));
  f.depth.clear_depth(1.0f);
  Framebuffer fb;
  fb.color[0] = &f.color;
  fb.depth = &f.depth;
  DrawState s;
  s.viewport = {0, 0, w, h};
  s.depth_test = true;
  s.cull = CullFace::back;
  static const Mesh mesh = make_torus(60, 50);
  std::vector<Diffuse::Attribs<float>> verts(mesh.positions.size());
  for (size_t i = 0; i < verts.size(); ++i) {
    verts[i].position = tvec3<float>(mesh.positions[i]);
    verts[i].normal = tvec3<float>(mesh.normals[i]);
  }
  Diffuse prog;
  prog.set_transforms(make_transforms(Camera{}, glm::rotate(glm::mat4(1), 0.35f, glm::vec3(1, 0, 0)),
                                      float(w) / float(h)));
  r.draw_elements(s, fb, prog, std::span<const Diffuse::Attribs<float>>(verts), Topology::triangles,
                  IndexBuffer{IndexType::u32, mesh.indices.data(), mesh.indices.size()});

  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-1.2f, 1.2f), c(0.0f, 1.0f);
  std::vector<ColorVertex> tris;
  for (int i = 0; i < 3000; ++i) tris.push_back(cv(u(rng), u(rng), u(rng) * 0.5f, 1, c(rng), c(rng), c(rng), c(rng)));
  Framebuffer fb2;
  fb2.color[0] = &f.hdr;
  DrawState s2;
  s2.viewport = {0, 0, w, h};
  s2.blend[0] = BlendState::alpha();
  draw(r, s2, fb2, ColorProgram{}, tris);
  fb2.color[0] = &f.color;
  draw(r, s2, fb2, ColorProgram{}, tris);
}

struct Hashes {
  uint64_t color, hdr, depth;
  bool operator==(const Hashes&) const = default;
};

Hashes run(int threads, ShadingPath path, Isa isa, int w = 203, int h = 157) {
  Renderer r(threads);
  r.set_shading_path(path);
  r.set_isa(isa);
  Frame f(w, h);
  render(r, f);
  return {hash(f.color), hash(f.hdr), hash(f.depth)};
}

TEST(Determinism, ThreadCountsAndRepeatsGiveIdenticalBytes) {
  const Hashes one = run(1, ShadingPath::simd, Isa::automatic);
  EXPECT_EQ(one, run(1, ShadingPath::simd, Isa::automatic)) << "twice in a row";
  EXPECT_EQ(one, run(2, ShadingPath::simd, Isa::automatic)) << "2 threads";
  EXPECT_EQ(one, run(16, ShadingPath::simd, Isa::automatic)) << "16 threads";
  // Many tiles at 1920x1080, where work stealing order varies most.
  EXPECT_EQ(run(1, ShadingPath::simd, Isa::automatic, 1920, 1080),
            run(16, ShadingPath::simd, Isa::automatic, 1920, 1080));
}

TEST(Determinism, ScalarAndSimdShadingGiveIdenticalBytes) {
  EXPECT_EQ(run(1, ShadingPath::scalar, Isa::generic), run(2, ShadingPath::simd, Isa::automatic));
}

TEST(Determinism, GenericAndAvx512BuildsGiveIdenticalBytes) {
  if (!cpu_has_avx512()) GTEST_SKIP() << "this processor has no AVX-512: only the generic build can run";
  EXPECT_EQ(run(2, ShadingPath::simd, Isa::generic), run(2, ShadingPath::simd, Isa::avx512));
}

TEST(Determinism, TheFrameIsNotTrivial) {
  // Guards the tests above against comparing two empty images.
  Renderer r(2);
  Frame f(203, 157);
  render(r, f);
  int lit = 0;
  for (int y = 0; y < 157; ++y)
    for (int x = 0; x < 203; ++x) lit += f.depth.read_depth(x, y) < 1.0f;
  EXPECT_GT(lit, 5000);
}

// The pool's hand-out (per-worker spans, the others' taken from the back): every item
// runs exactly once, on a worker id below the pool size, for counts below, at and above
// the thread count, and a pool is reusable phase after phase.
TEST(ThreadPool, EveryItemRunsOnceOnAValidWorker) {
  for (int threads : {1, 2, 3, 16}) {
    ThreadPool pool(threads);
    for (size_t count : {0, 1, 2, 5, 16, 17, 1000}) {
      std::vector<std::atomic<int>> runs(count);
      std::atomic<int> bad_worker{0};
      pool.parallel_for(count, [&](size_t i, int w) {
        runs[i].fetch_add(1);
        if (w < 0 || w >= threads) bad_worker.fetch_add(1);
      });
      for (size_t i = 0; i < count; ++i) {
        ASSERT_EQ(runs[i].load(), 1) << "item " << i << " of " << count << ", " << threads << " threads";
      }
      EXPECT_EQ(bad_worker.load(), 0) << count << " items, " << threads << " threads";
    }
  }
}

// A worker held up on its first item: the other takes the rest of its span (from the
// back), so all items still run once and the slow worker does not run them all. Item 0
// opens worker 0's span (items 0-31), and holds worker 0 until an item of that span has
// run on the other worker, which must finish its own span and take from worker 0's: then
// the test does not depend on how soon the other thread is scheduled (a fixed 50 ms wait
// was once too short in CI's sanitizer run, beside another test on the second core). If
// nothing is ever taken, the hold gives up after 10 s and the expectation fails.
TEST(ThreadPool, IdleWorkersTakeTheRestOfABusyWorkersSpan) {
  ThreadPool pool(2);
  constexpr size_t kCount = 64;
  std::vector<std::atomic<int>> runs(kCount);
  std::atomic<int> by_other{0};
  pool.parallel_for(kCount, [&](size_t i, int w) {
    runs[i].fetch_add(1);
    if (i == 0) {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (by_other.load() == 0 && std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    } else if (i < kCount / 2 && w != 0) {
      by_other.fetch_add(1);
    }
  });
  for (size_t i = 0; i < kCount; ++i) ASSERT_EQ(runs[i].load(), 1) << "item " << i;
  EXPECT_GT(by_other.load(), 0) << "no item of the busy worker's span was taken by the other";
}

}  // namespace
}  // namespace xh::test
