// Image files: PNG and EXR written and read back give the same texels (8-bit exactly,
// float exactly); a PNG decoded as a texture has the file's top row first; a file over
// the pixel limit or not an image is refused with one line naming it.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "io/image.h"
#include "rasterizer/error.h"

namespace xh {
namespace {

namespace fs = std::filesystem;

Texture gradient(Format f, int w, int h) {
  Texture t(f, w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::vec4 c(float(x) / float(w - 1), float(y) / float(h - 1), float((x * 7 + y * 3) % 11) / 10.0f, 1.0f);
      if (f == Format::rgba8) {
        t.texels<uint32_t>()[size_t(y) * size_t(t.pitch()) + size_t(x)] =
            float_to_unorm8(c.r) | float_to_unorm8(c.g) << 8 | float_to_unorm8(c.b) << 16 | float_to_unorm8(c.a) << 24;
      } else {
        std::memcpy(t.data() + (size_t(y) * size_t(t.pitch()) + size_t(x)) * 16, &c, 16);
      }
    }
  return t;
}

TEST(Image, PngAndExrRoundTrip) {
  const fs::path dir = fs::temp_directory_path() / "crosshatch_image_test";
  fs::create_directories(dir);
  const Texture a = gradient(Format::rgba8, 37, 21);
  write_image(a, (dir / "a.png").string());
  const Texture ra = read_image((dir / "a.png").string());
  EXPECT_EQ(ra.format(), Format::rgba8);
  EXPECT_EQ(ra.bytes(), a.bytes());
  const Texture b = gradient(Format::rgba32f, 19, 12);
  write_image(b, (dir / "b.exr").string());
  const Texture rb = read_image((dir / "b.exr").string());
  EXPECT_EQ(rb.format(), Format::rgba32f);
  EXPECT_EQ(rb.bytes(), b.bytes());
}

TEST(Image, DecodedTexturesStartAtTheTopRow) {
  const fs::path dir = fs::temp_directory_path() / "crosshatch_image_test";
  fs::create_directories(dir);
  const Texture a = gradient(Format::rgba8, 8, 5);  // row 0 (GL's bottom) has green 0
  write_image(a, (dir / "t.png").string());        // the file's top row is a's row 4
  std::ifstream in(dir / "t.png", std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const Texture t = decode_texture(bytes.data(), bytes.size(), "t.png");
  ASSERT_EQ(t.width(), 8);
  ASSERT_EQ(t.height(), 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 8; ++x) EXPECT_EQ(t.read(x, y), a.read(x, 4 - y)) << x << "," << y;
}

TEST(Image, BadAndOversizedImagesAreRefused) {
  const fs::path dir = fs::temp_directory_path() / "crosshatch_image_test";
  fs::create_directories(dir);
  write_image(gradient(Format::rgba8, 64, 64), (dir / "big.png").string());
  try {
    read_image((dir / "big.png").string(), 1000);
    ADD_FAILURE() << "a 4096-pixel image passed a 1000-pixel limit";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("over the limit"), std::string::npos) << e.what();
  }
  const unsigned char junk[] = {0x89, 'P', 'N', 'G', 1, 2, 3, 4, 5, 6, 7, 8};
  try {
    decode_texture(junk, sizeof(junk), "junk.png");
    ADD_FAILURE() << "junk decoded";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("junk.png", 0), 0u) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_image((dir / "missing.png").string()), Error);
}

}  // namespace
}  // namespace xh
