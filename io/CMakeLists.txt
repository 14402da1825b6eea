# Scenes in, images out. Built-in models now; glTF (tinygltf) and image files
# (OpenImageIO) come in PRIVATE with their issue.
add_library(crosshatch_io
  ppm.cpp
  teapot.cpp
  teapot_data.cpp
  torus.cpp)
target_include_directories(crosshatch_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_io PUBLIC crosshatch_rasterizer PRIVATE crosshatch_flags)
