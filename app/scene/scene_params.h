// A scene as the app runs it: the engine's model (engine/params.h) and the app's own
// settings beside it, which the engine never sees: the precursor rule and whether to watch
// for it ([events]), what to film ([render]) and where a periodic packing came from.
// Resolved and checked by the scene file's reader (scene_file.h), whose range checks are the
// engine's (params_check.h).
#pragma once

#include "engine/params.h"
#include "engine/precursors.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gs {

// Precursors (paper Sec. 4): M_s plunges by at least `threshold` times the maximum of M_s
// reached before, then recovers by `recovery` times the drop. The rule's parameters are the
// detector's own (PrecursorParams, engine/precursors.h), not a copy of them.
struct EventParams : PrecursorParams {
    bool precursors = true; // detect them online (loading phase of biaxial scenes)
    bool states = true;     // catch each event's onset and peak states (averaged rule; engine/event_states.h)
};

// What the renderer films (read by the app's render observer; the engine ignores it).
struct RenderParams {
    std::vector<std::string> views;   // empty = rendering off
    Real interval = 0;                // simulated time between frames (0: use every)
    std::int64_t every = 0;           // steps between frames (0 and interval 0: off)
    int width = 1280, height = 720;
    int fps = 30;
    int crf = 23;
    std::string preset = "veryfast";
    bool movie = true;                // one MP4 per view beside the run file
    bool frames = false;              // numbered PNGs per view
    bool hud = true;
    bool legend = true;               // the view's legend box (colour bar, swatches)
    std::vector<Real> zoom;           // empty or {x0, y0, x1, y1}
    std::vector<Real> range;          // empty or {lo, hi}: a fixed colour range (render::ColourRange)
    std::string on = "always";        // "always" | "precursor" | "loading"
    int pretrigger_frames = 30;
    int threads = 1;                  // llvmpipe and x264 threads of the render thread
};

// Everything a run needs, as resolved from a scene file and its overrides: the model the
// engine runs (a Simulation takes it as a Model) and the app's settings.
struct SceneParams : Model {
    SceneParams() = default;
    // A model with the app's default settings (not explicit: tests and benchmarks build a
    // Model and record or film it as a scene).
    SceneParams(const Model& model) : Model(model) {}

    EventParams events;
    RenderParams render;
    // Where a periodic scene's disks and box came from (read by the scene loader): an
    // absolute path and its format ("lammps").
    std::string packing_file;
    std::string packing_format = "lammps";
};

// The 2D density of the disks (m = rho pi r^2): a biaxial scene's packing's, else its particles'.
inline double diskDensity(const SceneParams& s) {
    return s.type == SceneType::Biaxial ? s.packing.density : s.particles.density;
}

} // namespace gs
