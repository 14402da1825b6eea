# The filters: shader programs over the core (one header per filter), the parameters they
# declare, the tonal art maps hatching samples, and the frame that chains the passes.
add_library(crosshatch_npr
  frame.cpp
  params.cpp
  tonal_art_map.cpp
  verify.cpp)
target_include_directories(crosshatch_npr PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_npr PUBLIC crosshatch_rasterizer crosshatch_io crosshatch_reference PRIVATE crosshatch_flags)
