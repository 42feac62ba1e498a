// `grainscope events A.h5 [B.h5 ...] --stats`: the statistics of the precursor events of one or
// several run files, pooled (over seeds): the sizes ΔM_s/N and the E_kin peaks with a
// power-law fit, the waiting times, the rate against f/f0 (engine/event_stats.h; the method in
// docs/analyses.md, "Event statistics"). It only reads each file's /events/precursors
// (runfile/run_reader.h): nothing is rebuilt, nothing written. The pooled samples are also
// what `plot --figure event-sizes | waiting-times | event-rate` draws (plot.cpp).
#pragma once

#include "engine/event_stats.h"
#include "engine/precursors.h"

#include <stdexcept>
#include <string>
#include <vector>

namespace gs {

// A file the statistics cannot read, the file named in the message.
struct EventFileError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The events of one run file as the statistics read them.
struct RunEvents {
    std::string path;
    double n = 0;                  // N, the disks of the file's /scene
    std::vector<Precursor> events; // /events/precursors, in its order
    LoadSpan load;                 // the f/f0 of the loading rows before failure, first to last
    bool load_known = false;       // false: /series/f_over_f0 not recorded
};

// The pooled samples. An event left open (complete = 0: into failure, or at the end of the
// rows) has no size: its drop was cut short; it counts in the waiting times and the rate.
struct EventSamples {
    std::vector<RunEvents> runs;
    std::size_t events = 0; // all the rows of the tables
    std::size_t open = 0;   // of which left open (no size)
    std::vector<double> sizes;      // ΔM_s/N = (sliding_before - sliding_min) / N, complete events
    std::vector<double> ekin_peaks; // ekin_peak of the complete events (NaN where not recorded)
    std::vector<double> waits;      // waiting times between successive t_start of each run, pooled
    std::vector<double> loads;      // f_over_f0 (at t_start) of every event
    std::vector<LoadSpan> spans;    // the loading of each run whose f/f0 is known
};

// Reads the files (RunFileReader; throws EventFileError naming the file for a file that is
// missing or no run file, a scene that is not biaxial, a file without /events/precursors).
std::vector<RunEvents> readRunEvents(const std::vector<std::string>& files);
EventSamples poolEvents(std::vector<RunEvents> runs);
// The bins of the rate: sqrt(events) rounded, at least 4 and at most 20.
std::size_t rateBins(std::size_t events);

struct EventStatsOptions {
    std::vector<std::string> files;
    bool json = false;
};

// Prints the statistics; exit codes 0 done, 2 a bad file (EventFileError's message).
int eventStatsCommand(const EventStatsOptions& o);

} // namespace gs
