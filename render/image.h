// An RGBA8 image, rows top-down (row 0 is the top of the picture), 4 bytes per pixel,
// no padding. The renderer keeps one per size and reuses it (a fresh 8 MB buffer costs
// ~21 ms in page faults here): a reference it returns is valid until its next draw.
#pragma once

#include <cstdint>
#include <vector>

namespace gs::render {

struct Image {
    int w = 0, h = 0;
    std::vector<std::uint8_t> rgba; // w * h * 4

    void resize(int width, int height) {
        w = width;
        h = height;
        rgba.resize(static_cast<std::size_t>(w) * h * 4);
    }
    const std::uint8_t* at(int x, int y) const { return rgba.data() + (static_cast<std::size_t>(y) * w + x) * 4; }
    std::uint8_t* at(int x, int y) { return rgba.data() + (static_cast<std::size_t>(y) * w + x) * 4; }
};

} // namespace gs::render
