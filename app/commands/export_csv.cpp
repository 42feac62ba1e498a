#include "export_csv.h"

#include "commands.h"
#include "engine/observables.h"
#include "runfile/run_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>

namespace gs {

namespace {

// Column order of the tables grainscope writes under /events (others: name order).
const std::vector<std::string>& preferredOrder(const std::string& table) {
    static const std::vector<std::string> precursors = {
        "t_start",       "t_min",     "t_end",       "f_over_f0",     "sliding_before", "sliding_min", "sliding_max_before",
        "drop_fraction", "ekin_peak", "t_ekin_peak", "stiffness_min", "ttest_max",      "complete"};
    static const std::vector<std::string> none;
    return table == "series" ? sampleNames() : table == "precursors" ? precursors : none;
}

std::vector<std::string> ordered(std::vector<std::string> names, const std::vector<std::string>& first) {
    std::vector<std::string> out;
    for (const std::string& n : first)
        if (std::find(names.begin(), names.end(), n) != names.end()) out.push_back(n);
    for (const std::string& n : names) // children() lists them in name order
        if (std::find(first.begin(), first.end(), n) == first.end()) out.push_back(n);
    return out;
}

bool isDataset(hid_t group, const std::string& name) {
    H5O_info_t info;
    if (H5Oget_info_by_name(group, name.c_str(), &info, H5P_DEFAULT) < 0)
        throw h5::H5Error(fmt::format("{} cannot be read ({})", name, h5::errorCause()));
    return info.type == H5O_TYPE_DATASET;
}

// A one-dimensional float or integer dataset, as doubles. `where` names it for messages.
std::vector<double> readColumn(hid_t group, const std::string& name, const std::string& where) {
    h5::Handle set(H5Dopen2(group, name.c_str(), H5P_DEFAULT));
    if (!set.valid()) throw h5::H5Error(fmt::format("{} cannot be opened ({})", where, h5::errorCause()));
    h5::Handle type(H5Dget_type(set)), space(H5Dget_space(set));
    if (!type.valid() || !space.valid())
        throw h5::H5Error(fmt::format("{} cannot be read ({})", where, h5::errorCause()));
    const H5T_class_t cls = H5Tget_class(type);
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
        throw h5::H5Error(fmt::format("{} is not numeric", where));
    if (H5Sget_simple_extent_ndims(space) != 1)
        throw h5::H5Error(fmt::format("{} is not one-dimensional", where));
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n < 0) throw h5::H5Error(fmt::format("{} has an unreadable size", where));
    std::vector<double> out(static_cast<std::size_t>(n));
    if (n > 0 && H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
        throw h5::H5Error(fmt::format("{} cannot be read ({})", where, h5::errorCause()));
    return out;
}

std::string number(double v) {
    if (std::isnan(v)) return "NaN";
    return fmt::format("{:.17g}", v);
}

// One CSV file; false (with errno set) when it could not be written completely.
bool writeCsv(const std::string& path, const Table& t) {
    std::FILE* out = std::fopen(path.c_str(), "w");
    if (!out) return false;
    std::string line;
    for (std::size_t c = 0; c < t.names.size(); ++c) line += (c ? "," : "") + t.names[c];
    line += '\n';
    bool ok = std::fputs(line.c_str(), out) >= 0;
    for (std::size_t r = 0; ok && r < t.rows(); ++r) {
        line.clear();
        for (std::size_t c = 0; c < t.columns.size(); ++c) {
            if (c) line += ',';
            line += number(t.columns[c][r]);
        }
        line += '\n';
        ok = std::fputs(line.c_str(), out) >= 0;
    }
    const int saved = errno;
    ok = (std::fclose(out) == 0) && ok;
    if (!ok && errno == 0) errno = saved;
    return ok;
}

} // namespace

const std::vector<double>* Table::find(const std::string& name) const {
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == name) return &columns[k];
    return nullptr;
}

Table readSeries(hid_t file, const std::string& path) {
    h5::Handle g = h5::openGroup(file, "series");
    Table t;
    std::vector<std::string> names;
    for (const std::string& n : h5::children(g))
        if (isDataset(g, n)) names.push_back(n);
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    for (const std::string& n : ordered(names, preferredOrder("series"))) {
        t.names.push_back(n);
        t.columns.push_back(readColumn(g, n, fmt::format("{}: /series/{}", path, n)));
        rows = std::min(rows, t.columns.back().size());
    }
    for (auto& c : t.columns) c.resize(rows);
    return t;
}

std::optional<Table> readEventTable(hid_t file, const std::string& name, const std::string& path) {
    const std::string full = "events/" + name;
    if (!h5::exists(file, full)) return std::nullopt;
    H5O_info_t info;
    if (H5Oget_info_by_name(file, full.c_str(), &info, H5P_DEFAULT) < 0 || info.type != H5O_TYPE_GROUP)
        return std::nullopt;
    h5::Handle g = h5::openGroup(file, full);
    std::vector<std::string> names;
    for (const std::string& n : h5::children(g))
        if (isDataset(g, n)) names.push_back(n);
    if (names.empty()) return std::nullopt;
    Table t;
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    for (const std::string& n : ordered(names, preferredOrder(name))) {
        t.names.push_back(n);
        t.columns.push_back(readColumn(g, n, fmt::format("{}: /{}/{}", path, full, n)));
        rows = std::min(rows, t.columns.back().size());
    }
    // Rows are appended column by column: a running grainscope may have flushed one column
    // a row ahead. More than that is not a table.
    for (std::size_t k = 0; k < t.columns.size(); ++k)
        if (t.columns[k].size() > rows + 1)
            throw h5::H5Error(fmt::format("{}: /{} is not a table: /{}/{} has {} rows, another of its columns {}",
                                          path, full, full, t.names[k], t.columns[k].size(), rows));
    for (auto& c : t.columns) c.resize(rows);
    return t;
}

int exportCsv(const std::string& file, const std::string& dir) {
    h5::silenceErrors();
    Table series;
    std::vector<std::pair<std::string, Table>> events;
    try {
        h5::Handle f = openRunFile(file);
        series = readSeries(f, file);
        if (h5::exists(f, "events"))
            for (const std::string& name : h5::children(h5::openGroup(f, "events")))
                if (auto t = readEventTable(f, name, file)) events.emplace_back(name, std::move(*t));
    } catch (const h5::H5Error& e) {
        std::cerr << "grainscope export: " << e.what() << "\n";
        return kExitUsage;
    }

    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) {
        std::cerr << fmt::format("grainscope export: cannot create the directory {} ({})\n", dir,
                                 ec ? ec.message() : "a file of that name is in the way");
        return kExitUsage;
    }
    bool first = true;
    auto write = [&](const std::string& name, const Table& t) -> int {
        const std::string out = (fs::path(dir) / (name + ".csv")).string();
        errno = 0;
        if (!writeCsv(out, t)) {
            std::cerr << fmt::format("grainscope export: cannot write {} ({})\n", out,
                                     errno ? std::strerror(errno) : "write error");
            // Nothing written yet: the directory is unwritable (bad input); later, a full disk.
            return first ? kExitUsage : kExitNumerical;
        }
        first = false;
        std::cout << fmt::format("wrote {} ({} rows, {} columns)\n", out, t.rows(), t.names.size());
        return kExitOk;
    };
    if (const int rc = write("series", series); rc != kExitOk) return rc;
    for (const auto& [name, t] : events)
        if (const int rc = write(name, t); rc != kExitOk) return rc;
    return kExitOk;
}

} // namespace gs
