// The version and the commit that built this grainscope, as recorded in every run file
// (attributes grainscope_version, git_commit) and printed by the reports.
#pragma once

namespace gs {

// The commit of the source tree at build time (12 hex digits), "-dirty" when tracked files
// differed from it, "unknown" outside a git checkout (build/generated/git_commit.cpp).
const char* gitCommit();

// The release version (the project's VERSION in CMakeLists.txt), e.g. "0.1.0".
const char* grainscopeVersion();

} // namespace gs
