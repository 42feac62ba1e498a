// PNG files of Images. The writer is Debian's stb_image_write compiled in png.cpp with zlib's
// compress2 at level 1 (~3x faster than libstb's own deflate at 1080p, shared/notes/stack.md).
#pragma once

#include "image.h"

#include <string>

namespace gs::render {

// Writes `img` as an RGBA PNG. Throws std::runtime_error naming the path and the cause
// (errno text, or an encoder failure).
void writePng(const std::string& path, const Image& img);
// Reads a PNG as RGBA (any PNG stb_image reads). Throws std::runtime_error naming the path.
Image readPng(const std::string& path);

} // namespace gs::render
