// `grainscope export FILE.h5 --csv DIR`: the time series and the event tables of a run file
// as CSV, and the column tables that `plot` reads too.
#pragma once

#include "runfile/h5.h"

#include <optional>
#include <string>
#include <vector>

namespace gs {

// Equal-length numeric columns, in a fixed order.
struct Table {
    std::vector<std::string> names;
    std::vector<std::vector<double>> columns; // columns[k] holds names[k]
    std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
    const std::vector<double>* find(const std::string& name) const; // nullptr when absent
};

// /series: the recorder's columns in their documented order, then any others in name order.
// Cut to the rows every column has (a running grainscope may have flushed one column a row
// ahead). Throws h5::H5Error naming the file and the column.
Table readSeries(hid_t file, const std::string& path);

// A table under /events (a group of equal-length one-dimensional numeric datasets, such as
// /events/precursors); nullopt when /events/<name> does not exist or holds no dataset
// (an event with attributes only, such as /events/failure). Throws when the group holds
// datasets that do not form a table.
std::optional<Table> readEventTable(hid_t file, const std::string& name, const std::string& path);

// Writes DIR/series.csv and DIR/<name>.csv for every table under /events; creates DIR.
// Returns an exit code of commands.h (2: bad input file or unwritable DIR, 1: a write error
// part way) and prints the error to stderr.
int exportCsv(const std::string& file, const std::string& dir);

} // namespace gs
