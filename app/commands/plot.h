// `grainscope plot FILE.h5 --figure NAME -o OUT`: the paper's figures from a run file, and the
// statistics of its precursor events (of several files' events pooled: FILE.h5 MORE.h5 ...),
// drawn by gnuplot (Debian's gnuplot-nox) run as a child process.
#pragma once

#include <string>
#include <vector>

namespace gs {

struct PlotOptions {
    std::string file;   // run file
    std::vector<std::string> pooled; // further run files: the event figures (event-sizes, waiting-times,
                                     // event-rate) pool their events with file's; refused for the others
    std::string figure; // one of plotFigureNames()
    std::string output; // .png (pngcairo), .svg or .pdf (pdfcairo, width/height at 100 dpi)
    std::string data;   // "" or a text file for the plotted columns (header line "# name name ...")
    int event = -1;     // --figure precursor: row of /events/precursors, from 0
    bool has_event = false; // --event given (a negative K is refused as such)
    bool force = false;     // overwrite output and data (output_rule.h)
    int width = 800, height = 600; // pixels
    // The x range of the figures against the load (f/f0) and of stress-strain (strain):
    // "" the loading up to failure and 5 % of its load range beyond (the whole loading when the
    // run did not fail), "all" the whole loading, "LO:HI" exactly that (f/f0; strain for
    // stress-strain). Refused for the other figures.
    std::string xrange;
    std::string title;     // "" the figure's own (what it shows; the event figures: none)
    bool no_title = false; // no title at all
    bool quiet = false;    // no "wrote ..." line (the report's figures)
};

// Returns an exit code of commands.h: 0 done, 2 bad input (unknown figure, a column the file
// does not have, --event out of range, no loading rows, several files for a figure of one,
// a file without precursor table for the event figures, unwritable output, no gnuplot),
// 1 gnuplot failed (its messages are shown). Errors go to stderr.
int plotCommand(const PlotOptions& o);

// The figures, in the paper's order, each with a line saying what it shows.
struct FigureInfo {
    const char* name;
    const char* what;
};
const std::vector<FigureInfo>& plotFigures();

// Runs gnuplot on `body` (commands after the terminal and output are set) into `output`
// (.png, .svg or .pdf by its extension, width x height pixels): the terminal of `plot`.
// Returns "" when the image was written, else what went wrong (gnuplot's messages).
std::string gnuplotDraw(const std::string& output, int width, int height, const std::string& body);
// A gnuplot single-quoted string.
std::string gnuplotQuote(const std::string& s);

} // namespace gs
