#include "export_csv.h"

#include "commands.h"
#include "engine/observables.h"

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

int exportCsv(const std::string& file, const std::string& dir) {
    h5::silenceErrors();
    Table series;
    std::vector<std::pair<std::string, Table>> events;
    try {
        const RunFileReader f(file);
        series = f.seriesTable();
        for (const std::string& name : f.eventNames())
            if (auto t = f.eventTable(name)) events.emplace_back(name, std::move(*t));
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
