// Basic scalar and index types of the engine.
//
// Every floating-point array of the state uses `Real`; the performance work
// (threads, SIMD, single precision) changes this alias or turns the containers
// into templates without touching the algorithms.
#pragma once

#include <cstdint>

namespace gs {

using Real = double;        // positions, velocities, forces (paper units: rho = L = p = 1)
using Index = std::int32_t; // storage slot of a particle or a contact
using Id = std::int32_t;    // stable identity of a particle (survives reordering)

constexpr Real kPi = 3.14159265358979323846;

} // namespace gs
