# Scenes in, images out: built-in models, glTF through tinygltf (PRIVATE: its types never
# reach the rest of the project).
find_package(TinyGLTF REQUIRED)
# OpenImageIO: PNG/EXR/... out (PRIVATE, as tinygltf). Through pkg-config: Debian 12's
# CMake package config names /usr/bin/iconvert, which only openimageio-tools installs.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OpenImageIO REQUIRED IMPORTED_TARGET OpenImageIO)
add_library(crosshatch_io
  gltf.cpp
  image.cpp
  mesh.cpp
  ppm.cpp
  teapot.cpp
  teapot_data.cpp
  torus.cpp)
target_include_directories(crosshatch_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_io PUBLIC crosshatch_rasterizer PRIVATE TinyGLTF::TinyGLTF PkgConfig::OpenImageIO crosshatch_flags)
