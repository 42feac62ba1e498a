// Frames for the browser: RGBA images as JPEG (libjpeg-turbo through Debian's libjpeg-dev).
#pragma once

#include "render/image.h"

#include <string>

namespace gs::workbench {

// Baseline JPEG of `img` (alpha dropped), quality 1 .. 100, 4:2:0.
std::string encodeJpeg(const render::Image& img, int quality);

} // namespace gs::workbench
