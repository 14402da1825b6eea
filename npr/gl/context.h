// A headless OpenGL 4.5 core context through EGL: no window, no surface (EGL_KHR_surfaceless
// _context, EGL_KHR_no_config_context); render targets are FBOs. Found through
// EGL_EXT_platform_device (a GPU, or Mesa's software device: llvmpipe), else Mesa's
// surfaceless platform.
#pragma once

#include <string>

namespace xh {

struct GlContextOptions {
  // Only a software device (Mesa's llvmpipe): what the tests' tolerances are for.
  bool software_only = false;
  // llvmpipe's rasterizer threads (LP_NUM_THREADS, read when the device is opened); 0:
  // leave it as the environment says.
  int threads = 0;
};

// For a benchmark of the GL path (crosshatch bench, bench_gl): fixes glibc's malloc
// thresholds for the rest of the process, so that llvmpipe is timed at its best. llvmpipe
// allocates its scene (bins, vertex data) afresh every frame; glibc serves such blocks by
// mmap and returns them by munmap, or from the heap, as its dynamic thresholds happen to
// stand, and on a 2-core VM the fresh pages fault in at some 8 us each: the 100k torus's
// toon frame at 1080p took 24 ms or 49-58 ms from one process to the next (2,500-4,000 faults a
// frame in the slow ones). Pinned (mmap only above 32 MB, no trimming below 1 GiB), it
// takes 24 ms in every run. The CPU pipeline allocates nothing per frame, and its frame
// times are the same either way. Does nothing where the C library is not glibc.
void steady_heap_for_benchmark();

class GlContext {
 public:
  // Throws xh::Error with one line saying why no context could be made.
  explicit GlContext(const GlContextOptions& options = {});
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  void make_current();
  // "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) Mesa 22.3.6"
  const std::string& description() const { return description_; }
  bool software() const { return software_; }

 private:
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string description_;
  bool software_ = false;
};

}  // namespace xh
