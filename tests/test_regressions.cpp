// Every input kept in tests/regressions/ replayed through its fuzz case (fuzz/cases.h):
// the glTF loader and the draw path must handle each as they promise.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "fuzz/cases.h"

namespace xh {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs(const char* sub) {
  std::vector<fs::path> out;
  const fs::path dir = fs::path(CROSSHATCH_SOURCE_DIR) / "tests/regressions" / sub;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path());
  return out;
}

std::vector<uint8_t> read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(Regressions, GltfInputs) {
  const std::vector<fs::path> files = inputs("gltf");
  ASSERT_FALSE(files.empty());
  for (const fs::path& f : files) {
    const std::vector<uint8_t> b = read(f);
    EXPECT_NO_THROW(fuzz::gltf_case(b.data(), b.size())) << f;
  }
}

TEST(Regressions, DrawInputs) {
  const std::vector<fs::path> files = inputs("draw");
  ASSERT_FALSE(files.empty());
  for (const fs::path& f : files) {
    const std::vector<uint8_t> b = read(f);
    EXPECT_NO_THROW(fuzz::draw_case(b.data(), b.size())) << f;
  }
}

}  // namespace
}  // namespace xh
