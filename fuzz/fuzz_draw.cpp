// libFuzzer target: a full filter render of arbitrary geometry and parameters (cases.h,
// draw_case).
#include <cstdio>
#include <cstdlib>

#include "fuzz/cases.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    xh::fuzz::draw_case(data, size);
  } catch (const std::logic_error& e) {
    std::fprintf(stderr, "fuzz_draw: %s\n", e.what());
    std::abort();
  }
  return 0;
}
