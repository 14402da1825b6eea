# libFuzzer targets (issue 11): build with the `fuzz` preset (clang), run with
# scripts/fuzz.sh. Every target links the fuzzer's main.
foreach(target fuzz_gltf fuzz_draw)
  add_executable(${target} ${target}.cpp)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE crosshatch_io crosshatch_npr crosshatch_flags)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
