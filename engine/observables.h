// The paper's measurements of one moment, computed from the state on demand.
#pragma once

#include "simulation.h"

#include <string>
#include <vector>

namespace gs {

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
};

// Names of the series columns, in the order of sampleValues().
const std::vector<std::string>& sampleNames();
std::vector<Real> sampleValues(const Sample& s);

// Measures the state. Transition counts are those accumulated since the last sample.
Sample measure(const Simulation& sim);

// Mean overlap / radius over the touching disk pairs (delta / ((r_i + r_j)/2)).
Real meanOverlapRatio(const Simulation& sim);

} // namespace gs
