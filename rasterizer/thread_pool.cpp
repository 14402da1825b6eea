// Persistent worker pool (see thread_pool.h).
#include "rasterizer/thread_pool.h"

#include <chrono>

#include "rasterizer/error.h"

namespace xh {

ThreadPool::ThreadPool(int threads) {
  if (threads < 0 || threads > 256) {
    throw Error("thread pool: thread count " + std::to_string(threads) + " is outside 0..256");
  }
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  size_ = threads;
  threads_.reserve(size_ - 1);
  for (int i = 1; i < size_; ++i) threads_.emplace_back([this, i] { worker_main(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

void ThreadPool::drain(int worker) {
  for (;;) {
    const size_t i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= count_) break;
    fn_(ctx_, i, worker);
  }
}

void ThreadPool::run(size_t count, Fn fn, void* ctx) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    count_ = count;
    fn_ = fn;
    ctx_ = ctx;
    next_.store(0, std::memory_order_relaxed);
    busy_.store(size_ - 1, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  drain(0);
  // Wait for the others to finish their last item; they decrement busy_ when done.
  while (busy_.load(std::memory_order_acquire) != 0) std::this_thread::yield();
}

void ThreadPool::worker_main(int id) {
  uint64_t seen = 0;
  for (;;) {
    // Spin briefly for the next phase (a frame has several, microseconds apart), then sleep.
    const auto spin_until = std::chrono::steady_clock::now() + std::chrono::microseconds(200);
    while (generation_.load(std::memory_order_acquire) == seen &&
           std::chrono::steady_clock::now() < spin_until) {
      std::this_thread::yield();
    }
    if (generation_.load(std::memory_order_acquire) == seen) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != seen; });
    }
    seen = generation_.load(std::memory_order_acquire);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_) return;
    }
    drain(id);
    busy_.fetch_sub(1, std::memory_order_acq_rel);
  }
}

}  // namespace xh
