// /checkpoint: the complete state, enough to continue bit-identically.
#pragma once

#include "h5.h"
#include "state.h"

namespace gs {

void writeCheckpoint(hid_t file, const State& s);
State readCheckpoint(hid_t file); // throws h5::H5Error when there is none

} // namespace gs
