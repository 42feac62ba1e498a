#include "modes.h"

#include "engine/stiffness.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Spectra/SymEigsShiftSolver.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>

namespace gs {

namespace {

using SpMat = Eigen::SparseMatrix<double>;

// y = (A - sigma I)^{-1} x by a sparse Cholesky factorization (AMD ordering). The
// factorization succeeds only when A - sigma I is positive definite.
class CholeskyShiftSolve {
public:
    using Scalar = double;

    explicit CholeskyShiftSolve(const SpMat& a) : a_(a), eye_(a.rows(), a.cols()) {
        eye_.setIdentity();
        llt_.analyzePattern(a_);
    }

    bool factor(double sigma) {
        llt_.factorize(a_ - sigma * eye_);
        factored_ = llt_.info() == Eigen::Success;
        sigma_ = sigma;
        return factored_;
    }

    Eigen::Index rows() const { return a_.rows(); }
    Eigen::Index cols() const { return a_.cols(); }

    void set_shift(double sigma) {
        if ((!factored_ || sigma != sigma_) && !factor(sigma))
            throw std::runtime_error("lowestModes: K_sym - sigma I is not positive definite");
    }

    void perform_op(const double* x, double* y) const {
        Eigen::Map<const Eigen::VectorXd> in(x, a_.rows());
        Eigen::Map<Eigen::VectorXd> out(y, a_.rows());
        out = llt_.solve(in);
    }

private:
    const SpMat& a_;
    SpMat eye_;
    Eigen::SimplicialLLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> llt_;
    bool factored_ = false;
    double sigma_ = 0;
};

} // namespace

Modes lowestModes(const SpMat& K, int k) {
    if (K.rows() != K.cols()) throw std::invalid_argument("lowestModes: the matrix is not square");
    const Eigen::Index n = K.rows();
    Modes m;
    if (n == 0 || k <= 0) return m;
    SpMat sym = SpMat(K.transpose());
    sym = 0.5 * (sym + K);
    sym.prune(0.0);

    // Degrees of freedom with an empty row (disks without contacts, rotations without
    // friction) are exact zero modes; Lanczos cannot resolve such degenerate eigenvalues, so
    // they are taken out and put back as zeros.
    std::vector<int> keep, empty;
    {
        std::vector<char> used(static_cast<std::size_t>(n), 0);
        for (int c = 0; c < sym.outerSize(); ++c)
            for (SpMat::InnerIterator it(sym, c); it; ++it) used[static_cast<std::size_t>(it.row())] = 1;
        for (int r = 0; r < n; ++r) (used[r] ? keep : empty).push_back(r);
    }
    const int nk = static_cast<int>(keep.size());
    std::vector<double> values;
    Eigen::VectorXd vector0;
    if (nk > 0) {
        std::vector<int> pos(static_cast<std::size_t>(n), -1);
        for (int q = 0; q < nk; ++q) pos[keep[q]] = q;
        std::vector<Eigen::Triplet<double, int>> t;
        t.reserve(static_cast<std::size_t>(sym.nonZeros()));
        for (int c = 0; c < sym.outerSize(); ++c)
            for (SpMat::InnerIterator it(sym, c); it; ++it) t.emplace_back(pos[it.row()], pos[c], it.value());
        SpMat a(nk, nk);
        a.setFromTriplets(t.begin(), t.end());
        const int want = std::min(k, nk);
        if (nk < 3 || want >= nk) {
            // Too small for Lanczos (it needs nev < ncv <= n): dense.
            Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es{Eigen::MatrixXd(a)};
            for (int q = 0; q < want; ++q) values.push_back(es.eigenvalues()[q]);
            vector0 = es.eigenvectors().col(0);
        } else {
            // A shift below the spectrum: lowered from -1e-6 of the largest diagonal entry
            // by factors of 10 until the Cholesky factorization exists (Gershgorin bounds it).
            double scale = 0, gershgorin = 0;
            for (int c = 0; c < a.outerSize(); ++c) {
                double row = 0;
                for (SpMat::InnerIterator it(a, c); it; ++it) {
                    row += std::abs(it.value());
                    if (it.row() == c) scale = std::max(scale, std::abs(it.value()));
                }
                gershgorin = std::max(gershgorin, row);
            }
            if (!(scale > 0)) scale = gershgorin > 0 ? gershgorin : 1;
            CholeskyShiftSolve op(a);
            double sigma = -1e-6 * scale;
            ++m.factorizations;
            while (!op.factor(sigma)) {
                if (sigma < -4 * gershgorin - scale)
                    throw std::runtime_error("lowestModes: no shift below the spectrum was found");
                sigma *= 10;
                ++m.factorizations;
            }
            m.shift = sigma;
            const int ncv = std::min(nk, std::max(2 * want + 1, want + 20));
            Spectra::SymEigsShiftSolver<CholeskyShiftSolve> eigs(op, want, ncv, sigma);
            eigs.init();
            eigs.compute(Spectra::SortRule::LargestMagn, 10000, 1e-12, Spectra::SortRule::SmallestAlge);
            if (eigs.info() != Spectra::CompInfo::Successful)
                throw std::runtime_error("lowestModes: the Lanczos iteration did not converge (" +
                                         std::to_string(want) + " eigenvalues of " + std::to_string(nk) + ")");
            m.iterations = static_cast<int>(eigs.num_iterations());
            const Eigen::VectorXd ev = eigs.eigenvalues();
            for (int q = 0; q < want; ++q) values.push_back(ev[q]);
            vector0 = eigs.eigenvectors().col(0);
        }
    }

    // Merge with the exact zeros of the empty rows.
    std::vector<double> zeros(empty.size(), 0.0), all;
    std::merge(values.begin(), values.end(), zeros.begin(), zeros.end(), std::back_inserter(all));
    all.resize(std::min<std::size_t>(all.size(), static_cast<std::size_t>(k)));
    m.eigenvalues = all;
    m.zero_modes = static_cast<int>(empty.size());
    m.nonzero = values;
    m.lowest_vector.assign(static_cast<std::size_t>(n), 0.0);
    if (!values.empty() && (empty.empty() || values[0] < 0)) {
        for (int q = 0; q < nk; ++q) m.lowest_vector[keep[q]] = vector0[q];
    } else {
        m.lowest_vector[empty.front()] = 1;
    }
    return m;
}

Modes stiffnessModes(const Simulation& sim, int k) { return lowestModes(assembleStiffness(sim), k); }

} // namespace gs
