// The lowest eigenmodes of the stiffness matrix (paper appendix A): at a precursor the
// symmetric part of K has a negative eigenvalue whose eigenvector says which velocities grow.
// Uses Spectra (header-only) in shift-invert mode, so it lives in app/, not in the engine.
#pragma once

#include "engine/simulation.h"

#include <Eigen/SparseCore>

#include <vector>

namespace gs {

struct Modes {
    std::vector<double> eigenvalues;   // the k lowest (algebraic) eigenvalues of (K + K^T)/2, ascending
    std::vector<double> lowest_vector; // unit eigenvector of eigenvalues[0], in K's layout
    int zero_modes = 0;                // degrees of freedom with an empty row of K: exact zeros
    std::vector<double> nonzero;       // the k lowest eigenvalues of the rest (ascending)
    double shift = 0;                  // the shift sigma used (below the whole spectrum)
    int factorizations = 0;            // Cholesky factorizations tried to find the shift
    int iterations = 0;                // restarts of the Lanczos iteration
};

// The k lowest eigenvalues of the symmetric part of the square matrix K (k is reduced to
// K.rows() - 1 when larger; K.rows() < 2 gives the diagonal). Shift-invert Lanczos around a
// shift sigma below the spectrum: sigma is lowered until (K_sym - sigma I) has a Cholesky
// factorization, which proves it below every eigenvalue, so the eigenvalues nearest sigma
// are the lowest. Throws std::runtime_error when Spectra does not converge.
Modes lowestModes(const Eigen::SparseMatrix<double>& K, int k);

// lowestModes(assembleStiffness(sim), k): the layout of engine/stiffness.h (vx, vy, R omega
// per storage slot, then the right and top walls).
Modes stiffnessModes(const Simulation& sim, int k);

} // namespace gs
