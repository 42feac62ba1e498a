// The precursor catalogue (issue 32; docs/analyses.md, "The precursor catalogue"): each
// precursor event measured on a run file's rows and snapshots: where it happened and how
// localised its energy was (at the snapshot nearest its E_kin peak, on the non-affine kinetic
// energy: engine/event_measures.h), how big it was and what it changed in the contact
// network. Read-only: the file is read through a RunFileReader, every name is layout.h's.
//
// The states of an event: its caught onset and peak (/event_states, engine/event_states.h:
// the same t_start) when the file has them -> the "where" columns (the rise from the onset).
// Else, and for the rest, the snapshots (among /snapshots, none later than /events/failure's
// t when the run failed: a snapshot after failure shows the collapse, not the event):
//   peak    the snapshot nearest t_ekin_peak (the earlier on ties) with t in
//           [t_start, t_end + output.dense_window]            -> the "where" columns
//   before  the latest snapshot with t <= t_start              -> contacts lost, gained
//   after   the earliest snapshot with t >= t_end              -> contacts lost, gained
//   later   the latest snapshot with after < t <= t_end + output.dense_window
//                                                              -> lost/gained permanently
// output.dense_window, output.sample_interval, the density and N are those of the file's /scene.
// The rows (/series, regular and dense rows alike, in time order):
//   value at t   the row nearest t (the earlier on ties) within one sample_interval of it
//   drop             sliding_before - sliding_min (the record's)
//   drop_per_disk    drop / N
//   duration         t_end - t_start
//   stress_drop      the largest shortfall of stress below its trend over the rows of
//                    [t_start, t_end]: the trend a least-squares line through the rows of
//                    [t_start - 20 sample_interval, t_start] (stress = f_y/lx - f_x/ly =
//                    sigma1 - sigma2, engine/observables.h; under the force-controlled load it
//                    rises through an event, so the raw max - min measures the load's ramp)
//   energy_released  (e_elastic(t_start) - e_elastic(t_end)) + (work(t_end) - work(t_start)):
//                    the springs' energy given up plus the walls' work in the event, by the
//                    energy balance the kinetic energy gained plus the energy dissipated
//   contacts_change  contacts(t_min) - contacts(t_start)
//   t_stiffness_min  the time of the least stiffness over the rows in [t_start, t_end] (the
//                    first on ties; NaN stiffness skipped)
//   lead_time        t_ekin_peak - t_stiffness_min
// A column that cannot be measured is NaN and EventMeasures::why_nan says why, in the words of
// docs/analyses.md.
#pragma once

#include "run_reader.h"
#include "engine/event_measures.h"
#include "engine/precursors.h"

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace gs {

struct EventMeasures {
    static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    // Where: at the 'peak' snapshot, on the non-affine kinetic energy.
    double t_snapshot = kNaN;
    double t_rise_from = kNaN; // the state the rise is measured from
    double x_epicentre = kNaN, y_epicentre = kNaN, radius = kNaN;
    double hot_fraction = kNaN, hot_share = kNaN;       // the paper's measure on the raw E_kin
    double hot_fraction_na = kNaN, hot_share_na = kNaN; // the same on the non-affine E_kin
    double hot_fraction_rise = kNaN, hot_share_rise = kNaN; // the same on its rise over 'before' 
    // How big.
    double drop = kNaN, drop_per_disk = kNaN, energy_released = kNaN, stress_drop = kNaN, duration = kNaN;
    // What it changed.
    double contacts_lost = kNaN, contacts_gained = kNaN;
    double lost_permanently = kNaN, gained_permanently = kNaN;
    double contacts_change = kNaN;
    // Stability.
    double k_min = kNaN, t_stiffness_min = kNaN, lead_time = kNaN;

    // Not columns: the times of the snapshots used (NaN: none) and, for every NaN column,
    // why (its name in layout::event::measure -> the reason).
    double t_before = kNaN, t_after = kNaN, t_later = kNaN;
    std::map<std::string, std::string> why_nan;
};

struct EventCatalogueParams {
    EpicentreParams epicentre; // the epicentre's window
};

// The catalogue's columns (layout::event::measure), in their order, and one event's values in
// that order.
const std::vector<std::string>& eventMeasureNames();
std::vector<double> eventMeasureValues(const EventMeasures& m);
// The catalogue's columns of /events/precursors as the file holds them: nullopt when the table
// or all of those columns are absent (a file before the catalogue, or a segment still running),
// NaN for a column it lacks; why_nan is not recorded (empty).
std::optional<std::vector<EventMeasures>> readEventMeasures(const RunFileReader& file);

// One EventMeasures per event, in the order given. Reads /scene, /series and the snapshots the
// events use (each at most once while consecutive events need it). Throws as the reader does
// (h5::H5Error) for a series or snapshot it cannot read, SceneError for a /scene that cannot
// be parsed, std::invalid_argument for a bad window.
std::vector<EventMeasures> measureEvents(const RunFileReader& file, const std::vector<Precursor>& events,
                                         const EventCatalogueParams& params = {});

} // namespace gs
