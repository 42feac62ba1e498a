// The ke view's colour scale, public so that tests compute expected pixels with it.
#pragma once

#include "../colormap.h"
#include "../frame.h"
#include "../mapping.h"

#include <string>
#include <vector>

namespace gs::render {

// log10(ke) from hi - 6 to hi, hi = log10(max ke) (6 decades under the most energetic disk;
// ke <= 10^lo and ke <= 0 take the bottom colour).
struct KeScale {
    double lo = -6, hi = 0;
};
// fixed: a film's fixed range (ColourRange, energies lo > 0 .. hi) instead of the frame's own.
KeScale keScale(const Frame& f, const ColourRange* fixed = nullptr);
// The same over any per-disk energies (the ke-nonaffine view's).
KeScale keScaleOf(const std::vector<float>& ke, const ColourRange* fixed = nullptr);
Rgb8 keColor(double ke, const KeScale& s);

class SceneBuilder;
// The ke view over the energies `ke` (one per disk): disks in keColor, the legend's bar, title
// and scale notes. Shared by ke and ke-nonaffine.
void keLikeView(SceneBuilder& b, const std::vector<float>& ke, const std::string& title);

} // namespace gs::render
