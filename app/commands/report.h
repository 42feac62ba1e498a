// `grainscope report FILE.h5 -o DIR`: a finished biaxial run as the paper's figures, pictures
// and films, side by side with the paper's numbers, in a folder that needs nothing else to be
// read: DIR/index.html (no script, no network), the figures (PNG, and SVG from gnuplot), two
// short MP4 films, and DIR/report.json with every number shown.
#pragma once

#include <string>
#include <vector>

namespace gs {

struct ReportOptions {
    std::string file; // a biaxial run file that reached its loading
    std::string out;  // the folder (created; an existing report in it is replaced only with force)
    bool force = false;
    bool quiet = false;  // no progress lines
    bool films = true;   // false: no films (--no-films), the rest as usual
};

// Exit 0 written (figures the run has no data for are listed with the reason instead of drawn),
// 2 bad input: not a run file, not a biaxial run, no loading, an existing report without
// --force, an unwritable folder.
int reportCommand(const ReportOptions& o);

// --help footer of `grainscope report` (main.cpp).
inline constexpr const char* kReportHelp =
    "What it writes into DIR: index.html (open it in any browser; no script, nothing from the network), the paper's "
    "figures that a run can give under the paper's numbers (Figs. 2-9 from `plot`, PNG and SVG; Fig. 10 the sliding "
    "contacts 0.03 in f/f0 before failure; Table 1; for the first precursor Figs. 11/12/15 in one, the hot disks "
    "near its E_kin peak and at the next snapshot (Figs. 13, 14), the sliding contacts per box at its largest "
    "t-value (Fig. 16), M and M_s (Fig. 17) and stress-strain (Fig. 18) around it), two 640x360 films (the first "
    "precursor in ke-nonaffine, the failure in displacement), the claims table (each of the paper's findings, its "
    "value, this run's, the tolerance and why, holds or differs) and report.json with every number shown (its "
    "'run' is `grainscope info --json`). A figure the run has no data for (no dense snapshot near the event, no "
    "failure) is listed with the reason instead. Progress goes to stderr.";

// One of the paper's quantitative findings, as the report's claims table holds it: where the
// paper says it, what it says, and what this code's tolerance is and why.
struct PaperClaim {
    const char* id;        // report.json's key
    const char* section;   // of the paper (Welker & McNamara)
    const char* finding;   // what the paper finds
    const char* paper;     // the paper's value, as it states it
    const char* tolerance; // what counts as the same here, and why
};
// The table of the paper's findings the report checks: the one place the paper's values are
// written (report.cpp).
const std::vector<PaperClaim>& paperClaims();

} // namespace gs
