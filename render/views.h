// The views a frame can be drawn as: each is described in one place, its own file
// views/<name>.cpp (a ViewDescriptor: name, help, what it needs copied out of the engine, how
// it is drawn), and registered by one line in views/list.h. Everything here reads the registry.
#pragma once

#include "frame.h"
#include "mapping.h"

#include <array>
#include <string>
#include <string_view>

namespace gs::render {

// One value per line of views/list.h, in its order.
enum class View {
#define GS_VIEW(id) id,
#include "views/list.h"
#undef GS_VIEW
};

constexpr auto kAllViews = std::to_array<View>({
#define GS_VIEW(id) View::id,
#include "views/list.h"
#undef GS_VIEW
});

class SceneBuilder; // scene_builder.h

struct ViewDescriptor {
    View id;
    std::string_view name; // on the command line, in scene files, in output file names
    std::string_view help; // what it shows, one line
    FrameNeeds needs;      // what it needs copied into a frame (x, y, r always)
    // Its disks, segments, dots and legend into b.s (the walls are added after it).
    void (*build)(SceneBuilder& b);
};

// The registry's entry of v.
const ViewDescriptor& describe(View v);

// "ke", "ke-hot", "velocity", "sliding", "boxes", "forces", "status", "rotation", "displacement".
std::string_view viewName(View v);
// Throws std::invalid_argument naming the value and listing the allowed names.
View parseView(const std::string& name);
// "ke, ke-hot, velocity, ..." for help texts.
std::string viewNames();

FrameNeeds needsOf(View v);
// The union of what several views need.
FrameNeeds& operator|=(FrameNeeds& a, const FrameNeeds& b);

// The views with a colour scale that a ColourRange fixes: ke, rotation, displacement.
bool hasColourScale(View v);
// The top of the scale that frame f takes by itself in view v (ke: the largest kinetic energy;
// rotation: the 99th percentile of |rotation|; displacement: that of |displacement|); 0 when
// there is nothing to scale (or v has no colour scale).
double ownScaleTop(const Frame& f, View v);
// The range that a top gives in view v: ke [top 1e-6, top] (its 6 decades), rotation
// [-top, top], displacement [0, top]. A film's fixed range is that of the largest top of its
// frames (movie --range run).
ColourRange rangeFromTop(View v, double top);

} // namespace gs::render
