// Colour maps, each a small table of control points interpolated linearly in sRGB.
// The renderer colours disks with these on the CPU; tests compute expected pixels with them.
#pragma once

#include <cstdint>

namespace gs::render {

struct Rgb8 {
    std::uint8_t r = 0, g = 0, b = 0;
    bool operator==(const Rgb8&) const = default;
};

enum class Colormap {
    Viridis,   // sequential, perceptual (dark blue-violet -> green -> yellow); 9 control points
    Heat,      // sequential, light yellow -> orange -> red -> dark red (box counts); 5 points
    Diverging, // blue -> near-white -> red, white at 0.5 (signed quantities); 5 points
};

// t in [0, 1] (clamped; NaN maps to 0).
Rgb8 colormap(Colormap map, double t);

// Fixed colours shared by the views and their legends.
constexpr Rgb8 kBackground{255, 255, 255};
constexpr Rgb8 kLightGrey{204, 204, 204};   // disks that are context only
constexpr Rgb8 kFaintGrey{232, 232, 232};   // disks under force chains and contacts
constexpr Rgb8 kBlack{0, 0, 0};
constexpr Rgb8 kWall{64, 64, 64};
constexpr Rgb8 kSlidingRed{160, 0, 0};     // sliding contacts (sliding view)
constexpr Rgb8 kClosedBlue{40, 90, 200};   // status view: closed (C)
constexpr Rgb8 kSlidingStatus{220, 30, 30};// status view: sliding (S)
constexpr Rgb8 kChanged{255, 200, 0};      // status view: status changed since the previous frame
constexpr Rgb8 kArrow{20, 40, 110};        // velocity arrows
constexpr Rgb8 kForce{30, 30, 30};         // force chains

} // namespace gs::render
