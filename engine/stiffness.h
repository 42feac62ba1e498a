// The stiffness matrix K of the contact network (paper appendix A): the exact linearisation
// of this project's elastic contact forces (engine/contact_law.h, dashpots left out) with
// respect to the positions and rotations of the disks and the positions of the two movable
// walls. Under a quasi-static motion with generalised velocity v, -K v is the rate of change
// of the contact forces; k = v.K.v / v.v is the paper's scalar stiffness. Read-only.
//
// Generalised vector layout (size 3N, or 3N + 2 with walls), N the number of disks, in
// storage-slot order (slot k is not the stable id: see Particles::id):
//   [3k] = vx_k, [3k + 1] = vy_k, [3k + 2] = R * omega_k     (R = stiffnessRotationScale(),
//                                                             the mean radius: paper's R omega)
//   [3N] = v_right, [3N + 1] = v_top                          (walls present only)
// The matching generalised forces are (fx_k, fy_k, torque_k / R) and the forces of the disks
// on the right and top walls along +x and +y, so K is symmetric wherever the force law is
// conservative. Definitions and the derivation: docs/analyses.md.
//
// Sliding contacts (status S): the capped force Ft = s mu Fn (s the sign of the stored ft)
// is linearised as written, dFt/dq = s mu dFn/dq: no tangential spring, a coupling of the
// tangential force to the normal motion that makes K non-symmetric. v.K.v sees only its
// symmetric part. Open pairs contribute nothing; without friction (drive().mu = 0, the
// preparation) no contact has a tangential term. Walls are frictionless normal springs kn.
#pragma once

#include "simulation.h"

#include <Eigen/SparseCore>

#include <vector>

namespace gs {

// R, the scale of the rotational components: the mean disk radius (1 without disks).
double stiffnessRotationScale(const Simulation& sim);

// Size of the generalised vectors: 3N, plus 2 when the scene has walls.
std::size_t stiffnessDofs(const Simulation& sim);

// The current generalised velocity (vx, vy, R omega per slot, then v_right, v_top).
std::vector<double> generalisedVelocity(const Simulation& sim);

// Matrix-free K u; u.size() must be stiffnessDofs(sim) (std::invalid_argument otherwise).
std::vector<double> stiffnessProduct(const Simulation& sim, const std::vector<double>& u);

// k = v.K.v / v.v for the current velocities; NaN when v = 0.
double stiffnessQuotient(const Simulation& sim);

// The same K, assembled (stiffnessDofs x stiffnessDofs, column-major).
Eigen::SparseMatrix<double> assembleStiffness(const Simulation& sim);

} // namespace gs
