// "No allocation per frame" (DESIGN.md): once a Renderer has drawn a scene, drawing the
// same scene again allocates nothing: buffers, bins and counters keep their capacity.
// Counted by replacing the global operator new for this test binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "benchmarks/scenes.h"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace xh {
namespace {

TEST(Allocation, ASecondFrameAllocatesNothing) {
  for (int threads : {1, 2}) {
    bench::TorusScene scene(60, 50, 640, 360);
    Renderer r(threads);
    scene.frame(r);
    scene.frame(r);
    const long before = g_allocations.load();
    scene.frame(r);
    EXPECT_EQ(g_allocations.load() - before, 0) << threads << " threads";
    EXPECT_GT(r.last_draw().fragments, 10000u) << "the frame draws something";
  }
}

}  // namespace
}  // namespace xh
