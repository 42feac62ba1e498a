// `grainscope tradeoff [--quick] -o DIR`: speed against accuracy, measured (docs/tradeoff.md).
//
// A fixed matrix of settings, one knob at a time about a reference (verlet, double,
// steps_per_contact 50, load.alpha x1, dynamic preparation, the base N); each setting's
// cases run as independent `grainscope tradeoff --case ID` child processes (--jobs at a
// time), each writing DIR/cases/ID.json when it is complete, so that a rerun skips them.
// Then DIR/tradeoff.csv, DIR/tradeoff.md and DIR/pareto.{png,svg}.
//
//   tradeoff.cpp         the matrix and the scheduler (progress, resume)
//   tradeoff_cases.cpp   one case in a child process: the runs and the figures measured
//   tradeoff_report.cpp  the report: statistics, differences, tables, the Pareto figure
#pragma once

#include "engine/simulation.h"

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace gs {

struct TradeoffOptions {
    std::string dir;          // -o: results (DIR/cases, DIR/runs, DIR/logs, the report)
    bool quick = false;       // the small matrix (biaxial_tiny, fewer steps): a few minutes
    int jobs = 2;             // child processes at a time
    int seeds = 5;            // seeds of every statistical setting (at the base N)
    std::string scenes = "scenes"; // where biaxial_small.toml, biaxial_tiny.toml, pair_head_on.toml, lammps_compression.toml are
    bool list = false;        // print the cases and exit
    bool report_only = false; // write the report from the finished cases, run nothing
    std::vector<std::string> only; // --settings: run only these settings (ids; the reference is always in)
    std::string case_id;      // internal: run this one case (what the child processes do)
};

int tradeoffCommand(const TradeoffOptions& o);

extern const char* const kTradeoffHelp;

// ---- shared by tradeoff.cpp and tradeoff_cases.cpp ----
namespace tradeoff {

struct Setting {
    std::string id;    // "reference", "spc_5", "float", "gear", "alpha_x4", "fire", "n_4096", ...
    std::string knob;  // "integrator.steps_per_contact", ...
    std::string value; // "5"
    std::vector<std::string> sets; // --set overrides of the loading (or, for prepare.method, of the preparation)
    int n = 0;                  // disks of its biaxial cases
    bool integration = false;   // also measured on the pair, the gas and the LAMMPS workload
    bool fire = false;          // prepared by FIRE
    double cost = 1;            // loading cost relative to the reference (for the estimate)
    int seeds = 0;              // seeds of its biaxial cases (0: the study's --seeds)
    std::string base;           // the setting its biaxial figures are compared with ("": the default)
};

enum class Kind { Prep, Load, Pair, Gas, Lammps };

struct Case {
    std::string id;
    Kind kind;
    int setting = 0; // index into Study::settings (Prep: the setting whose preparation it is)
    int seed = 0;
    std::string after; // case that must be complete first ("" = none)
    double cost = 1;   // estimated relative cost
};

struct Study {
    bool quick = false;
    std::string scenes;
    std::string biaxial_scene; // biaxial_small.toml (full) or biaxial_tiny.toml (quick)
    int n0 = 0;                // base N
    double alpha0 = 0;         // the scene's load.alpha
    double max_time = 0;       // the scene's load.max_time
    double f0 = 0, ramp_time = 0, window = 0; // walls.f0, load.ramp_time, events.window (start-up)
    long lammps_steps = 0;     // steps of the LAMMPS workload at t_c/50
    double lammps_dt = 0;      // its dt at t_c/50
    int seeds = 5;
    std::vector<Setting> settings;
    std::vector<Case> cases;
};

Study makeStudy(const TradeoffOptions& o);
int seedsFor(const Study& s, const Setting& st); // the seeds of a setting's biaxial cases
std::string prepId(const Study& s, int setting, int seed);

// A head-on collision of two disks (slots 0 and 1 on the x axis, disk 0 on the left) run to
// the simulation's end: the restitution (the relative velocity after over the one before) and
// the contact's duration, its ends interpolated between steps (the overlap's crossing of 0,
// then the unclamped normal force's kn delta + gamma_n v_n). The trade study's pair case and
// the schemes' tests measure with it.
struct HeadOn {
    Real restitution = 0, duration = 0;
};
HeadOn runHeadOn(Simulation& sim);

// Runs case `c` in this process and writes DIR/cases/<id>.json; returns an exit code.
int runCase(const Study& s, const Case& c, const std::string& dir);

// Whether case `c` has finished in DIR (DIR/cases/<id>.json, complete); its JSON to `out`.
bool caseDone(const std::string& dir, const Case& c, nlohmann::json* out = nullptr);
std::string hms(double seconds); // h:mm:ss

// Writes DIR/tradeoff.csv, tradeoff.md and pareto.png/.svg from the cases done so far
// (tradeoff_report.cpp); `elapsed` is the study's wall time. Returns an exit code.
int writeReport(const Study& s, const TradeoffOptions& o, double elapsed);

} // namespace tradeoff
} // namespace gs
