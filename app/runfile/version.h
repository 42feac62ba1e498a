// The version and the commit that built this grainscope, as recorded in every run file
// (attributes grainscope_version, git_commit) and printed by the reports.
#pragma once

#include <string>

namespace gs {

// The commit of the source tree at build time (12 hex digits), "-dirty" when tracked files
// differed from it, "unknown" outside a git checkout (build/generated/git_commit.cpp).
const char* gitCommit();

// The release version (the project's VERSION in CMakeLists.txt), e.g. "0.1.0".
const char* grainscopeVersion();

// Now, in UTC, as the run files record it: "2026-12-25T10:05:21Z".
std::string utcNow();

} // namespace gs
