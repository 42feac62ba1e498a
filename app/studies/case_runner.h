// The case runner of the studies (`grainscope study`, `grainscope tradeoff`): jobs, each a child
// process of this very binary (`grainscope run ...`, `grainscope tradeoff --case ...`), run a
// few at a time on this machine, or handed out to the ranks of an MPI job (mpirun, srun) when
// the command was started as one.
//
// Under MPI every rank offers `slots` places (rank 0, the coordinator, too: it only waits for
// its children and for messages, without spinning); rank 0 hands the next ready job to the
// first free place, in the order given (the caller puts the longest first), and hears back how
// each one ended. A rank runs its jobs on its own node, so their files must be on a file
// system every rank sees. The job's process is started with posix_spawn in its own process
// group (a Ctrl-C reaches the coordinator, which passes it on exactly once), and asks the
// kernel for a SIGINT when its parent dies (main.cpp, kParentEnv): a killed coordinator or
// worker leaves no orphan writing on, only interrupted runs that checkpointed.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace gs::studies {

struct Job {
    std::string id;
    std::vector<std::string> args; // the command line after the program: {"run", "scene.toml", ...}
    std::string log;               // its stdout and stderr (appended to: a resumed case keeps its past)
    std::string after;             // a job that must have ended first ("" = none)
};

struct JobEnd {
    int exit_code = 0;  // the process's exit code, 128 + the signal that killed it, or -1 (not run)
    double wall_s = 0;  // wall time of the process
    double cpu_s = 0;   // user + system CPU time of the process (and its children)
    int rank = 0;       // the MPI rank that ran it (0 locally)
    std::string reason; // exit_code -1: why it was not run (PoolCallbacks::blocked)
};

struct PoolCallbacks {
    // Asked just before a job starts (its `after` has ended): "" to run it, else why it is not
    // run; it then ends at once with exit_code -1 and that reason.
    std::function<std::string(const Job&)> blocked;
    std::function<void(const Job&, int rank)> started;
    std::function<void(const Job&, const JobEnd&)> ended;
};

// The environment variable by which a job's process learns its parent's pid (main.cpp).
inline constexpr const char* kParentEnv = "GRAINSCOPE_PARENT_PID";

// Whether this process was started as one rank of an MPI job (mpirun's or srun's
// environment), and whether this build has MPI at all (Debian's libopenmpi-dev at build time).
bool launchedUnderMpi();
bool builtWithMpi();

// The MPI job this process belongs to; rank 0 and size 1 when it runs alone.
struct World {
    int rank = 0, size = 1;
};

// Starts MPI when this process is a rank of an MPI job (a no-op otherwise, and in a build
// without MPI, where a launch under mpirun is refused with a message, throwing
// std::runtime_error). Call once, before anything else of the study; `finishWorld` at the end.
World startWorld();
void finishWorld(const World& w);

// Rank 0: runs `jobs` (in that order, each once its `after` has ended), `slots` at a time on
// each rank, calling back as they start and end. Returns 0 when all ended, 130 when a signal
// (SIGINT, SIGTERM) stopped it: the running jobs got a SIGINT each and were waited for.
int runJobs(const World& w, const std::vector<Job>& jobs, int slots, const PoolCallbacks& cb);

// Rank 0, at its end (after runJobs, or instead of it): tells the other ranks to stop once
// their jobs have ended.
void releaseRanks(const World& w);

// Ranks > 0: run what rank 0 hands out (it counts each rank's places), until it says stop. Returns the
// process's exit code (0, or 130 after a signal).
int serveJobs(const World& w);

// This binary's path (/proc/self/exe).
std::string selfPath();

} // namespace gs::studies
