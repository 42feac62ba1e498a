// Initial states: a random dilute packing in the biaxial box, or the explicit disks
// of a free scene.
#pragma once

#include "params.h"
#include "state.h"

#include <stdexcept>

namespace gs {

// Raised when a scene cannot be set up (e.g. the disks do not fit in the box).
class SetupError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Radii the paper uses for n disks of the same total mass and size:
// r_max = 3.5e-3 sqrt(16384/n), r_min = 0.7 r_max (applied where the scene gives none).
void deriveRadii(PackingParams& p);

State makeInitialState(const Model& p);

// Deterministic uniform numbers in [0, 1) from a 64-bit Mersenne twister
// (std::uniform_real_distribution is implementation-defined).
class Random {
public:
    explicit Random(unsigned long long seed);
    double uniform();
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
    std::uint64_t next();

private:
    std::uint64_t s_[4];
};

} // namespace gs
