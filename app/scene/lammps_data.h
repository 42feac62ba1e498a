// LAMMPS data files (as `write_data` writes them with atom_style sphere, 2D): the box and
// the disks of a periodic scene's packing ([packing] format = "lammps").
//
// What is read:
//   header     "N atoms", "xlo xhi", "ylo yhi" (required); "zlo zhi", "N atom types" and zero
//              counts of bonds, angles, ... are accepted and ignored; "xy xz yz" (a triclinic
//              box) is refused
//   Atoms      "id type diameter density x y z [ix iy iz]" (the section's "# style" comment,
//              when present, must be "sphere"); z must be 0; image flags are ignored
//   Velocities "id vx vy vz wx wy wz" (optional; absent = at rest): vx, vy and wz are kept
//   others     (Masses, Pair Coeffs, ...) are skipped
// Disks come out sorted by atom id, so that the order, and with it the run, does not depend
// on how the file happens to list them. Positions outside [xlo, xhi) x [ylo, yhi) are wrapped in.
//
// Mass: the file stores a 3D-equivalent density (m = density 4/3 pi r^3, what LAMMPS makes of
// `set density` even with `dimension 2`); grainscope's disks have m = rho pi r^2, so the
// 2D density is m / (pi r^2) = density * 4/3 * r, which must be the same for every disk (to
// 1e-9 relative).
#pragma once

#include "engine/params.h"

#include <cstdint>
#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

namespace gs {

// A malformed or unsupported file: the message is "FILE:LINE: what was found, what was expected".
class LammpsDataError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct LammpsData {
    Real x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1; // the box
    ParticleSpec particles;                      // sorted by id; density = the 2D density
    std::vector<std::int64_t> ids;               // the atom ids, ascending
    bool has_velocities = false;

    Real lx() const { return x_hi - x_lo; }
    Real ly() const { return y_hi - y_lo; }
};

// The relative tolerance on the uniformity of the 2D density.
inline constexpr Real kLammpsDensityTolerance = 1e-9;

LammpsData readLammpsData(const std::string& path);
// `origin` names the text in messages.
LammpsData parseLammpsData(std::istream& in, const std::string& origin);

} // namespace gs
