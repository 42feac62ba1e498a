// The states of a precursor event, caught while the run goes (docs/analyses.md, "The states of
// an event"): the packing just before the onset and at the E_kin peak, at a time resolution
// no dense snapshot reaches. An event's burst spreads over the box in a few thousandths of a
// time unit (the paper: 0.63 % of the disks carry 85 % of E_kin at the peak, 16 % carry 64 %
// a Delta f/f0 of 4e-5 later), while dense snapshots come every output.dense_snapshot_interval
// (0.05 in the paper's scene): "the snapshot nearest the peak" shows the wave, not the burst.
//
// What is caught, on the steps of the watched loading (the precursor watch's steps) whose
// step number is a multiple of `every` (every = max(1, round(cell / (50 dt))): fifty
// captures a cell):
//   entry    of each cell [k cell, (k+1) cell) (precursors.h), the first capture in it;
//   peak     of each cell, the capture of largest E_kin (disks, translation and rotation;
//            the first on ties); it is a local maximum when a later capture (in the cell, or
//            the next cell's first) has less E_kin.
// The last kRing closed cells and the open one are kept. When the detector confirms an event
// (t_start, the centre of its onset cell), the event's states are
//   onset    the entry of the onset cell (or of the oldest cell kept, if the onset lies
//            further back): the packing just before M_s starts to plunge;
//   peak     the burst's peak: over the cells from the onset cell to the cell of t_end, the
//            first cell peak that is a local maximum and has at least half of the event's
//            rise of E_kin, onset.ekin + (E_max - onset.ekin) / 2 with E_max the largest cell
//            peak of the event; the largest cell peak when none is. The paper's precursor
//            spike ("E_kin increases quickly ... very soon decreases again, before M_s reaches
//            the minimum", its Fig. 13 taken "near the peak in E_kin, the last point of
//            instability"): the later, larger maximum of a weak event is the wave it sent out,
//            spread over the box.
// They are given out when the event ends (EventStates::ended). Everything is a copy of the
// state: the simulation is never touched, and the result does not depend on the output.
// The whole of it is saved in checkpoints (save/restore), so a run stopped and resumed
// catches the same states as a straight one.
#pragma once

#include "precursors.h"
#include "simulation.h"

#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <vector>

namespace gs {

// One caught state, disks in id order (row k is disk k, as in a snapshot).
struct EventState {
    double t = std::numeric_limits<double>::quiet_NaN();
    double ekin = std::numeric_limits<double>::quiet_NaN(); // disks, translation + rotation
    double f_x = 0, f_y = 0;
    std::int64_t step = -1, phase = 0;
    std::vector<double> x, v;          // interleaved: x0, y0, x1, y1, ...
    std::vector<double> theta, omega, r;
    std::vector<double> walls;         // x_left, x_right, y_bottom, y_top
    bool empty() const { return step < 0; }
};

// The state of `sim` now (its kinetic energy given, as computed by the caller).
EventState captureState(const Simulation& sim, double ekin);

class EventStates {
public:
    static constexpr std::size_t kRing = 10;  // closed cells kept (0.1 time units at cell = 0.01)
    static constexpr double kPerCell = 50;    // captures a cell

    explicit EventStates(double cell);

    // Every step the watch counts (the loading before failure), before the step's cell closes
    // in the watch.
    void step(const Simulation& sim);
    // One capture (what step() does on a capture step): the time, E_kin, and the state to
    // copy if it is kept (capture(ekin)). For tests, and for states not from a Simulation.
    void offer(double t, double ekin, const std::function<EventState(double)>& capture);
    // The detector confirmed an event (its record so far).
    void started(const Precursor& so_far);
    // The event ended: its onset and peak states (empty when none was caught: a replay, or a
    // watch that did not see the steps).
    void ended(const Precursor& record, EventState& onset, EventState& peak);
    void clear();

    std::int64_t every() const { return every_; }
    // The whole state as doubles (checkpoints); restore throws std::invalid_argument for a
    // malformed vector.
    std::vector<double> save() const;
    void restore(const std::vector<double>& s);

private:
    static constexpr std::size_t kCandidates = 16; // local maxima kept while an event is open

    struct Cell {
        std::int64_t index = std::numeric_limits<std::int64_t>::min();
        EventState entry, peak;
        bool followed = false; // a capture after the peak in the cell had less E_kin
        bool local = false;    // closed: the peak is a local maximum
    };
    void closeOpen(double next_ekin);
    void consider(const Cell& c);

    double width_;
    std::int64_t every_ = 0; // 0 until the first step (from its dt)
    Cell open_;
    std::deque<Cell> ring_;
    bool active_ = false;
    std::int64_t start_cell_ = 0;
    EventState onset_, best_;
    std::vector<EventState> candidates_; // local-maximum cell peaks, each above those before
};

} // namespace gs
