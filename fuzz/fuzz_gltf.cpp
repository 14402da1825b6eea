// libFuzzer target: the glTF loader on arbitrary bytes (cases.h, gltf_case).
#include <cstdio>
#include <cstdlib>

#include "fuzz/cases.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    xh::fuzz::gltf_case(data, size);
  } catch (const std::logic_error& e) {
    std::fprintf(stderr, "fuzz_gltf: %s\n", e.what());
    std::abort();
  }
  return 0;
}
