// `grainscope render` and `grainscope movie`: pictures of a recorded run, from its snapshots.
#pragma once

#include <limits>
#include <string>

namespace gs {

struct PictureOptions {
    std::string file, view = "ke", output;
    std::string size;  // "WxH" (default 1280x720)
    std::string zoom;  // "x0,y0,x1,y1" in the packing's coordinates, y up
    bool no_hud = false;
    bool quiet = false;
};

struct RenderOptions : PictureOptions {
    bool has_step = false; // --step given (any value: a negative one is refused)
    long long step = -1;
    double time = std::numeric_limits<double>::quiet_NaN();
    double load = std::numeric_limits<double>::quiet_NaN(); // f/f0
};
// The snapshot nearest to --step, --time or --load drawn as one view into a PNG. Exit 2 with
// a message for a file without snapshots, a moment outside them (listing those there are),
// an unknown view or an unwritable output.
int renderCommand(const RenderOptions& o);

struct MovieOptions : PictureOptions {
    double from = -std::numeric_limits<double>::infinity(), to = std::numeric_limits<double>::infinity();
    int fps = 30, crf = 23;
    std::string preset = "veryfast";
};
// One frame per snapshot with from <= t <= to (dense event snapshots included), H.264 MP4.
int movieCommand(const MovieOptions& o);

} // namespace gs
