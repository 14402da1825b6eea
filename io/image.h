// Writing images by extension: .ppm by hand (no dependency, the tests' format), .png,
// .exr, .tif, .jpg and what else OpenImageIO writes through OpenImageIO (PRIVATE). The
// file appears whole or not at all: written beside the target under a temporary name,
// then renamed. RGBA8 targets are written as 8-bit RGB(A); RGBA32F as float (EXR keeps
// it; 8-bit formats convert).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "rasterizer/texture.h"

namespace xh {

// Throws xh::Error naming the path when the extension is unknown or the write fails.
void write_image(const Texture& image, const std::string& path);
// A contact sheet: the images in a grid (columns as needed for a near-square sheet),
// each labelled below with its name (DejaVu Sans from fonts-dejavu-core, drawn by
// OpenImageIO), written with write_image. All images must have one size.
void write_contact_sheet(const std::vector<std::pair<std::string, const Texture*>>& images, const std::string& path);
// Whether write_image knows the path's extension (checked before rendering).
bool image_extension_supported(const std::string& path);

}  // namespace xh
