// Binary PPM (P6) output: the image format of the core issue, before OpenImageIO.
#pragma once

#include <string>

#include "rasterizer/texture.h"

namespace xh {

// Writes an rgba8 texture as 8-bit RGB, top row first (image files run top-down; GL's
// rows run bottom-up). Writes to a temporary file and renames it, so a failed write
// leaves no partial output. Throws xh::Error naming the path.
void write_ppm(const Texture& image, const std::string& path);

}  // namespace xh
