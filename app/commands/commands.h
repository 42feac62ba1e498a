// The subcommands of `grainscope`. Each returns the process exit code:
// 0 done, 1 numerical failure (or a write error during the run), 2 bad input or
// usage, 130 interrupted (checkpoint written, file closed).
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace gs {

enum ExitCode { kExitOk = 0, kExitNumerical = 1, kExitUsage = 2, kExitInterrupted = 130 };

struct RunOptions {
    std::string scene;
    std::string output;             // "" = runs/<scene name>.h5
    std::vector<std::string> sets;  // section.key=value
    bool quiet = false;
    bool profile = false;           // print the time spent in each stage of the step
    bool force = false;             // overwrite an existing output file
    double until = std::numeric_limits<double>::infinity(); // stop early at this run time t
    double checkpoint_every = 60.0; // wall-clock seconds
    bool durable = false;           // fdatasync every commit of the run file (power cuts)
};
int runCommand(const RunOptions& o);

struct ResumeOptions {
    std::string file;
    std::vector<std::string> sets;  // section.key=value: what may change mid-run (param_changes.h)
    double until = std::numeric_limits<double>::infinity(); // the run's time t
    bool quiet = false;
    bool profile = false;
    double checkpoint_every = 60.0;
    bool durable = false;
};
int resumeCommand(const ResumeOptions& o);

struct InfoOptions {
    std::string file;
    bool json = false;
    bool verify = false; // read every dataset and attribute: every checksum checked
};
int infoCommand(const InfoOptions& o);

struct FileDamage; // runfile/run_file.h

// The summary of a run file as text or JSON (used by `info` and at the end of a run). With
// `verified` (what `info --verify` found: nullopt, the file read back whole, or its first
// damage) the JSON begins with it ("verify"); the text's verdict line is infoCommand's.
std::string runSummary(const std::string& path, bool json, const std::optional<FileDamage>* verified = nullptr);

} // namespace gs
