// The paper's measurements of one moment, computed from the state on demand.
#pragma once

#include "simulation.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gs {

// Observers declare what they need: a row computes only the quantities some observer
// asked for (the union), so a run that records only t and ekin never pays for the
// t-test or the stiffness product. Fields nobody asked for are NaN.
enum Quantity : std::uint32_t {
    kQState = 1u << 0,       // t, step, phase, t_load, wall forces and box, strain, stress, work
    kQEkin = 1u << 1,        // ekin (O(N))
    kQEkinWalls = 1u << 2,
    kQElastic = 1u << 3,     // e_elastic (O(M))
    kQContacts = 1u << 4,    // contacts, sliding, fn_mean, fn_sliding_mean, pressure (O(M))
    kQTransitions = 1u << 5, // cs .. oc
    kQTTest = 1u << 6,       // ttest, ttest_mean, ttest_var, ttest_boxes (O(N + M))
    kQStiffness = 1u << 7,   // stiffness v.K.v / v.v (O(M), about one force evaluation)
    kQPower = 1u << 8,       // power of the applied wall forces
    kQHot = 1u << 9,         // ke_hot_fraction, ke_hot_share (O(N))
};
using Needs = std::uint32_t;
constexpr Needs kAllNeeds = (1u << 10) - 1;

// One row of the time series. Field order = column order of /series.
struct Sample {
    Real t = 0, step = 0, phase = 0, t_load = 0;
    Real f_x = 0, f_y = 0, f_over_f0 = 0;   // applied wall forces
    Real lx = 0, ly = 0, volume = 0;
    Real strain = 0, stress = 0;            // paper Sec. 3.1
    Real ekin = 0, ekin_walls = 0, e_elastic = 0, work = 0;
    Real contacts = 0, sliding = 0;         // M, M_s (disk-disk)
    Real fn_mean = 0, fn_sliding_mean = 0;  // NaN when there is none to average
    Real fw_left = 0, fw_right = 0, fw_bottom = 0, fw_top = 0; // disks on the walls
    Real cs = 0, sc = 0, so = 0, co = 0, os = 0, oc = 0;       // transitions since the previous row
    Real ttest = 0, ttest_mean = 0, ttest_var = 0, ttest_boxes = 0; // paper Eq. 11, sliding contacts
    Real stiffness = 0;                     // v.K.v / v.v
    Real power = 0;                         // of the applied wall forces (> 0: walls do work)
    Real ke_hot_fraction = 0, ke_hot_share = 0; // disks above the mean kinetic energy, their share of it
    Real dense = 0;                         // 1: an extra row of the trigger's dense interval
    Real pressure = 0;                      // contact virial (s_xx + s_yy)/2 over the box area
    // Not columns:
    Needs measured = 0;                     // what this row holds
    bool regular = true;                    // on the sample_interval grid (or the final row)
    TransitionCounts transitions_total{};   // cumulative transitions at this row
};

// Names of the series columns, in the order of sampleValues().
const std::vector<std::string>& sampleNames();
std::vector<Real> sampleValues(const Sample& s);
// The inverse of sampleValues(s) (the columns only).
void setSampleValues(Sample& s, const std::vector<Real>& values);
// Values of the columns `index` (positions in sampleNames()).
std::vector<Real> sampleValues(const Sample& s, const std::vector<int>& index);
// What the named columns need; throws std::invalid_argument naming an unknown column.
Needs needsOfColumns(const std::vector<std::string>& names);
// Positions of the named columns in sampleNames() (throws like needsOfColumns).
std::vector<int> columnIndex(const std::vector<std::string>& names);

// Measures the state: only the quantities in `needs` (others are NaN). Transition counts
// are those accumulated since the last sample. `workers`: between steps, on the thread that
// steps `sim` (the runner's series rows): the stiffness quotient is found on one of the
// step's worker threads while the calling thread finds the rest (Simulation::alongside;
// the same values: each is computed as alone).
Sample measure(const Simulation& sim, Needs needs = kAllNeeds, bool workers = false);

// How many times each expensive quantity was evaluated in this process (tests check that
// nobody pays for what nobody asked for).
struct EvaluationCounts {
    std::int64_t ttest = 0, stiffness = 0, hot = 0, elastic = 0;
};
EvaluationCounts evaluationCounts();

// Pressure of the disk-disk contacts: sum of fn d over the contacts / (2 area of the box);
// the periodic box or the walls' box (NaN for scenes with neither).
Real contactPressure(const Simulation& sim);

// Mean overlap / radius over the touching disk pairs (delta / ((r_i + r_j)/2)).
Real meanOverlapRatio(const Simulation& sim);

} // namespace gs
