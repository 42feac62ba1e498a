// The one overwrite rule of every command that writes files (run, render, movie, plot,
// export, the console's save): a name that is taken is refused unless --force is given, a
// directory is never replaced by a file, and the directory a file goes into must exist. The
// refusal names the option, the path and what to do, before anything is read or written.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace gs {

class OutputRefused : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// Throws OutputRefused when `path` may not be written as a file: it is a directory, its
// directory does not exist (or is a file), or it exists and !force. `option` is how the user
// gave it ("-o", "--lammps-dump").
void checkOutputFile(const std::string& path, bool force, const std::string& option = "-o");

// The same for files `names` written into the directory `dir` (created when absent): refused
// when dir is a file, or when any of the names exists there and !force (the message names the
// first few).
void checkOutputFiles(const std::string& dir, const std::vector<std::string>& names, bool force,
                      const std::string& option);

} // namespace gs
