# Scenes in, images out: built-in models, glTF through tinygltf (PRIVATE: its types never
# reach the rest of the project).
find_package(TinyGLTF REQUIRED)
# OpenImageIO: PNG/EXR/... in and out (in its own module, below). Through pkg-config: Debian 12's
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
  text.cpp
  torus.cpp)
target_include_directories(crosshatch_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_io PUBLIC crosshatch_rasterizer PRIVATE TinyGLTF::TinyGLTF crosshatch_flags ${CMAKE_DL_LIBS})

# OpenImageIO in a module loaded on first use (oiio_module.h: linking it costs 0.5 s at
# every program start). It links nothing of ours.
add_library(crosshatch_oiio MODULE oiio_module.cpp)
target_include_directories(crosshatch_oiio PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_oiio PRIVATE PkgConfig::OpenImageIO crosshatch_flags)
set_target_properties(crosshatch_oiio PROPERTIES CXX_VISIBILITY_PRESET hidden)
add_dependencies(crosshatch_io crosshatch_oiio)
target_compile_definitions(crosshatch_io PRIVATE CROSSHATCH_OIIO_MODULE="$<TARGET_FILE:crosshatch_oiio>")
