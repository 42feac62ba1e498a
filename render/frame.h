// A light frame: what the views draw, copied out of the engine (or out of a snapshot of
// a run file) so that the render thread never touches the simulation. Plain data, no GL.
// The copy holds only what the chosen views need (see FrameNeeds); unused arrays stay empty.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace gs::render {

// What a set of views needs copied into a frame.
struct FrameNeeds {
    bool disks = true;        // x, y, r (always, in practice)
    bool kinetic = false;     // ke per disk
    bool velocity = false;    // vx, vy
    bool contacts = false;    // contact points, ends, fn, status
    bool changed = false;     // status changed since the previous frame
    bool boxes = false;       // sliding contacts per box
    bool rotation = false;    // cumulative rotation since the start of loading
    bool displacement = false;// non-affine displacement since the start of loading
    bool nonaffine_kinetic = false; // ke per disk of the velocity less the box's affine field
};

struct FrameContact {
    std::int32_t i = 0, j = 0; // disk indices into the frame's arrays
    float px = 0, py = 0;      // contact point
    float fn = 0;              // normal force (>= 0)
    std::uint8_t status = 0;   // 0 closed (C), 1 sliding (S)
    bool changed = false;      // status differs from the previous frame (or new contact)
};

// Sliding contacts counted per box of a grid that tiles the box between the walls.
struct BoxGrid {
    int nx = 0, ny = 0;
    double x0 = 0, y0 = 0;        // lower-left corner of box (0, 0)
    double wx = 0, wy = 0;        // box size
    std::vector<int> counts;      // nx * ny, row-major from the bottom: counts[iy * nx + ix]
};

// One point of the HUD's live plots.
struct HudPoint {
    float f_over_f0 = 0, sliding = 0, ekin = 0;
};

struct Frame {
    // the moment
    double t = 0, t_load = 0, f_over_f0 = 0, strain = 0, ekin = 0;
    std::int64_t step = 0;
    int phase = 0;
    std::int64_t contacts_count = 0, sliding_count = 0;
    bool contacts_known = true; // false: a state stored without its contacts (the HUD says n/a)
    // hot grains (paper: the disks above the mean kinetic energy)
    double ke_hot_fraction = 0, ke_hot_share = 0;
    // the box: walls where they are (has_walls), else the bounding region
    bool has_walls = false;
    double x_left = 0, x_right = 1, y_bottom = 0, y_top = 1;
    // disks
    std::vector<float> x, y, r;
    std::vector<float> ke;            // kinetic energy per disk (translation + rotation)
    // The same of each disk's velocity less the box's affine velocity field at its centre
    // (app/film/frames.h, nonAffineKineticEnergy), their sum, and where the walls' velocities
    // came from ("": none known, so nothing was taken off).
    std::vector<float> ke_nonaffine;
    double ekin_nonaffine = 0;
    std::string affine_source;
    std::vector<float> vx, vy;
    std::vector<float> rotation;      // theta - theta at the start of loading [rad]
    std::vector<float> dx, dy;        // non-affine displacement since the start of loading
    std::vector<FrameContact> contacts;
    BoxGrid boxes;
    // the history up to this frame, for the HUD plots
    std::vector<HudPoint> history;
    std::string title;                // e.g. the scene name
    std::string vector_label;         // velocity view: what the arrows are, when not velocities
    double changed_since = std::numeric_limits<double>::quiet_NaN(); // status: the moment FrameContact::changed
                                                                     // compares with (NaN: none, a first frame)
    std::string view_label;           // the HUD's name of the view, when not the view's own (e.g. "mode")
    std::vector<std::string> notes;   // HUD lines under its numbers (e.g. the event a film shows); none: as before
};

} // namespace gs::render
