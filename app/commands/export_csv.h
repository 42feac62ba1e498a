// `grainscope export FILE.h5 --csv DIR`: the time series and the event tables of a run file
// as CSV (the tables read by runfile/run_reader.h, as `plot` reads them too).
#pragma once

#include "runfile/run_reader.h" // Table, the series and event tables

#include <optional>
#include <string>
#include <vector>

namespace gs {

// Writes DIR/series.csv and DIR/<name>.csv for every table under /events; creates DIR.
// Returns an exit code of commands.h (2: bad input file or unwritable DIR, 1: a write error
// part way) and prints the error to stderr.
int exportCsv(const std::string& file, const std::string& dir);

} // namespace gs
