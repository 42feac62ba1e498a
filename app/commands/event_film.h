// `grainscope movie FILE --event K`: the film of one precursor event (row K of
// /events/precursors, from 0). What it shows: every snapshot, regular or dense, with
//   t_start - before <= t <= t_end + after
// in time order (before and after default to the scene's output.pretrigger and
// output.dense_window, the stretch the trigger keeps dense output for around an event); with
// --zoom event, the square about the event's epicentre (the catalogue's x_epicentre,
// y_epicentre, radius) of half-width max(3 radius, 5 mean disk diameters) (at least 10 diameters
// across: a floor of 10 diameters' half-width would show most of the box at N = 1024, which is 32
// diameters across), kept inside the box (render::zoomedOn); and the event's numbers in the HUD.
// movieCommand films the plan.
#pragma once

#include "engine/precursors.h"
#include "render/frame.h"
#include "render/mapping.h"
#include "runfile/run_reader.h"
#include "scene/scene_params.h"

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace gs {

// A file or request that cannot give the film: the message names the file and what to do.
class EventFilmError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

struct EventFilmRequest {
    int event = 0;                                        // row of /events/precursors
    double before = std::numeric_limits<double>::quiet_NaN(); // NaN: output.pretrigger
    double after = std::numeric_limits<double>::quiet_NaN();  // NaN: output.dense_window
    bool zoom = false;                                    // --zoom event: needs the epicentre
};

struct EventFilm {
    int event = 0;
    std::size_t events = 0;   // rows of the table
    Precursor record;         // its row; t_end of an event left open is the last row's (or t_min)
    double before = 0, after = 0;
    double from = 0, to = 0;  // the window: t_start - before .. t_end + after
    std::vector<SnapshotInfo> frames; // the snapshots in the window, in time order
    // --zoom event: the catalogue's epicentre and radius (NaN without the request).
    double x_epicentre = std::numeric_limits<double>::quiet_NaN();
    double y_epicentre = std::numeric_limits<double>::quiet_NaN();
    double radius = std::numeric_limits<double>::quiet_NaN();
};

// The plan of the film. Throws EventFilmError for a file without precursor events, K out of
// range (saying how many there are), a negative or non-finite before/after, a file without
// snapshots, no snapshot in the window (saying which times there are), and, with the zoom, an epicentre the table lacks or
// holds as NaN (saying to rebuild the catalogue with `grainscope events FILE`).
EventFilm planEventFilm(const RunFileReader& file, const SceneParams& scene, const EventFilmRequest& request);

// Half-width of the zoom: max(3 radius, kZoomMinDiameters mean disk diameters), from `r` (radii).
inline constexpr double kZoomMinDiameters = 5;
double eventZoomHalfWidth(const EventFilm& film, const std::vector<double>& r);

// `s` zoomed on the film's epicentre, `frame` giving the box (render::zoomedOn).
render::RenderSettings eventZoom(const EventFilm& film, const render::RenderSettings& s, const render::Frame& frame,
                                 const std::vector<double>& r);

// The HUD's lines for the frame at time t: "event K of N", t - t_start, f/f0 at its start,
// M_s before -> min (drop %), the E_kin peak.
std::vector<std::string> eventHudLines(const EventFilm& film, double t);

} // namespace gs
