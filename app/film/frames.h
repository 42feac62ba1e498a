// Light frames for the renderer (render/frame.h), built from a snapshot of the state: live
// from the running simulation (collectSnapshot) or from a run file's /snapshots. Only what
// the views need is copied (render::FrameNeeds).
#pragma once

#include "render/frame.h"
#include "render/mapping.h"
#include "scene/scene_params.h"
#include "runfile/run_reader.h"
#include "runfile/snapshot.h"

#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

namespace gs {

// What a sequence of frames carries from one to the next, and the references of the
// loading: positions and orientations at its start (rotation and displacement views).
struct FrameContext {
    bool has_reference = false;
    std::vector<double> x0, theta0; // by disk id, at the start of loading
    double x_left0 = 0, y_bottom0 = 0, lx0 = 0, ly0 = 0;
    double t_load_start = 0;
    bool loading_started = false;
    std::unordered_map<std::uint64_t, std::int64_t> previous_status; // pair key -> status
    double previous_status_t = std::numeric_limits<double>::quiet_NaN(); // its moment (NaN: none yet)
    std::vector<render::HudPoint> history;                           // loading rows so far
    std::vector<double> history_t;                                   // their times (from a file)
    std::string title;
    // The box's size against time (the series' t, lx, ly, every row), for the walls' velocities
    // where a snapshot lacks them (SnapshotData::wall_v): a file's frames.
    std::vector<double> box_t, box_lx, box_ly;

    void setReference(const SnapshotData& d);
    // The moving walls' velocities (v_right, v_top) at time t from box_t/lx/ly: the central
    // difference of the rows either side of t (one-sided at the ends). False without two rows.
    bool wallVelocities(double t, double& v_right, double& v_top) const;
};

// The paper's hot disks (Sec. 4.3): those with an energy above the mean; their fraction of the
// disks and their share of the energy. any: false (and both 0) when there is no energy.
struct HotDisks {
    double fraction = 0, share = 0;
    bool any = false;
};
template <class T>
HotDisks hotDisks(const std::vector<T>& e) {
    double total = 0;
    for (T x : e) total += x;
    HotDisks h;
    if (e.empty() || !(total > 0)) return h;
    const double mean = total / static_cast<double>(e.size());
    double hot = 0, hot_e = 0;
    for (T x : e)
        if (x > mean) ++hot, hot_e += x;
    h.fraction = hot / static_cast<double>(e.size());
    h.share = hot_e / total;
    h.any = true;
    return h;
}

// The affine velocity field of a box whose left and bottom walls stand still while the right and
// top ones move at v_right, v_top: v_aff(x, y) = (v_right (x - x_left) / lx, v_top (y - y_bottom) / ly).
// Each disk's kinetic energy with its velocity less v_aff at its centre, plus its rotation's:
// (1/2) m |v - v_aff|^2 + (1/2) I omega^2 (m = rho pi r^2, I = m r^2 / 2). `how` says where the
// walls' velocities came from (empty: none known, the plain kinetic energy).
std::vector<double> nonAffineKineticEnergy(const SnapshotData& d, const FrameContext& ctx, double density,
                                           std::string& how);

// The status view's reference for a frame drawn from a file: the contacts of the snapshot
// before `t` (none when t is the first), so that a still or a film's first frame rings what
// changed since then rather than every contact.
void seedPreviousStatus(FrameContext& ctx, const RunFileReader& f, const SceneParams& scene, double t);

// The context of a run file up to time t: the loading's reference snapshot (/events/loading_start's
// step) and the HUD history from the regular loading rows of /series with t_row <= t.
FrameContext contextFromFile(const RunFileReader& file, const SceneParams& scene, double t);

// The renderer's settings from a scene's [render] section: size, HUD and zoom (the one place
// RenderParams becomes render::RenderSettings; the legend stays on).
render::RenderSettings renderSettings(const RenderParams& q);

// Each disk's displacement since the start of loading less the box's affine one (the box
// stretched from its size then, its left and bottom walls fixed), interleaved x, y; zeros
// without a reference (before the loading, or a periodic scene).
std::vector<double> nonAffineDisplacement(const SnapshotData& d, const FrameContext& ctx);

render::Frame buildFrame(const SnapshotData& d, const SceneParams& scene, const render::FrameNeeds& needs,
                         FrameContext& ctx);

} // namespace gs
