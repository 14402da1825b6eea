// Text files out: written whole or not at all, as the images are (image.h).
#pragma once

#include <string>

namespace xh {

// Writes `text` to `path` through a temporary file renamed over it. Throws xh::Error
// naming `what` (the option or file the user knows it by) when it cannot.
void write_text_file(const std::string& path, const std::string& text, const std::string& what);

// A string's contents as a JSON string literal's (quotes, backslashes, control characters
// escaped; the quotes around it are the caller's).
std::string json_escape(const std::string& s);

}  // namespace xh
