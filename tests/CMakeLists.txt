find_package(GTest REQUIRED)
add_executable(crosshatch_tests
  rasterizer/test_glsl.cpp
  rasterizer/test_fill_rules.cpp
  rasterizer/test_interpolation.cpp
  rasterizer/test_clipping.cpp
  rasterizer/test_output_merge.cpp
  rasterizer/test_assembly.cpp
  rasterizer/test_determinism.cpp
  rasterizer/test_errors.cpp
  rasterizer/test_geometry.cpp
  rasterizer/test_lines.cpp
  rasterizer/test_adjacency.cpp
  rasterizer/test_sampler.cpp
  rasterizer/test_post.cpp
  io/test_teapot.cpp
  io/test_gltf.cpp
  npr/test_filters.cpp)
target_include_directories(crosshatch_tests PRIVATE ${PROJECT_SOURCE_DIR})
# Shared test data beside the project (absent in a user's clone: those tests skip).
target_compile_definitions(crosshatch_tests PRIVATE CROSSHATCH_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  CROSSHATCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(crosshatch_tests PRIVATE crosshatch_io crosshatch_npr GTest::gtest_main crosshatch_flags)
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
