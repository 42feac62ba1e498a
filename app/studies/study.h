// `grainscope study STUDY.toml -o DIR`: an ensemble of runs (seeds, sizes, rates, any scene
// key) as one study, on this machine's cores or across the ranks of an MPI job
// (docs/studies.md).
//
// Each case is an ordinary run file DIR/<id>.h5 whose name says its values (n1024-seed3.h5),
// run by the case runner (case_runner.h) as `grainscope run` or `grainscope resume` child
// processes: a finished case is never run again, an interrupted one is resumed, a failed one
// is recorded with the engine's message (DIR/records/<id>.json) and the study goes on. Then
// DIR/study.h5 (every case's values and summary, and the pooled precursor table), study.csv,
// events.csv and study.md (the statistics of each group of seeds).
//
//   study.cpp         the study file, its cases, the scheduler and progress
//   study_report.cpp  the cases' summaries, the statistics, study.h5 / .csv / .md
//   study_plot.cpp    `grainscope plot DIR/study.h5 --figure ensemble-...`
#pragma once

#include "runfile/study_file.h"

#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace gs {

struct StudyOptions {
    std::string file;              // the study file (TOML)
    std::string dir;               // -o: where the cases' run files and the results go
    int jobs = 0;                  // cases at once on each rank (0: this machine's cores / the study's threads;
                                   // 1 a rank under MPI)
    std::vector<std::string> only; // --only KEY=V1,V2: run only the cases with these values (the rest wait)
    bool list = false;             // print the cases and their state, run nothing
    bool report_only = false;      // gather what is finished, run nothing
    bool retry_failed = false;     // run the failed cases again (from the start)
    bool quiet = false;            // no line per case (the final summary stays)
};

int studyCommand(const StudyOptions& o);
extern const char* const kStudyHelp;

namespace study {

// One case: the value of every axis (as TOML text, e.g. "1024", "0.0128", "\"gear\"").
struct Case {
    std::string id;                                        // n1024-seed3 (the run file's name)
    std::vector<std::pair<std::string, std::string>> values; // axis key -> value, in the axes' order
    double cost = 1;                                       // estimated relative cost (longest first)
};

// A study file, read and checked (every case's scene resolved once).
struct Plan {
    std::string path;              // the study file
    std::string text;              // its text
    std::string name;              // [study] name (default: the file's stem)
    std::string scene;             // [study] scene: the base scene's path (relative to the study file)
    int threads = 1;               // [study] threads: integrator.threads of every case
    std::vector<std::string> sets; // [study] set: overrides of every case
    std::vector<std::string> axes; // the keys varied, in the order first met
    std::vector<Case> cases;       // [[sweep]] products and [[case]] cases, duplicates removed
    bool events = true;            // [collect] events: pool the precursor tables
};

// Reads and checks a study file: a bad key, value or case throws SceneError naming the
// file, the key (or the case), the value and what is allowed.
Plan loadPlan(const std::string& path);

// The run file of a case, and its command-line overrides (--set KEY=VALUE each).
std::string caseFile(const std::string& dir, const Case& c);
std::vector<std::string> caseSets(const Plan& p, const Case& c);

// What the study keeps of a case beside its run file (DIR/records/<id>.json): how it ended
// last, the engine's message when it failed, the CPU and wall time of its processes so far.
struct Record {
    std::string status;  // "done", "failed", "interrupted"
    std::string message; // a failure's message (the engine's)
    int exit_code = 0;
    double cpu_s = 0, wall_s = 0;
    int segments = 0;
};
std::optional<Record> readRecord(const std::string& dir, const Case& c);

// Where a case stands in DIR: its run file (and record) read.
enum class State { Pending, Run, Resume, Done, Failed };
const char* stateName(State s);

// Gathers every case of the plan found in DIR into DIR/study.h5, study.csv, events.csv and
// study.md (study_report.cpp); `commit_of_study` is this build's. Returns an exit code.
int writeResults(const Plan& p, const std::string& dir, bool quiet);

// The axis of the replicas: the cases that differ only in it form a group.
inline constexpr const char* kSeedKey = "scene.seed";

// The statistics of a group's values (NaN values left out): mean, sample standard deviation
// and the standard error of the mean, sd / sqrt(n).
struct Stat {
    int n = 0;
    double mean = std::numeric_limits<double>::quiet_NaN();
    double sd = std::numeric_limits<double>::quiet_NaN();
    double se = std::numeric_limits<double>::quiet_NaN();
};
Stat statOf(const std::vector<double>& v);

// sd = A x^b fitted to the groups' standard deviations by weighted least squares on log sd
// against log x, each point weighted by the inverse variance of log sd for a normal sample,
// 1 / var = 2 (n - 1); b's standard error from the fit, scaled up by sqrt(chi2 / dof) when
// the points scatter more than their errors say. Needs at least two groups of n >= 2.
struct SpreadFit {
    double exponent = std::numeric_limits<double>::quiet_NaN();
    double exponent_se = std::numeric_limits<double>::quiet_NaN();
    double prefactor = std::numeric_limits<double>::quiet_NaN();
    double chi2_per_dof = std::numeric_limits<double>::quiet_NaN();
    int points = 0;
};
SpreadFit fitSpread(const std::vector<double>& x, const std::vector<Stat>& s);

// The groups of a study's cases: those that share the value of every axis but the seed.
struct Group {
    std::string label;                                       // "n = 1024" (or "all")
    std::vector<std::pair<std::string, std::string>> values; // the shared values
    std::vector<std::size_t> rows;                           // rows of /cases
};
std::vector<Group> groupsOf(const StudyData& d);

// A paired comparison by seed: for each group, its finished cases' values of a summary minus
// those of the case of the same seed in group `ref` (the same seed gives the same packing, so
// the seed-to-seed spread drops out), as a Stat of the differences (n = the pairs). The
// reference's own entry compares it with itself (n pairs of 0).
std::vector<Stat> pairedBySeed(const StudyData& d, const std::vector<Group>& groups, std::size_t ref,
                               const std::string& summary);

} // namespace study

// `grainscope plot DIR/study.h5 --figure ensemble-NAME -o OUT`: figure names and what each shows.
struct EnsembleFigure {
    std::string name, what;
};
std::vector<EnsembleFigure> ensembleFigures();
// Draws one (study_plot.cpp); an exit code of commands.h, messages to stderr.
int ensemblePlot(const std::string& study_file, const std::string& figure, const std::string& output, int width,
                 int height, bool force, const std::string& xaxis);

// The finished cases' run files of a study file (for the event figures of `plot`, pooled).
std::vector<std::string> studyRunFiles(const std::string& study_file);

} // namespace gs
