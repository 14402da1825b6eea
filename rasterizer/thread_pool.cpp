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
  spans_ = std::vector<Span>(static_cast<size_t>(size_));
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

bool ThreadPool::claim(Span& s, bool from_back, size_t& item) {
  uint64_t r = s.range.load(std::memory_order_relaxed);
  for (;;) {
    const uint64_t front = r & 0xFFFFFFFFu, back = r >> 32;
    if (front >= back) return false;
    const uint64_t next = from_back ? (back - 1) << 32 | front : back << 32 | (front + 1);
    if (s.range.compare_exchange_weak(r, next, std::memory_order_relaxed)) {
      item = from_back ? back - 1 : front;
      return true;
    }
  }
}

void ThreadPool::drain(int worker) {
  size_t i;
  while (claim(spans_[worker], false, i)) fn_(ctx_, i, worker);
  for (int k = 1; k < size_; ++k) {
    Span& other = spans_[(worker + k) % size_];
    while (claim(other, true, i)) fn_(ctx_, i, worker);
  }
}

void ThreadPool::run(size_t count, Fn fn, void* ctx) {
  if (count > 0xFFFFFFFFu) {
    throw Error("thread pool: " + std::to_string(count) + " items (at most 2^32 - 1)");
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    ctx_ = ctx;
    for (int w = 0; w < size_; ++w) {
      const uint64_t b = count * w / size_, e = count * (w + 1) / size_;
      spans_[w].range.store(e << 32 | b, std::memory_order_relaxed);
    }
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
