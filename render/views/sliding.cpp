// sliding: light grey disks, a dark red dot at each sliding contact point.
#include "scene_builder.h"

#include <string>

namespace gs::render {

namespace {
void build(SceneBuilder& b) {
    Legend& lg = b.s.legend;
    b.plainDisks(kLightGrey);
    const float rd = b.dotRadius(0.3, 1.5);
    std::size_t count = 0;
    for (const FrameContact& c : b.f.contacts)
        if (c.status == 1) b.s.dots.push_back(disk(c.px, c.py, rd, kSlidingRed)), ++count;
    lg.title = "sliding contacts";
    lg.swatches.push_back(
        {LegendSwatch::Shape::Disk, kSlidingRed, 3, "sliding contact (" + std::to_string(count) + ")"});
    lg.swatches.push_back({LegendSwatch::Shape::Disk, kLightGrey, 6, "disk"});
}
} // namespace

extern constinit const ViewDescriptor kViewSliding = {
    .id = View::Sliding,
    .name = "sliding",
    .help = "light grey disks, a dark red dot at each sliding contact point",
    .needs = {.contacts = true},
    .build = build,
};

} // namespace gs::render
