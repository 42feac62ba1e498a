// Bit-for-bit comparison of two run files, for the crash-consistency tests: every dataset
// and attribute of /scene, /series, /snapshots, /events and of the newest checkpoint, and
// the root attributes, except what differs by nature (creation time, wall time, the events'
// wall times, and the checkpoint's sequence number and wall time).
#pragma once

#include <string>
#include <vector>

namespace gs::test {

// One line per difference; empty when the files are equal.
std::vector<std::string> runFileDifferences(const std::string& a, const std::string& b);

} // namespace gs::test
