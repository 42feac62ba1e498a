// status: contact points, closed (C) blue and sliding (S) red, a yellow ring where the status
// changed since the previous frame.
#include "scene_builder.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace gs::render {

namespace {
void build(SceneBuilder& b) {
    Legend& lg = b.s.legend;
    b.plainDisks(kFaintGrey);
    const float rd = b.dotRadius(0.3, 1.5);
    std::size_t nc = 0, ns = 0, nch = 0;
    for (const FrameContact& c : b.f.contacts)
        if (c.changed) b.s.dots.push_back(disk(c.px, c.py, 1.8f * rd, kChanged)), ++nch;
    for (const FrameContact& c : b.f.contacts) {
        b.s.dots.push_back(disk(c.px, c.py, rd, c.status == 1 ? kSlidingStatus : kClosedBlue));
        ++(c.status == 1 ? ns : nc);
    }
    lg.title = "contact status";
    lg.swatches.push_back({LegendSwatch::Shape::Disk, kClosedBlue, 3, "C closed (" + std::to_string(nc) + ")"});
    lg.swatches.push_back({LegendSwatch::Shape::Disk, kSlidingStatus, 3, "S sliding (" + std::to_string(ns) + ")"});
    char since[64];
    if (std::isnan(b.f.changed_since)) std::snprintf(since, sizeof since, "changed: no earlier moment");
    else std::snprintf(since, sizeof since, "changed since t = %.5g (%zu)", b.f.changed_since, nch);
    lg.swatches.push_back({LegendSwatch::Shape::Ring, kChanged, 5, since});
}
} // namespace

extern constinit const ViewDescriptor kViewStatus = {
    .id = View::Status,
    .name = "status",
    .help = "contact points, closed (C) blue and sliding (S) red; a yellow ring where the status changed",
    .needs = {.contacts = true, .changed = true},
    .build = build,
};

} // namespace gs::render
