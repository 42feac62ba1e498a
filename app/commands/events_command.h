// `grainscope events`: the precursor table (/events/precursors) rebuilt offline from a run
// file's series, compared with the table the run recorded online, and written back. Also the
// pieces `info` shares with it: printing the table (read by runfile/run_reader.h).
#pragma once

#include "runfile/event_catalogue.h"
#include "runfile/run_reader.h" // readPrecursorTable, which `info` shares
#include "engine/precursors.h"

#include <optional>
#include <string>
#include <vector>

namespace gs {

struct EventsOptions {
    std::string file;
    std::vector<std::string> sets; // section.key=value, applied on top of the file's /scene
    bool write = true;             // replace /events/precursors with the rebuilt table (--dry-run: false)
    bool json = false;
};

// Rebuilds the table with the scene's [events] parameters (overrides on top): the averaged
// rule from /events/cells (cells before /events/failure's t) when the file has cells of this
// width, else from cells made of the regular loading rows before failure (phase == 2, dense
// == 0 or no dense column, t < failure's t); the paper rule from those rows. Measures each
// event (event_catalogue.h), prints the list, the catalogue and whether the list equals the
// online table row by row (the detector's columns, exactly, bit for bit), and with `write`
// replaces /events/precursors by it and its catalogue (under the file's lock). Exit codes: 0 done, 2 bad file, bad override, or a file that a running
// grainscope is writing (the message names the file).
int eventsCommand(const EventsOptions& o);

// --help text of `grainscope events`, for main.cpp (CLI11):
//   app.add_subcommand("events", kEventsHelp)
//   positional  FILE.h5...         "the run file (several: --stats only)"
//   --set k=v   (repeatable)       "override a [events] parameter for the rebuild, e.g. --set events.threshold=0.05"
//   --dry-run                      "print the rebuilt events and the comparison; leave the file as it is"
//   --stats                        "the statistics of the recorded events of one or several files, pooled
//                                   (event_stats_command.h): reads only"
//   --json                         "print JSON instead of text"
inline constexpr const char* kEventsHelp =
    "Rebuild the precursor table of a run file offline with the scene's [events] parameters (rule, "
    "threshold, recovery, window, cell, significance, noise_cells, min_sliding; --set events.KEY=VALUE "
    "overrides them): the averaged rule from the file's cells (/events/cells; a file recorded before them "
    "gets cells made of its regular loading rows, with a note), the paper rule from the regular loading "
    "rows before failure. Measure each event on the file's rows and snapshots (the catalogue: where, how "
    "big, what changed, stability; docs/analyses.md), print the events, the catalogue and whether the "
    "events equal the table recorded during the run, and replace /events/precursors with the rebuilt "
    "table and its catalogue (not with --dry-run). Refused (exit 2) while a grainscope run or resume is "
    "writing the file.\n"
    "With --stats: read the /events/precursors tables of one or several run files (over seeds), as they are "
    "(no rebuild, nothing written), and print the statistics of the pooled events: the sizes Delta M_s/N "
    "and the E_kin peaks, each with a maximum-likelihood power-law fit (x_min by the Kolmogorov-Smirnov "
    "distance, alpha with its standard error, or why it was not fitted), the waiting times between "
    "successive events of a run (mean, median, fit) and the rate of events per unit f/f0 "
    "(docs/analyses.md, \"Event statistics\"). A missing file, a scene that is not biaxial or a file "
    "without a precursor table is an error naming the file (exit 2).";

// The list as `info` and `events` print it: a header and one line per event, each starting
// with `indent`. failure_reached: an event left open is "(into failure)", else "(open)".
std::string precursorListText(const std::vector<Precursor>& events, bool failure_reached, const std::string& indent);
// The list as a JSON array of objects (keys k, t_start, t_min, t_end, f_over_f0,
// sliding_before, sliding_min, sliding_max_before, drop_fraction, ekin_peak, t_ekin_peak,
// stiffness_min, ttest_max, complete, into_failure); `indent` precedes every line but the first.
// With `measures` (one per event), each object also holds the catalogue's columns
// (layout::event::measure names).
std::string precursorListJson(const std::vector<Precursor>& events, bool failure_reached, const std::string& indent,
                              const std::vector<EventMeasures>* measures = nullptr);
// The catalogue as text: one line per event (where, how big, what changed, stability).
std::string catalogueListText(const std::vector<EventMeasures>& measures, const std::string& indent);

} // namespace gs
