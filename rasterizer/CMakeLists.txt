# The core: GLM + threads only. Knows buffers, textures and stages, never files or filters.
add_library(crosshatch_rasterizer
  adjacency.cpp
  assembly.cpp
  renderer.cpp
  sampler.cpp
  setup.cpp
  texture.cpp
  thread_pool.cpp
  trace.cpp)
target_include_directories(crosshatch_rasterizer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_rasterizer
  PUBLIC glm::glm Threads::Threads
  PRIVATE crosshatch_flags)
# Programs that instantiate the pipeline templates need the same determinism flags.
target_compile_options(crosshatch_rasterizer INTERFACE -ffp-contract=off -fno-math-errno -Wno-psabi)
