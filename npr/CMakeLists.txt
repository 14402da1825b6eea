# The filters: shader programs over the core (one header per filter), the parameters they
# declare, the tonal art maps hatching samples, and the frame that chains the passes.
add_library(crosshatch_npr
  frame.cpp
  params.cpp
  tonal_art_map.cpp
  verify.cpp
  compare.cpp
  stages.cpp)
target_include_directories(crosshatch_npr PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_npr PUBLIC crosshatch_rasterizer crosshatch_io crosshatch_reference PRIVATE crosshatch_flags)

# The optional GL path (npr/gl/): the same frames as GLSL through an OpenGL 4.5 core
# context without a window (EGL), to check the CPU pipeline and be checked by it. On by
# default where EGL and OpenGL are found; without them everything else builds and the GL
# tests say they are skipped.
find_package(OpenGL COMPONENTS OpenGL EGL)
if(OpenGL_OpenGL_FOUND AND OpenGL_EGL_FOUND)
  set(crosshatch_gl_default ON)
else()
  set(crosshatch_gl_default OFF)
endif()
option(CROSSHATCH_GL "Build the OpenGL path (EGL, headless)" ${crosshatch_gl_default})
if(CROSSHATCH_GL)
  set(glsl_files
    glsl/surface.vert glsl/surface.glsl glsl/rim_light.glsl glsl/surface_main.frag
    glsl/diffuse.frag glsl/toon.frag glsl/rim.frag glsl/gooch.frag glsl/hatching.frag
    glsl/gbuffer.frag glsl/outline.vert glsl/outline.geom glsl/outline.frag
    glsl/post.vert glsl/sobel.frag glsl/pixelation_mean.frag glsl/pixelation_upscale.frag)
  list(TRANSFORM glsl_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
  set(glsl_cpp ${CMAKE_CURRENT_BINARY_DIR}/glsl_sources.cpp)
  add_custom_command(OUTPUT ${glsl_cpp}
    COMMAND ${CMAKE_COMMAND} "-DFILES=${glsl_files}" -DOUT=${glsl_cpp} -P ${CMAKE_CURRENT_SOURCE_DIR}/glsl/embed.cmake
    DEPENDS ${glsl_files} ${CMAKE_CURRENT_SOURCE_DIR}/glsl/embed.cmake
    COMMENT "Embedding the GLSL filters"
    VERBATIM)
  add_library(crosshatch_gl gl/context.cpp gl/gl_frame.cpp ${glsl_cpp})
  target_include_directories(crosshatch_gl PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(crosshatch_gl PUBLIC crosshatch_npr PRIVATE OpenGL::OpenGL OpenGL::EGL crosshatch_flags)
  target_compile_definitions(crosshatch_gl PUBLIC CROSSHATCH_HAS_GL=1)
endif()
