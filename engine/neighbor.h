// Neighbour search: a cell grid builds a Verlet list of pairs closer than
// r_i + r_j + skin; it is rebuilt only when some disk has moved more than half the
// skin since the last build, so a step costs O(N). At each rebuild the disks are
// reordered along the grid (cache locality) and the contact history follows the
// disks through that permutation (pairs are matched by the disks' old slots).
#pragma once

#include "state.h"

#include <utility>
#include <vector>

namespace gs {

class WorkerPool;

// Rebuilds pairs for range r_i + r_j + skin. When reorder is true the particles are
// permuted into cell order first. History (spring, status) of touching pairs survives.
// With a periodic box the disks are first wrapped into it and pairs are found across its
// sides (minimum image); the box must be at least three cells of 2 r_max + skin wide.
// With a pool, the search and the history's re-attachment run on its threads; the list is
// the same for every thread count.
void rebuildPairs(Particles& p, PairList& pairs, Real skin, bool reorder, const Box* box = nullptr,
                  WorkerPool* pool = nullptr);

// Moves the disks to new slots (new slot k takes old slot perm[k]) and renumbers the
// pair list to match, history included.
void permuteParticles(Particles& p, PairList& pairs, const std::vector<Index>& perm);

// All pairs (as id pairs, smaller id first, sorted) closer than r_i + r_j + skin, by brute force.
std::vector<std::pair<Id, Id>> bruteForcePairs(const Particles& p, Real skin);

// The pairs of the list as id pairs, smaller id first, sorted.
std::vector<std::pair<Id, Id>> listedPairs(const Particles& p, const PairList& pairs);

} // namespace gs
