find_package(GTest REQUIRED)
add_executable(crosshatch_tests
  rasterizer/test_glsl.cpp
  rasterizer/test_fill_rules.cpp
  rasterizer/test_interpolation.cpp
  rasterizer/test_clipping.cpp
  rasterizer/test_setup.cpp
  rasterizer/test_output_merge.cpp
  rasterizer/test_packing.cpp
  rasterizer/test_assembly.cpp
  rasterizer/test_determinism.cpp
  rasterizer/test_errors.cpp
  rasterizer/test_geometry.cpp
  rasterizer/test_lines.cpp
  rasterizer/test_adjacency.cpp
  rasterizer/test_sampler.cpp
  rasterizer/test_post.cpp
  rasterizer/test_trace.cpp
  rasterizer/test_program.cpp
  rasterizer/test_vertex_arrays.cpp
  io/test_teapot.cpp
  io/test_gltf.cpp
  io/test_image.cpp
  io/test_normals.cpp
  npr/test_filters.cpp
  npr/test_verify.cpp
  npr/test_hostile.cpp
  npr/test_gl.cpp
  npr/test_stages.cpp
  test_regressions.cpp)
target_include_directories(crosshatch_tests PRIVATE ${PROJECT_SOURCE_DIR})
# Shared test data beside the project (absent in a user's clone: those tests skip).
target_compile_definitions(crosshatch_tests PRIVATE CROSSHATCH_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  CROSSHATCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(crosshatch_tests PRIVATE crosshatch_io crosshatch_npr GTest::gtest_main crosshatch_flags)
if(TARGET crosshatch_gl)
  target_link_libraries(crosshatch_tests PRIVATE crosshatch_gl)
endif()
include(GoogleTest)
gtest_discover_tests(crosshatch_tests DISCOVERY_TIMEOUT 60)

# Its own binary: it replaces the global operator new to count allocations.
add_executable(crosshatch_alloc_tests rasterizer/test_allocation.cpp)
target_include_directories(crosshatch_alloc_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(crosshatch_alloc_tests PRIVATE crosshatch_io crosshatch_npr GTest::gtest_main crosshatch_flags)
gtest_discover_tests(crosshatch_alloc_tests DISCOVERY_TIMEOUT 60)

# The command-line tool: bad options give one line and a non-zero exit, no output file.
add_test(NAME cli.render_torus COMMAND crosshatch render --scene torus:60x50 --size 64x48 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_torus.ppm)
add_test(NAME cli.render_teapot_outlines COMMAND crosshatch render --outlines --size 96x64 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_teapot.ppm)
add_test(NAME cli.bad_scene COMMAND crosshatch render --scene nothing.obj -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_scene.ppm)
set_tests_properties(cli.bad_scene PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_line_width COMMAND crosshatch render --outlines --line-width 0 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_lw.ppm)
set_tests_properties(cli.bad_line_width PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.unknown_option COMMAND crosshatch render --no-such-option)
set_tests_properties(cli.unknown_option PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_size COMMAND crosshatch render --size 100000x100000 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad.ppm)
set_tests_properties(cli.bad_size PROPERTIES WILL_FAIL TRUE)

# Filters from the command line (issue 6): every filter and the contact sheet; bad
# filters, parameters and output types refused with nothing written.
add_test(NAME cli.render_all COMMAND crosshatch render --all --size 160x120 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_all)
add_test(NAME cli.render_toon_png COMMAND crosshatch render teapot --filter toon+outlines --set toon.num_divisions=3 --size 96x64 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_toon.png)
add_test(NAME cli.bad_filter COMMAND crosshatch render --filter watercolor -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_filter.png)
set_tests_properties(cli.bad_filter PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_set COMMAND crosshatch render --filter toon --set toon.num_divisions=0 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_set.png)
set_tests_properties(cli.bad_set PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_extension COMMAND crosshatch render -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad.nope)
set_tests_properties(cli.bad_extension PROPERTIES WILL_FAIL TRUE)

# Scenes from the command line (issue 5): info, glTF cameras, scene choice, normals.
add_test(NAME cli.info_teapot COMMAND crosshatch info teapot)
set_tests_properties(cli.info_teapot PROPERTIES PASS_REGULAR_EXPRESSION "9216 triangles")
add_test(NAME cli.info_missing COMMAND crosshatch info nothing.gltf)
set_tests_properties(cli.info_missing PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_camera COMMAND crosshatch render --camera 3 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_camera.png)
set_tests_properties(cli.bad_camera PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_normals COMMAND crosshatch render --normals bumpy -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_normals.png)
set_tests_properties(cli.bad_normals PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_gltf_scene_on_teapot COMMAND crosshatch render --gltf-scene 1 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_gs.png)
set_tests_properties(cli.bad_gltf_scene_on_teapot PROPERTIES WILL_FAIL TRUE)
# Tests on ../shared/models: without it (a user's clone) they report skipped, saying why.
set(SHARED_MODELS ${PROJECT_SOURCE_DIR}/../shared/models)
function(shared_cli_test name)
  if(EXISTS ${SHARED_MODELS})
    add_test(NAME ${name} COMMAND ${ARGN})
  else()
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -E echo "skipped: needs ${SHARED_MODELS} (not in a user's clone)")
    set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  endif()
endfunction()
shared_cli_test(cli.info_duck crosshatch info ${SHARED_MODELS}/Duck/glTF/Duck.gltf)
if(EXISTS ${SHARED_MODELS})
  set_tests_properties(cli.info_duck PROPERTIES PASS_REGULAR_EXPRESSION "DuckCM.png': 512x512, 10 mip levels")
endif()
shared_cli_test(cli.render_duck_camera crosshatch render ${SHARED_MODELS}/Duck/glTF/Duck.gltf --camera 0 --filter toon+outlines --size 96x64 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_duck.png)
shared_cli_test(cli.render_scene_by_index crosshatch render ${SHARED_MODELS}/MultipleScenes/glTF/MultipleScenes.gltf --gltf-scene 1 --normals flat --size 64x64 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_scene1.png)
shared_cli_test(cli.bad_gltf_scene crosshatch render ${SHARED_MODELS}/MultipleScenes/glTF/MultipleScenes.gltf --gltf-scene 9 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_scene9.png)
if(EXISTS ${SHARED_MODELS})
  set_tests_properties(cli.bad_gltf_scene PROPERTIES WILL_FAIL TRUE)
endif()

# crosshatch verify (issue 7): the teapot's visibility and outlines agree with Embree.
add_test(NAME cli.verify_teapot COMMAND crosshatch verify --size 160x120 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_verify)
set_tests_properties(cli.verify_teapot PROPERTIES PASS_REGULAR_EXPRESSION " 0 errors")
shared_cli_test(cli.verify_duck_camera crosshatch verify ${SHARED_MODELS}/Duck/glTF/Duck.gltf --size 160x120 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_verify_duck)
add_test(NAME cli.verify_bad_set COMMAND crosshatch verify --set toon.num_divisions=3 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_verify_bad)
set_tests_properties(cli.verify_bad_set PROPERTIES WILL_FAIL TRUE)

# Limits and batches (issue 11): oversized work refused before allocating; a folder of
# models renders the good ones, reports the bad ones, exits 1, and leaves no files for them.
add_test(NAME cli.max_memory COMMAND crosshatch render --size 16384x16384 --max-memory 1000 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_big.png)
set_tests_properties(cli.max_memory PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.max_triangles COMMAND crosshatch render --scene teapot:256 --max-triangles 1000000 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_many.png)
set_tests_properties(cli.max_triangles PROPERTIES WILL_FAIL TRUE)
if(EXISTS ${SHARED_MODELS})
  set(BATCH_OUT ${CMAKE_CURRENT_BINARY_DIR}/cli_batch)
  add_test(NAME cli.batch_folder COMMAND bash -c
    "rm -rf '${BATCH_OUT}'; '$<TARGET_FILE:crosshatch>' render '${SHARED_MODELS}/Box' --size 48x32 -o '${BATCH_OUT}'; rc=$?; \
     test $rc -eq 1 && test -f '${BATCH_OUT}/glTF/Box.png' && test -f '${BATCH_OUT}/glTF-Binary/Box.png' && ! test -e '${BATCH_OUT}/glTF-Draco'")
else()
  add_test(NAME cli.batch_folder COMMAND ${CMAKE_COMMAND} -E echo "skipped: needs ${SHARED_MODELS} (not in a user's clone)")
  set_tests_properties(cli.batch_folder PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
endif()

# The GL path from the command line (issue 8): render with GL, compare every filter within
# its tolerance; without a GL path in the build they report skipped, saying why.
if(TARGET crosshatch_gl)
  add_test(NAME cli.render_gl COMMAND crosshatch render --backend gl --gl-device software --filter toon+outlines --size 96x64 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_gl.png)
  add_test(NAME cli.compare_all COMMAND crosshatch compare --all --gl-device software --size 200x150 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_compare)
  set_tests_properties(cli.compare_all PROPERTIES PASS_REGULAR_EXPRESSION "hatching\\+outlines .*\\[ok")
  # Built with the GL path but run where no context can be made (no Mesa drivers): skipped,
  # with the one line that says why.
  set_tests_properties(cli.render_gl cli.compare_all PROPERTIES SKIP_REGULAR_EXPRESSION "no OpenGL 4.5 core context")
  add_test(NAME cli.bad_backend COMMAND crosshatch render --backend vulkan -o ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_backend.png)
  set_tests_properties(cli.bad_backend PROPERTIES WILL_FAIL TRUE)
else()
  foreach(name cli.render_gl cli.compare_all)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -E echo "skipped: this build has no GL path (EGL and OpenGL not found at configure time)")
    set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  endforeach()
endif()

# crosshatch bench (issue 10): the table and the JSON; bad values refused.
add_test(NAME cli.bench_torus COMMAND crosshatch bench torus:60x50 --filter toon+outlines --size 128x96 --frames 2)
set_tests_properties(cli.bench_torus PROPERTIES PASS_REGULAR_EXPRESSION "toon\\+outlines +cpu .*raster")
add_test(NAME cli.bench_json COMMAND crosshatch bench --all --size 64x48 --frames 1 --json)
set_tests_properties(cli.bench_json PROPERTIES PASS_REGULAR_EXPRESSION "\"filter\": \"hatching\\+outlines\", \"cpu_ms\"")
add_test(NAME cli.bench_bad_frames COMMAND crosshatch bench --frames 0)
set_tests_properties(cli.bench_bad_frames PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bench_bad_backend COMMAND crosshatch bench --backend metal)
set_tests_properties(cli.bench_bad_backend PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bench_bad_gl_heap COMMAND crosshatch bench --gl-heap huge --size 64x48 --frames 1)
set_tests_properties(cli.bench_bad_gl_heap PROPERTIES WILL_FAIL TRUE)
if(TARGET crosshatch_gl)
  add_test(NAME cli.bench_both COMMAND crosshatch bench torus:60x50 --filter toon --size 128x96 --frames 2 --backend both --gl-device software)
  set_tests_properties(cli.bench_both PROPERTIES PASS_REGULAR_EXPRESSION "heap pinned.*gl/cpu [0-9.]+x" SKIP_REGULAR_EXPRESSION "no OpenGL 4.5 core context")
  # llvmpipe with glibc's malloc thresholds left alone, as an application has them.
  add_test(NAME cli.bench_gl_heap_default COMMAND crosshatch bench torus:60x50 --filter toon --size 128x96 --frames 2 --backend gl --gl-device software --gl-heap default --json)
  set_tests_properties(cli.bench_gl_heap_default PROPERTIES PASS_REGULAR_EXPRESSION "\"gl_heap\": \"default\".*\"gl_ms\"" SKIP_REGULAR_EXPRESSION "no OpenGL 4.5 core context")
endif()

# Per-pass counters (issue 9's --stats): printed, and written whole as JSON.
add_test(NAME cli.render_stats COMMAND crosshatch render --filter toon+outlines+sobel --size 96x64 --stats -o ${CMAKE_CURRENT_BINARY_DIR}/cli_stats.png)
set_tests_properties(cli.render_stats PROPERTIES PASS_REGULAR_EXPRESSION "outlines +5408 +9216 +[0-9]+ +[0-9]+ +[0-9]+")
add_test(NAME cli.render_stats_json COMMAND crosshatch render --all --size 64x48 --stats-json ${CMAKE_CURRENT_BINARY_DIR}/cli_stats.json -o ${CMAKE_CURRENT_BINARY_DIR}/cli_stats_all)
add_test(NAME cli.render_stats_json_valid COMMAND ${CMAKE_COMMAND} -DFILE=${CMAKE_CURRENT_BINARY_DIR}/cli_stats.json -P ${CMAKE_CURRENT_SOURCE_DIR}/check_json.cmake)
set_tests_properties(cli.render_stats_json_valid PROPERTIES DEPENDS cli.render_stats_json)
add_test(NAME cli.render_stats_gl_refused COMMAND crosshatch render --backend gl --stats -o ${CMAKE_CURRENT_BINARY_DIR}/cli_stats_gl.png)
set_tests_properties(cli.render_stats_gl_refused PROPERTIES WILL_FAIL TRUE)

# crosshatch stages and render --probe (issue 9): the files, the page in a browser, one
# pixel's provenance, and bad values refused.
add_test(NAME cli.stages COMMAND crosshatch stages --filter toon+outlines+sobel --set sobel.source=normal --size 200x150
         -o ${CMAKE_CURRENT_BINARY_DIR}/cli_stages)
set_tests_properties(cli.stages PROPERTIES PASS_REGULAR_EXPRESSION "stages of toon\\+outlines\\+sobel on teapot 200x150: [0-9]+ files")
find_program(CHROMIUM NAMES chromium chromium-browser google-chrome)
add_test(NAME cli.stages_page COMMAND ${CMAKE_COMMAND} -DCHROMIUM=${CHROMIUM} -DDIR=${CMAKE_CURRENT_BINARY_DIR}/cli_stages
         -P ${CMAKE_CURRENT_SOURCE_DIR}/check_stages_page.cmake)
set_tests_properties(cli.stages_page PROPERTIES DEPENDS cli.stages SKIP_REGULAR_EXPRESSION "SKIPPED: no chromium")
add_test(NAME cli.stages_bad_output COMMAND crosshatch stages -o ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
set_tests_properties(cli.stages_bad_output PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.render_probe COMMAND crosshatch render --filter toon+outlines --size 160x120 --probe 80,60 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_probe.png)
set_tests_properties(cli.render_probe PROPERTIES PASS_REGULAR_EXPRESSION "pass toon: pixel \\(80, 59\\).*-> written.*final colour written by: pass")
add_test(NAME cli.render_probe_outside COMMAND crosshatch render --size 160x120 --probe 160,0 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_probe_bad.png)
set_tests_properties(cli.render_probe_outside PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.render_probe_all COMMAND crosshatch render --all --probe 1,1 -o ${CMAKE_CURRENT_BINARY_DIR}/cli_probe_all)
set_tests_properties(cli.render_probe_all PROPERTIES WILL_FAIL TRUE)
