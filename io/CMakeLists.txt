# Scenes in, images out: built-in models, glTF through tinygltf (PRIVATE: its types never
# reach the rest of the project).
find_package(TinyGLTF REQUIRED)
add_library(crosshatch_io
  gltf.cpp
  mesh.cpp
  ppm.cpp
  teapot.cpp
  teapot_data.cpp
  torus.cpp)
target_include_directories(crosshatch_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_io PUBLIC crosshatch_rasterizer PRIVATE TinyGLTF::TinyGLTF crosshatch_flags)
