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

// Reading images through OpenImageIO (any format it reads). Images larger than
// max_pixels (width times height) are refused from their header, before decoding.
inline constexpr uint64_t kMaxImagePixels = uint64_t(1) << 26;  // 8192 x 8192

// An image file as the framebuffer it was written from: bottom row first, so
// read_image(write_image(t)) gives t back. 8-bit files become rgba8, float ones (EXR,
// HDR) rgba32f; grey and RGB get alpha 1.
Texture read_image(const std::string& path, uint64_t max_pixels = kMaxImagePixels);

// Encoded image bytes (PNG, JPEG, ...) as an rgba8 texture in upload order: the file's
// first (top) row is row 0, as glTexImage2D takes it and as glTF's texture coordinates
// expect (uv (0, 0) is the image's upper left corner). `what` names the image in errors.
Texture decode_texture(const unsigned char* bytes, size_t size, const std::string& what,
                       uint64_t max_pixels = kMaxImagePixels);

}  // namespace xh
