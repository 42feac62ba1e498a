// `grainscope render` and `grainscope movie`: pictures of a recorded run, from its snapshots.
#pragma once

#include <limits>
#include <string>

namespace gs {

struct PictureOptions {
    std::string file, view = "ke", output;
    std::string size;  // "WxH" (default 1280x720)
    std::string zoom;  // "x0,y0,x1,y1" in the packing's coordinates, y up (movie --event: or "event")
    bool no_hud = false;
    bool no_legend = false; // no legend box (the HUD stays)
    std::string range;      // "" each frame's own colour scale; "LO,HI" fixed; movie: "run" (over its frames)
    bool quiet = false;
    bool force = false; // overwrite the output (output_rule.h)
};

struct RenderOptions : PictureOptions {
    // Batch stills (-o is then a directory): every view of the chosen moment (--view all), or
    // one view of every snapshot in [from, to] (--each-snapshot).
    bool each_snapshot = false;
    double from = -std::numeric_limits<double>::infinity(), to = std::numeric_limits<double>::infinity();
    bool has_step = false; // --step given (any value: a negative one is refused)
    bool has_time = false, has_load = false; // --time, --load given (a value that is not finite is refused)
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
    // --event K: film precursor event K (row K of /events/precursors, from 0) instead of
    // from .. to; --before / --after: how long before its start and after its end (NaN: the
    // scene's output.pretrigger and output.dense_window). --zoom event zooms on its epicentre.
    bool has_event = false;
    int event = -1;
    // --every DT: frames on the uniform grid t = from, from + DT, ... <= to (NaN: one frame a
    // snapshot), each the nearest snapshot, or with --rebuild the state rebuilt from the latest
    // snapshot at or before it and stepped to it exactly.
    double every = std::numeric_limits<double>::quiet_NaN();
    bool has_every = false; // --every given (NaN, 0 or less is refused)
    bool rebuild = false;
    double before = std::numeric_limits<double>::quiet_NaN(), after = std::numeric_limits<double>::quiet_NaN();
};
// One frame per snapshot with from <= t <= to (dense event snapshots included), or one per
// point of the --every grid, H.264 MP4; the frame count and the film's length are printed
// before the first frame, an ETA while encoding.
// With --event K: one frame per snapshot with t_start - before <= t <= t_end + after of event
// K, the event's numbers in the HUD (event_film.h); --zoom event: the square about its
// epicentre. Exit 2 with a message naming the file for K out of range (saying how many events
// there are), a file without precursors, no snapshot in the window (saying which times there
// are) and --zoom event without the catalogue's epicentre (rebuild it: `grainscope events FILE`).
int movieCommand(const MovieOptions& o);

// --help footer of `grainscope movie` (main.cpp).
inline constexpr const char* kMovieHelp =
    "Frames are snapshots: without --event and --every, one frame per snapshot with --from <= t <= --to (the "
    "trigger's dense snapshots included, so a film slows down near precursors); the count and the film's length "
    "are printed first. --every DT puts the frames on a uniform grid of run time instead, each the nearest "
    "snapshot, or with --rebuild the state rebuilt from the latest snapshot before it (walls at rest, springs "
    "from the recorded forces) and stepped to it, which costs the steps between. "
    "--event K films precursor event K (row K of /events/precursors, as `grainscope info` lists them, from 0): "
    "every snapshot, regular or dense, with t_start - B <= t <= t_end + A, where B (--before) defaults to the "
    "scene's output.pretrigger and A (--after) to output.dense_window, with the event's numbers in the HUD "
    "(f/f0 at its start, M_s before -> min and the drop, the E_kin peak, t - t_start). --zoom event shows the "
    "square about its epicentre (x_epicentre, y_epicentre, radius of /events/precursors) of half-width "
    "max(3 radius, 5 mean disk diameters), kept inside the box; a catalogue without them is rebuilt by "
    "`grainscope events FILE`.";

} // namespace gs
