// A persistent pool of worker threads for the pipeline's parallel phases (vertex
// stage, setup and binning, tile rasterization).
//
// Why our own and not oneTBB: the determinism contract is tested at exact thread counts
// (1, 2 and 16 on a 2-core machine), which TBB's arenas cap at the hardware's
// concurrency unless a process-wide global_control is raised; the phases index
// per-worker scratch (bins, clipped vertices) by a worker id that must stay below the
// pool size; and a frame runs several short phases, where a spin-then-sleep wake costs
// microseconds. Threads are created once, never per pass (DESIGN.md measured per-pass
// creation making 2 threads slower than 1 at 512x512).
//
// Who calls: the Renderer, from one thread at a time. Which worker runs which item
// varies from run to run; every phase writes its results per item and merges them in item
// order, so the output never depends on it.
//
// How items are handed out: the range is cut into one contiguous span per worker. Each
// worker takes its own span's items from the front, in order, and when that is empty
// takes the other spans' items from their back ends, one at a time (so load still
// balances item by item). So each worker keeps to one region of the screen, in every
// phase of a frame (clear bands, tiles) and from frame to frame while the load is even:
// the lines it clears are the ones it then shades, and the tiles beside the one it draws
// are its own. With one shared counter the two workers drew side-by-side tiles at the
// same time, each over lines the other had cleared: the 6k torus's diffuse frame at
// 1080p on 2 threads took 4.5 ms (raster phase 3.8 ms), and takes 3.0 ms (2.5 ms) so.
// (No hardware counters on these VMs to tell the shares of cache and prefetch effects.)
#pragma once

#include <atomic>
#include <cstdint>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace xh {

class ThreadPool {
 public:
  // threads: total workers including the calling thread; 0 = hardware concurrency.
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return size_; }

  // Runs f(item, worker) for every item in [0, count), worker in [0, size()), and returns
  // when all are done. The caller is worker 0.
  template <class F> void parallel_for(size_t count, F&& f) {
    if (count == 0) return;
    if (size_ == 1 || count == 1) {
      for (size_t i = 0; i < count; ++i) f(i, 0);
      return;
    }
    using G = std::remove_reference_t<F>;  // F is a reference type for an lvalue f
    void* ctx = const_cast<void*>(static_cast<const void*>(&f));
    run(count, [](void* c, size_t i, int w) { (*static_cast<G*>(c))(i, w); }, ctx);
  }

 private:
  using Fn = void (*)(void*, size_t, int);
  void run(size_t count, Fn fn, void* ctx);
  void worker_main(int id);
  void drain(int worker);

  // One worker's span of items, [front, back), packed in one word so that the owner's
  // claims at the front and the others' at the back are each one compare-and-swap.
  struct alignas(64) Span {
    std::atomic<uint64_t> range{0};  // front in the low 32 bits, back in the high 32
  };
  static bool claim(Span& s, bool from_back, size_t& item);

  int size_ = 1;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<uint64_t> generation_{0};
  std::vector<Span> spans_;  // one per worker
  std::atomic<int> busy_{0};
  Fn fn_ = nullptr;
  void* ctx_ = nullptr;
  bool stop_ = false;
};

}  // namespace xh
