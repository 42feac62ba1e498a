// The force pass of the step and its second stage (Simulation::computeForces): what the
// kernels derive from the list once per list, the pass over the pairs (by thread range, or in
// runs of chunks taken in turn), the per-disk work left to the second stage, and the wall
// totals. The kernels themselves are engine/kernels.h (compiled in pair_pass.cpp).
#include "simulation.h"

#include "kernels.h"
#include "parallel.h"
#include "simulation_ranges.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <type_traits>

namespace gs {

// The force pass finishes chunks itself only from this many disks; below, for every thread
// count, the per-disk work is a second stage after all pairs.
constexpr Index kFinishInPassFrom = 65536;

// What the kernels derive from the list and the slots (PairScratch), once per list.
void Simulation::refreshScratch() {
    const auto& c = state_.pairs;
    if (scratch_.version == c.version && scratch_.size == c.size() &&
        scratch_.inv_mass.size() == static_cast<std::size_t>(state_.particles.size()))
        return;
    kernel::buildRows(c, state_.particles, scratch_);
    pair_forces_.resize(c.size());
    const Index n = state_.particles.size();
    const Index chunks = (n + kernel::kSumChunk - 1) / kernel::kSumChunk;
    // The pieces in which each thread's range (whole chunks) sums the reset energy.
    reset_bounds_.resize(static_cast<std::size_t>(threads_));
    for (int t = 0; t < threads_; ++t) {
        std::int64_t b, e;
        splitRange(chunks, threads_, t, b, e);
        const Index a0 = std::min<Index>(static_cast<Index>(b) * kernel::kSumChunk, n);
        const Index a1 = std::min<Index>(static_cast<Index>(e) * kernel::kSumChunk, n);
        kernel::resetPieces(scratch_.row.data(), a0, a1, reset_bounds_[static_cast<std::size_t>(t)]);
    }
    // The chunks holding a disk that a pair of another thread's range reads (as its j): the
    // force pass leaves them to the second stage.
    deferred_.assign(static_cast<std::size_t>(chunks), 0);
    deferred_any_ = deferred_all_ = false;
    if (n < kFinishInPassFrom) {
        // Small enough for the shares to stay in the cache between the stages: every chunk in
        // the second stage, which keeps the threads' loads even and lets the contact law run
        // as one loop (at 16384 disks faster on one thread and on two; at 262144 and more the
        // pass's finishing is 5 to 15 % faster).
        std::fill(deferred_.begin(), deferred_.end(), 1);
        deferred_any_ = deferred_all_ = chunks > 0;
    } else if (threads_ > 1) {
        std::vector<int> owner(static_cast<std::size_t>(chunks));
        for (int t = 0; t < threads_; ++t) {
            std::int64_t b, e;
            splitRange(chunks, threads_, t, b, e);
            for (std::int64_t ch = b; ch < e; ++ch) owner[static_cast<std::size_t>(ch)] = t;
        }
        for (Index k = 0; k < c.size(); ++k) {
            const auto ci = static_cast<std::size_t>(c.i[k] / kernel::kSumChunk);
            const auto cj = static_cast<std::size_t>(c.j[k] / kernel::kSumChunk);
            if (owner[ci] != owner[cj]) deferred_[cj] = 1;
        }
        deferred_any_ = std::find(deferred_.begin(), deferred_.end(), 1) != deferred_.end();
    }
}

// forces: pair contacts, wall contacts, preparation damping, and (kick) the disks' second
// half kick. Reads x, v; writes f, v, pairs. One stage does the pairs and, chunk by chunk as
// their pairs are done, the per-disk work; a second finishes the chunks whose disks pairs of
// other threads' ranges read (none with one thread).
void Simulation::computeForces(Real spring_dt, bool kick) {
    refreshScratch();
    prepareModes();
    if (usesRecords() && !records_fresh_) { // the disks moved since predict, or no predict came first
        reserveRecords();
        auto& p = state_.particles;
        forEachRange(p.size(), [&](int, Index a0, Index a1) { kernel::packRecords(p, a0, a1, records_); });
    }
    records_fresh_ = false; // the kick below changes the velocities
    const kernel::ChunkFinish finish = prepareFinish(kick); // before any kick: global damping reads v
    kernel::PairStats total;
    const auto t0 = Clock::now();
    if (params_.integrator.precision == Precision::Float)
        forcePass<float>(spring_dt, finish, total);
    else
        forcePass<double>(spring_dt, finish, total);
    profile_.pairs += secondsSince(t0);
    for (int t = 0; t < kTransitionCount; ++t) {
        state_.transitions[t] += total.count[t];
        state_.transitions_sample[t] += total.count[t];
    }
    last_sliding_ = total.sliding;
    max_overlap_excess_ = 0;
    if (total.over > 0) findWorstPair(); // sets max_overlap_excess_ > 0
    finishDeferred(finish, total.sliding > 0);
    ahead_ready_ = accumulate_in_.moves != nullptr; // the per-disk pass did the next kick and drift
    // The reset energy: each thread range's pieces (summed in the pass, or by the second stage
    // when the threads took the pass's chunks in turn), added in range order.
    Real reset = 0;
    for (int t = 0; t < threads_; ++t) reset += pair_stats_[t].reset_energy;
    state_.reset_energy += reset;
}

// The per-disk pass does the next step's half kick and drift (AccumulateInput::ahead), and
// packs the next force pass's records with them, when the pass uses records and nothing
// between its kick and the next predict changes the disks: velocity Verlet, not in a FIRE
// phase (relax mixes the velocities), not in a deforming periodic box (deform moves them).
bool Simulation::aheadPossible() const {
    if (!usesRecords() || params_.integrator.scheme != Scheme::Verlet) return false;
    if (state_.protocol.phase == Phase::Fire) return false;
    return !(state_.box.periodic && params_.periodic.erate_y != 0);
}

// The records of the disks (kernel::packRecords) serve the double pass on AVX-512 builds, with
// friction and more than one thread: there the gathers of twelve values a pair were most of
// the contact law's loop, and the paper's loading steps 5-10 % faster. The frictionless law is
// short enough that packing cost more than it saved (the paper's preparation at two threads:
// 6.0 against 6.4 ns a particle-step), and on one thread the packing and the next drift in the
// per-disk pass cost about what the pairs saved (biaxial_small: 1-3 % slower;
// docs/performance.md, "Records").
bool Simulation::usesRecords() const {
    return GS_RECORD_KERNEL && params_.integrator.precision == Precision::Double && drive_.mu > 0 && threads_ > 1;
}

// The force pass's items when the threads take them in turn: runs of this many chunks, item b
// the chunks [b kChunksPerItem, min((b + 1) kChunksPerItem, chunks)).
constexpr Index kChunksPerItem = 4;
constexpr Index itemCount(Index chunks) { return (chunks + kChunksPerItem - 1) / kChunksPerItem; }
constexpr Index itemEnd(Index b, Index chunks) { return std::min<Index>((b + 1) * kChunksPerItem, chunks); }

template <class T>
void Simulation::forcePass(Real spring_dt, kernel::ChunkFinish finish, kernel::PairStats& total) {
    auto& p = state_.particles;
    auto& c = state_.pairs;
    const ContactParams& cp = params_.contact;
    const Real mu = drive_.mu, max_ov = params_.checks.max_overlap;
    kernel::Geometry g;
    const bool periodic = state_.box.periodic;
    if (periodic) {
        g.lx = state_.box.lx;
        g.ly = state_.box.ly;
        g.inv_lx = 1 / g.lx;
        g.inv_ly = 1 / g.ly;
    }
    const Index chunks = (p.size() + kernel::kSumChunk - 1) / kernel::kSumChunk;
    // The chunks [c0, c1) of thread t: the pairs, and (deferred non-null) each chunk's per-disk
    // work as soon as its pairs are done; rb: the reset energy's pieces to sum (none: later).
    auto pass = [&](int t, Index c0, Index c1, const char* d, const std::vector<Index>& rb) {
        kernel::PairStats& st = pair_stats_[t];
        auto& touches = touches_[t];
        kernel::PairForces& out = pair_forces_;
        const kernel::PairScratch& ps = scratch_;
        const kernel::AccumulateInput& in = accumulate_in_;
        const Real* rec = usesRecords() ? records_ : nullptr;
        if (mu > 0) {
            if (periodic) kernel::forcePass<T, true, true>(p, c, ps, cp, mu, spring_dt, max_ov, g, rec, c0, c1, d, out, st, finish, in, touches, rb);
            else kernel::forcePass<T, true, false>(p, c, ps, cp, mu, spring_dt, max_ov, g, rec, c0, c1, d, out, st, finish, in, touches, rb);
        } else {
            if (periodic) kernel::forcePass<T, false, true>(p, c, ps, cp, mu, spring_dt, max_ov, g, rec, c0, c1, d, out, st, finish, in, touches, rb);
            else kernel::forcePass<T, false, false>(p, c, ps, cp, mu, spring_dt, max_ov, g, rec, c0, c1, d, out, st, finish, in, touches, rb);
        }
    };
    for (int t = 0; t < threads_; ++t) {
        pair_stats_[t] = {};
        touches_[t].clear();
    }
    if (itemised()) {
        // Every chunk's per-disk work is in the second stage: the pairs of runs of
        // kChunksPerItem chunks, each thread its own range's first, then what is left of the
        // others' (ItemQueue). Each pair's results are its own and the counts are integers, so
        // the bits do not depend on who did what; the reset energy is summed by thread range
        // in the second stage (finishDeferred).
        static const std::vector<Index> later;
        items_.reset(itemCount(chunks), threads_);
        pool_->run([&](int t) {
            for (std::int64_t b = items_.take(t); b >= 0; b = items_.take(t)) {
                const auto item = static_cast<Index>(b);
                pass(t, item * kChunksPerItem, itemEnd(item, chunks), nullptr, later);
            }
        });
    } else {
        const char* d = deferred_all_ ? nullptr : deferred_.data();
        forEachRange(chunks, [&](int t, Index c0, Index c1) { pass(t, c0, c1, d, reset_bounds_[static_cast<std::size_t>(t)]); });
    }
    for (int t = 0; t < threads_; ++t) {
        for (int q = 0; q < kTransitionCount; ++q) total.count[q] += pair_stats_[t].count[q];
        total.over += pair_stats_[t].over;
        total.sliding += pair_stats_[t].sliding;
    }
}

// The first pair with the largest overlap beyond checks.max_overlap (only on the way to a failure).
void Simulation::findWorstPair() {
    const auto& p = state_.particles;
    const auto& c = state_.pairs;
    Real worst = 0;
    worst_pair_ = 0;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const Index a = c.i[k], b = c.j[k];
        const Real rs = p.r[a] + p.r[b];
        const Real excess = c.fn[k] >= 0 ? rs - std::sqrt(std::pow(p.x[a] - p.x[b], 2) + std::pow(p.y[a] - p.y[b], 2)) -
                                               params_.checks.max_overlap * std::min(p.r[a], p.r[b])
                                         : 0;
        if (excess > worst) {
            worst = excess;
            worst_pair_ = k;
        }
    }
    max_overlap_excess_ = worst;
}

// What a frictionless phase leaves out (the kernels' Friction = false, Spin = false): when one
// begins (or the state was changed from outside: mutableState), the springs and the
// tangential forces are set to 0 once, as the frictionless law would set them every step
// (its kernel no longer writes them); and when no disk turns, the torques are set to 0 and
// spin_ turns the rotation off (predict, the per-disk pass): without friction nothing turns
// a disk that does not turn. Gear's scheme keeps the general path.
void Simulation::prepareModes() {
    if (drive_.mu > 0 || params_.integrator.scheme == Scheme::Gear) {
        spin_ = true;
        frictionless_ready_ = false;
        return;
    }
    if (frictionless_ready_) return;
    auto& c = state_.pairs;
    std::fill(c.spring.begin(), c.spring.end(), Real(0));
    std::fill(c.ft.begin(), c.ft.end(), Real(0));
    auto& p = state_.particles;
    spin_ = std::any_of(p.omega.begin(), p.omega.end(), [](Real w) { return w != 0; });
    if (!spin_) std::fill(p.torque.begin(), p.torque.end(), Real(0));
    frictionless_ready_ = true;
}

// The per-disk pass's input for this step (global damping: the momentum before any kick) and
// its compile-time variant: friction (torques), walls, damping kind, kick.
kernel::ChunkFinish Simulation::prepareFinish(bool kick) {
    auto& p = state_.particles;
    const Index n = p.size();
    kernel::AccumulateInput& in = accumulate_in_;
    in = {};
    in.walls = &state_.walls;
    in.contact = params_.contact;
    in.half_dt = Real(0.5) * dt_;
    in.inv_mass = scratch_.inv_mass.data();
    const bool ahead = kick && aheadPossible();
    if (ahead) {
        for (auto& v : ahead_) v.resize(static_cast<std::size_t>(n));
        ahead_moves_.assign(static_cast<std::size_t>(2 * ((n + kernel::kSumChunk - 1) / kernel::kSumChunk)), 0);
        in.dt = dt_;
        for (int k = 0; k < 6; ++k) in.ahead[k] = ahead_[static_cast<std::size_t>(k)].data();
        in.x_ref = state_.pairs.x_ref.data();
        in.y_ref = state_.pairs.y_ref.data();
        // Read by this pass's pairs and written by its per-disk work: a chunk's records only once
        // no pair still to come reads its disks (as for the kick's velocities).
        in.rec = usesRecords() ? records_ : nullptr;
        in.moves = ahead_moves_.data();
    }
    kernel::Damping damping = kernel::Damping::None;
    if (drive_.global_damping > 0) {
        damping = kernel::Damping::Global;
        // Momentum and mass in fixed chunks, added in chunk order.
        const std::int64_t chunks = (n + kReduceChunk - 1) / kReduceChunk;
        partial_.assign(static_cast<std::size_t>(3 * chunks), 0);
        forEachRange(chunks, [&](int, Index c0, Index c1) {
            for (Index q = c0; q < c1; ++q) {
                Real mx = 0, my = 0, mt = 0;
                const Index e = static_cast<Index>(std::min<std::int64_t>(n, (q + 1) * kReduceChunk));
                for (Index k = static_cast<Index>(q * kReduceChunk); k < e; ++k) {
                    mx += p.mass[k] * p.vx[k];
                    my += p.mass[k] * p.vy[k];
                    mt += p.mass[k];
                }
                partial_[3 * q] = mx;
                partial_[3 * q + 1] = my;
                partial_[3 * q + 2] = mt;
            }
        });
        Real mx = 0, my = 0, mt = 0;
        for (std::int64_t q = 0; q < chunks; ++q) {
            mx += partial_[3 * q];
            my += partial_[3 * q + 1];
            mt += partial_[3 * q + 2];
        }
        in.cx = drive_.global_damping * mx / mt;
        in.cy = drive_.global_damping * my / mt;
    } else if (drive_.particle_damping > 0) {
        damping = kernel::Damping::Particle;
        in.c = drive_.particle_damping;
    }
    const bool friction = drive_.mu > 0, walls = state_.walls.present;
    auto pick = [damping, ahead, spin = spin_](auto fr, auto wl, auto kk) -> kernel::ChunkFinish {
        constexpr bool F = decltype(fr)::value, K = decltype(kk)::value;
        auto damped = [damping](auto sp, auto ah) -> kernel::ChunkFinish {
            // W here, not beside F and K: GCC 12 calls an outer one set but not used.
            constexpr bool S = decltype(sp)::value, A = decltype(ah)::value, W = decltype(wl)::value;
            using D = kernel::Damping;
            switch (damping) {
            case D::Global: return &kernel::finishChunk<F, S, W, D::Global, K, A>;
            case D::Particle: return &kernel::finishChunk<F, S, W, D::Particle, K, A>;
            default: return &kernel::finishChunk<F, S, W, D::None, K, A>;
            }
        };
        auto variant = [damped, ahead](auto sp) -> kernel::ChunkFinish {
            if constexpr (K) // the next half kick and drift follow a kick only
                if (ahead) return damped(sp, std::true_type{});
            return damped(sp, std::false_type{});
        };
        if constexpr (!F) // without friction the disks turn only if they already do
            if (!spin) return variant(std::false_type{});
        return variant(std::true_type{});
    };
    using Y = std::true_type;
    using N = std::false_type;
    if (friction) {
        if (walls) return kick ? pick(Y{}, Y{}, Y{}) : pick(Y{}, Y{}, N{});
        return kick ? pick(Y{}, N{}, Y{}) : pick(Y{}, N{}, N{});
    }
    if (walls) return kick ? pick(N{}, Y{}, Y{}) : pick(N{}, Y{}, N{});
    return kick ? pick(N{}, N{}, Y{}) : pick(N{}, N{}, N{});
}

// The chunks the force pass left (their disks are read by pairs of other threads' ranges),
// then the wall totals.
void Simulation::finishDeferred(kernel::ChunkFinish finish, bool sliding) {
    auto& p = state_.particles;
    const Index chunks = (p.size() + kernel::kSumChunk - 1) / kernel::kSumChunk;
    auto& w = state_.walls;
    if (itemised()) {
        // Each thread sums the reset energy of its range's pieces (as the pass does when the
        // chunks are split by range: a range without sliding pairs sums to +0, as if skipped);
        // then the runs of chunks as in the pass (ItemQueue), each run's wall touches in
        // a list of its own, added below in run order (slot order).
        const Index items = itemCount(chunks);
        touches_item_.resize(static_cast<std::size_t>(items));
        for (auto& v : touches_item_) v.clear();
        items_.reset(items, threads_);
        pool_->run([&](int t) {
            if (sliding && drive_.mu > 0)
                pair_stats_[t].reset_energy += kernel::resetEnergy(reset_bounds_[static_cast<std::size_t>(t)], pair_forces_);
            for (std::int64_t b = items_.take(t); b >= 0; b = items_.take(t)) {
                const auto item = static_cast<Index>(b);
                for (Index ch = item * kChunksPerItem; ch < itemEnd(item, chunks); ++ch)
                    finish(p, scratch_, pair_forces_, accumulate_in_, ch, touches_item_[static_cast<std::size_t>(item)]);
            }
        });
        if (w.present) sumWallTouches(touches_item_);
        return;
    }
    if (deferred_any_) {
        forEachRange(chunks, [&](int t, Index c0, Index c1) {
            for (Index ch = c0; ch < c1; ++ch)
                if (deferred_[static_cast<std::size_t>(ch)]) finish(p, scratch_, pair_forces_, accumulate_in_, ch, touches_[t]);
        });
    }
    if (!w.present) return;
    // Wall totals over the touching disks in slot order (the others add exact zeros). When some
    // chunks were finished in the pass and others deferred, the deferred came last: put them
    // back in order first. With every chunk deferred each thread pushed its touches in slot
    // order already (its run of chunks, in order, in the stage above).
    auto bySlot = [](const kernel::WallTouch& u, const kernel::WallTouch& v) { return u.slot < v.slot; };
    if (deferred_any_ && !deferred_all_)
        for (auto& t : touches_) std::sort(t.begin(), t.end(), bySlot);
    else
        for ([[maybe_unused]] const auto& t : touches_) assert(std::is_sorted(t.begin(), t.end(), bySlot)); // sanitizer builds
    sumWallTouches(touches_);
}

// The wall totals: the touches of the lists in turn (each list in slot order, the lists in
// slot order: the disks away from the walls add exact zeros, left out).
void Simulation::sumWallTouches(const std::vector<std::vector<kernel::WallTouch>>& lists) {
    Real fl = 0, fr = 0, fb = 0, ft = 0;
    for (const auto& list : lists)
        for (const auto& q : list) {
            fl += q.left;
            fr += q.right;
            fb += q.bottom;
            ft += q.top;
        }
    auto& w = state_.walls;
    w.f_left = fl;
    w.f_right = fr;
    w.f_bottom = fb;
    w.f_top = ft;
}

} // namespace gs
