#include "output_rule.h"

#include <fmt/format.h>

#include <filesystem>

namespace gs {

namespace fs = std::filesystem;

void checkOutputFile(const std::string& path, bool force, const std::string& option) {
    if (path.empty()) throw OutputRefused(fmt::format("{}: give the name of the file to write", option));
    std::error_code ec;
    if (fs::is_directory(path, ec))
        throw OutputRefused(fmt::format("{} {}: that is a directory; give a file name, e.g. {}/NAME", option, path,
                                        fs::path(path).lexically_normal().string()));
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty()) {
        if (!fs::exists(parent, ec))
            throw OutputRefused(fmt::format("{} {}: the directory {} does not exist", option, path, parent.string()));
        if (!fs::is_directory(parent, ec))
            throw OutputRefused(fmt::format("{} {}: {} is a file, not a directory", option, path, parent.string()));
    }
    if (fs::exists(path, ec) && !force)
        throw OutputRefused(fmt::format("{} {}: the file exists; pass --force to overwrite it, or choose another name",
                                        option, path));
}

void checkOutputFiles(const std::string& dir, const std::vector<std::string>& names, bool force,
                      const std::string& option) {
    if (dir.empty()) throw OutputRefused(fmt::format("{}: give the directory to write into", option));
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw OutputRefused(fmt::format("{} {}: that is a file; give a directory (it is created if absent)", option, dir));
    if (force || !fs::is_directory(dir, ec)) return;
    std::vector<std::string> taken;
    for (const std::string& n : names)
        if (fs::exists(fs::path(dir) / n, ec)) taken.push_back(n);
    if (taken.empty()) return;
    std::string list;
    for (std::size_t k = 0; k < taken.size() && k < 3; ++k) list += (k ? ", " : "") + taken[k];
    if (taken.size() > 3) list += fmt::format(" and {} more", taken.size() - 3);
    throw OutputRefused(fmt::format("{} {}: it would overwrite {} there; pass --force to overwrite, or choose another "
                                    "directory",
                                    option, dir, list));
}

} // namespace gs
