// `grainscope modes`: the lowest eigenmodes of the stiffness matrix at a snapshot.
#pragma once

#include <string>

namespace gs {

struct ModesOptions {
    std::string file;
    long long step = -1; // snapshot step (required)
    int k = 6;           // how many of the lowest eigenvalues
    bool write = true;   // store the lowest eigenvector under the snapshot
    bool json = false;
};
int modesCommand(const ModesOptions& o);

} // namespace gs
