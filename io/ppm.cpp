// PPM writer (see ppm.h).
#include "io/ppm.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "rasterizer/error.h"

namespace xh {

void write_ppm(const Texture& image, const std::string& path) {
  if (image.format() != Format::rgba8) {
    throw Error(path + ": PPM output needs an rgba8 image, not " + format_name(image.format()));
  }
  const int w = image.width(), h = image.height();
  std::vector<unsigned char> out;
  const std::string header = "P6\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  out.reserve(header.size() + size_t(w) * h * 3);
  out.insert(out.end(), header.begin(), header.end());
  const uint32_t* px = image.texels<uint32_t>();
  for (int y = h - 1; y >= 0; --y) {
    for (int x = 0; x < w; ++x) {
      const uint32_t v = px[size_t(y) * image.pitch() + x];
      out.push_back(v & 255u);
      out.push_back(v >> 8 & 255u);
      out.push_back(v >> 16 & 255u);
    }
  }
  const std::string tmp = path + ".partial";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  const bool ok = std::fwrite(out.data(), 1, out.size(), f) == out.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw Error(path + ": write failed (" + why + ")");
  }
}

}  // namespace xh
