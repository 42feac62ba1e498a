#include "checkpoint.h"

#include "fault.h"
#include "layout.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <iterator>
#include <limits>

namespace gs {

namespace {

using h5::getAttrDouble;
using h5::getAttrInt;
using h5::setAttr;
namespace ck = layout::checkpoint;

std::vector<std::int64_t> widen(const std::vector<Index>& v) { return {v.begin(), v.end()}; }

std::vector<Index> narrow(const std::vector<std::int64_t>& v) {
    std::vector<Index> out(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) // out of range: -1, which validate() rejects
        out[k] = v[k] < 0 || v[k] > std::numeric_limits<Index>::max() ? Index(-1) : static_cast<Index>(v[k]);
    return out;
}

// Each per-disk array with its name.
template <class P, class F>
void forEachParticleArray(P& p, F&& f) {
    f(ck::kX, p.x);
    f(ck::kY, p.y);
    f(ck::kVx, p.vx);
    f(ck::kVy, p.vy);
    f(ck::kTheta, p.theta);
    f(ck::kOmega, p.omega);
    f(ck::kFx, p.fx);
    f(ck::kFy, p.fy);
    f(ck::kTorque, p.torque);
    f(ck::kR, p.r);
    f(ck::kMass, p.mass);
    f(ck::kInertia, p.inertia);
}

template <class W, class F>
void forEachWallScalar(W& w, F&& f) {
    f(ck::wall::kXLeft, w.x_left);
    f(ck::wall::kXRight, w.x_right);
    f(ck::wall::kYBottom, w.y_bottom);
    f(ck::wall::kYTop, w.y_top);
    f(ck::wall::kVRight, w.v_right);
    f(ck::wall::kVTop, w.v_top);
    f(ck::wall::kFLeft, w.f_left);
    f(ck::wall::kFRight, w.f_right);
    f(ck::wall::kFBottom, w.f_bottom);
    f(ck::wall::kFTop, w.f_top);
    f(ck::wall::kFAppliedX, w.f_applied_x);
    f(ck::wall::kFAppliedY, w.f_applied_y);
}

template <class B, class F>
void forEachBoxScalar(B& b, F&& f) {
    f(ck::box::kXLo, b.x_lo);
    f(ck::box::kYLo, b.y_lo);
    f(ck::box::kLx, b.lx);
    f(ck::box::kLy, b.ly);
}

const char* const* const kTransitionNames = ck::kTransitionNames;
static_assert(std::size(ck::kTransitionNames) == kTransitionCount);
const char* kSlots[2] = {ck::kSlotA, ck::kSlotB};

// The sequence number of a complete slot, or 0 when it is missing or incomplete; throws
// when it cannot be read (the file is damaged: falling back silently would hide that).
std::int64_t completeSequence(hid_t file, const char* slot) {
    try {
        if (!h5::exists(file, slot)) return 0;
        h5::Handle g = h5::openGroup(file, slot);
        if (!h5::hasAttr(g, ck::kComplete) || getAttrInt(g, ck::kComplete) != 1) return 0;
        return getAttrInt(g, ck::kSequence);
    } catch (const h5::H5Error& e) {
        throw h5::H5Error(fmt::format("/{} cannot be read ({}): the file is damaged", slot, e.what()));
    }
}

// A checkpoint that passed HDF5's checksums can still be inconsistent (a file made by hand,
// another program's writes): check what the engine relies on before it runs on it.
void validate(const State& s, const std::string& slot) {
    auto bad = [&](const std::string& what) { throw h5::H5Error(fmt::format("/{} is inconsistent: {}", slot, what)); };
    const Index n = s.particles.size();
    std::vector<char> seen(static_cast<std::size_t>(n), 0);
    for (Id id : s.particles.id) {
        if (id < 0 || id >= n || seen[id]) bad("id is not a permutation of 0 .. N-1");
        seen[id] = 1;
    }
    const PairList& c = s.pairs;
    const std::size_t m = c.i.size();
    if (c.j.size() != m || c.spring.size() != m || c.status.size() != m || c.fn.size() != m || c.ft.size() != m)
        bad("the pair_* arrays differ in length");
    if (c.x_ref.size() != static_cast<std::size_t>(n) || c.y_ref.size() != static_cast<std::size_t>(n))
        bad("x_ref and y_ref must have one value per disk");
    for (std::size_t k = 0; k < m; ++k) {
        if (c.i[k] < 0 || c.i[k] >= n || c.j[k] < 0 || c.j[k] >= n || c.i[k] >= c.j[k])
            bad(fmt::format("pair {} joins slots {} and {} (N = {})", k, c.i[k], c.j[k], n));
        if (static_cast<int>(c.status[k]) > 2) bad(fmt::format("pair {} has status {}", k, int(c.status[k])));
    }
    for (Index k = 0; k < n; ++k)
        if (!(s.particles.r[k] > 0) || !(s.particles.mass[k] > 0) || !(s.particles.inertia[k] > 0))
            bad(fmt::format("disk slot {} has radius {}, mass {}, inertia {}", k, s.particles.r[k],
                            s.particles.mass[k], s.particles.inertia[k]));
    if (s.box.periodic && !(std::isfinite(s.box.x_lo) && std::isfinite(s.box.y_lo) && s.box.lx > 0 && s.box.ly > 0 &&
                            std::isfinite(s.box.lx) && std::isfinite(s.box.ly)))
        bad(fmt::format("the periodic box is x_lo = {}, y_lo = {}, lx = {}, ly = {}", s.box.x_lo, s.box.y_lo, s.box.lx,
                        s.box.ly));
    const int phase = static_cast<int>(s.protocol.phase);
    if (phase < 0 || phase > 4) bad(fmt::format("phase = {}", phase));
    if (s.step < 0 || !std::isfinite(s.time)) bad(fmt::format("step = {}, time = {}", s.step, s.time));
}

} // namespace

bool hasCompleteCheckpoint(hid_t file) {
    return completeSequence(file, kSlots[0]) > 0 || completeSequence(file, kSlots[1]) > 0;
}

std::string newestCheckpoint(hid_t file) {
    const std::int64_t a = completeSequence(file, kSlots[0]), b = completeSequence(file, kSlots[1]);
    if (a == 0 && b == 0 && h5::exists(file, ck::kOldLayoutX))
        throw h5::H5Error("its checkpoint has the layout of grainscope before two-slot checkpoints (one /checkpoint "
                          "group, 2026-12-13): `info` reads such a file, `resume` does not; run the scene again");
    if (a == 0 && b == 0)
        throw h5::H5Error("the file holds no complete checkpoint (the run stopped before one was finished); start "
                          "it again with `grainscope run`");
    return a >= b ? kSlots[0] : kSlots[1];
}

std::int64_t writeCheckpoint(hid_t file, const State& s, CheckpointInfo info,
                             const std::function<void(hid_t slot)>& extra) {
    const std::int64_t a = completeSequence(file, kSlots[0]), b = completeSequence(file, kSlots[1]);
    const char* slot = (a == 0 && b == 0) ? kSlots[0] : (a >= b ? kSlots[1] : kSlots[0]);
    info.sequence = std::max(a, b) + 1;
    faultPoint("checkpoint-begin");
    h5::Handle top = h5::openOrCreateGroup(file, layout::kCheckpoint);
    h5::Handle g = h5::openOrCreateGroup(top, slot + std::strlen(layout::kCheckpoint) + 1); // "a" or "b"
    // Marked incomplete on disk before a byte of it changes; the other slot stays intact.
    setAttr(g, ck::kComplete, std::int64_t(0));
    h5::flush(file);
    forEachParticleArray(s.particles, [&](const char* name, const std::vector<Real>& a) { h5::writeDoubles(g, name, a); });
    std::vector<std::int64_t> ids(s.particles.id.begin(), s.particles.id.end());
    h5::writeInts(g, ck::kId, ids);

    const PairList& c = s.pairs;
    h5::writeInts(g, ck::kPairI, widen(c.i));
    h5::writeInts(g, ck::kPairJ, widen(c.j));
    h5::writeDoubles(g, ck::kPairSpring, c.spring);
    std::vector<std::int64_t> status(c.status.size());
    for (std::size_t k = 0; k < status.size(); ++k) status[k] = static_cast<std::int64_t>(c.status[k]);
    h5::writeInts(g, ck::kPairStatus, status);
    h5::writeDoubles(g, ck::kPairFn, c.fn);
    h5::writeDoubles(g, ck::kPairFt, c.ft);
    h5::writeDoubles(g, ck::kXRef, c.x_ref);
    h5::writeDoubles(g, ck::kYRef, c.y_ref);
    setAttr(g, ck::kRebuilds, c.rebuilds);
    setAttr(g, ck::kListSkin, c.skin);
    setAttr(g, ck::kListBuiltStep, c.built_step);

    // Gear's derivatives (integrator.scheme = "gear"): one dataset of kGearArrays x N values
    // in gearIndex order and the walls' eight; the attribute says whether this slot holds them
    // (a slot written under another scheme may keep stale ones from before a change).
    const auto& gear = s.particles.gear;
    setAttr(g, ck::kGear, std::int64_t(gear.empty() ? 0 : 1));
    if (!gear.empty()) {
        std::vector<Real> flat;
        flat.reserve(gear.size() * s.particles.id.size());
        for (const auto& a : gear) flat.insert(flat.end(), a.begin(), a.end());
        h5::writeDoubles(g, ck::kGear, flat);
        std::vector<Real> wg(s.walls.gear_right.begin(), s.walls.gear_right.end());
        wg.insert(wg.end(), s.walls.gear_top.begin(), s.walls.gear_top.end());
        h5::writeDoubles(g, ck::kWallGear, wg);
    }

    setAttr(g, ck::kWallsPresent, std::int64_t(s.walls.present));
    forEachWallScalar(s.walls, [&](const char* name, const Real& v) { setAttr(g, std::string(ck::kWallPrefix) + name, v); });
    setAttr(g, ck::kBoxPeriodic, std::int64_t(s.box.periodic));
    forEachBoxScalar(s.box, [&](const char* name, const Real& v) { setAttr(g, std::string(ck::kBoxPrefix) + name, v); });

    const ProtocolState& pr = s.protocol;
    setAttr(g, ck::kPhase, std::int64_t(static_cast<int>(pr.phase)));
    setAttr(g, ck::kTLoadStart, pr.t_load_start);
    setAttr(g, ck::kLx0, pr.lx0);
    setAttr(g, ck::kLy0, pr.ly0);
    setAttr(g, ck::kFailed, std::int64_t(pr.failed));
    setAttr(g, ck::kTFailure, pr.t_failure);
    setAttr(g, ck::kFOverF0Failure, pr.f_over_f0_failure);
    setAttr(g, ck::kStepFailure, pr.step_failure);
    setAttr(g, ck::kDone, std::int64_t(pr.done));
    setAttr(g, ck::kFireAlpha, pr.fire_alpha);
    setAttr(g, ck::kFirePositive, pr.fire_positive);
    if (pr.load_offset != 0) setAttr(g, ck::kLoadOffset, pr.load_offset); // a change of load.alpha

    setAttr(g, ck::kTime, s.time);
    setAttr(g, ck::kStep, s.step);
    setAttr(g, ck::kWork, s.work);
    setAttr(g, ck::kEnergy0, s.energy0);
    setAttr(g, ck::kResetEnergy, s.reset_energy);
    for (int k = 0; k < kTransitionCount; ++k) {
        setAttr(g, std::string(ck::kTotalPrefix) + kTransitionNames[k], s.transitions[k]);
        setAttr(g, std::string(ck::kSamplePrefix) + kTransitionNames[k], s.transitions_sample[k]);
    }
    setAttr(g, ck::kSeriesRows, info.series_rows);
    setAttr(g, ck::kStepsRun, info.steps_run);
    setAttr(g, ck::kWallSeconds, info.wall_seconds);
    if (extra) extra(g);
    h5::flush(file); // all of the slot is in the file ...
    setAttr(g, ck::kSequence, info.sequence);
    setAttr(g, ck::kComplete, std::int64_t(1)); // ... before it is marked complete
    h5::flush(file);
    faultPoint("checkpoint-end");
    return info.sequence;
}

CheckpointSummary readCheckpointSummary(hid_t file) {
    h5::Handle g = h5::openGroup(file, newestCheckpoint(file));
    CheckpointSummary c;
    c.time = getAttrDouble(g, layout::checkpoint::kTime);
    if (h5::hasAttr(g, layout::checkpoint::kBoxPeriodic) && getAttrInt(g, layout::checkpoint::kBoxPeriodic) != 0) {
        c.box_lx = getAttrDouble(g, layout::checkpoint::kBoxLx);
        c.box_ly = getAttrDouble(g, layout::checkpoint::kBoxLy);
    }
    return c;
}

State readCheckpoint(hid_t file, CheckpointInfo* info, const std::function<void(hid_t slot)>& extra) {
    const std::string slot = newestCheckpoint(file);
    h5::Handle g = h5::openGroup(file, slot);
    State s;
    const auto ids = h5::readInts(g, ck::kId);
    s.particles.resize(static_cast<Index>(ids.size()));
    forEachParticleArray(s.particles, [&](const char* name, std::vector<Real>& a) {
        a = h5::readDoubles(g, name);
        if (a.size() != ids.size())
            throw h5::H5Error(fmt::format("/{}/{} has {} values, but /{}/{} has {}", slot, name, a.size(), slot,
                                          ck::kId, ids.size()));
    });
    const std::vector<Index> id_slots = narrow(ids);
    for (std::size_t k = 0; k < ids.size(); ++k) s.particles.id[k] = static_cast<Id>(id_slots[k]);

    PairList& c = s.pairs;
    c.i = narrow(h5::readInts(g, ck::kPairI));
    c.j = narrow(h5::readInts(g, ck::kPairJ));
    c.spring = h5::readDoubles(g, ck::kPairSpring);
    const auto status = h5::readInts(g, ck::kPairStatus);
    c.status.resize(status.size());
    for (std::size_t k = 0; k < status.size(); ++k)
        c.status[k] = static_cast<ContactStatus>(status[k] < 0 || status[k] > 2 ? 3 : status[k]);
    c.fn = h5::readDoubles(g, ck::kPairFn);
    c.ft = h5::readDoubles(g, ck::kPairFt);
    c.x_ref = h5::readDoubles(g, ck::kXRef);
    c.y_ref = h5::readDoubles(g, ck::kYRef);
    c.rebuilds = getAttrInt(g, ck::kRebuilds);
    // The list's skin and its last rebuild (files before the adaptive skin have neither: their
    // list was built for neighbor.skin, which Simulation then takes).
    c.skin = h5::hasAttr(g, ck::kListSkin) ? getAttrDouble(g, ck::kListSkin) : 0;
    c.built_step = h5::hasAttr(g, ck::kListBuiltStep) ? getAttrInt(g, ck::kListBuiltStep) : 0;

    if (h5::hasAttr(g, ck::kGear) && getAttrInt(g, ck::kGear) == 1) {
        const std::vector<Real> flat = h5::readDoubles(g, ck::kGear);
        const std::size_t n = ids.size();
        if (flat.size() != kGearArrays * n)
            throw h5::H5Error(fmt::format("/{}/{} has {} values, expected {} x {}", slot, ck::kGear, flat.size(),
                                          kGearArrays, n));
        s.particles.gear.assign(kGearArrays, {});
        for (int a = 0; a < kGearArrays; ++a)
            s.particles.gear[a].assign(flat.begin() + static_cast<std::ptrdiff_t>(a * n),
                                       flat.begin() + static_cast<std::ptrdiff_t>((a + 1) * n));
        const std::vector<Real> wg = h5::readDoubles(g, ck::kWallGear);
        if (wg.size() != 8)
            throw h5::H5Error(fmt::format("/{}/{} has {} values, expected 8", slot, ck::kWallGear, wg.size()));
        std::copy(wg.begin(), wg.begin() + 4, s.walls.gear_right.begin());
        std::copy(wg.begin() + 4, wg.end(), s.walls.gear_top.begin());
    }

    s.walls.present = getAttrInt(g, ck::kWallsPresent) != 0;
    forEachWallScalar(s.walls, [&](const char* name, Real& v) { v = getAttrDouble(g, std::string(ck::kWallPrefix) + name); });
    // The box (absent from files of before periodic scenes: no box).
    if (h5::hasAttr(g, ck::kBoxPeriodic)) {
        s.box.periodic = getAttrInt(g, ck::kBoxPeriodic) != 0;
        forEachBoxScalar(s.box, [&](const char* name, Real& v) { v = getAttrDouble(g, std::string(ck::kBoxPrefix) + name); });
    }

    ProtocolState& pr = s.protocol;
    pr.phase = static_cast<Phase>(getAttrInt(g, ck::kPhase));
    pr.t_load_start = getAttrDouble(g, ck::kTLoadStart);
    pr.lx0 = getAttrDouble(g, ck::kLx0);
    pr.ly0 = getAttrDouble(g, ck::kLy0);
    pr.failed = getAttrInt(g, ck::kFailed) != 0;
    pr.t_failure = getAttrDouble(g, ck::kTFailure);
    pr.f_over_f0_failure = getAttrDouble(g, ck::kFOverF0Failure);
    pr.step_failure = getAttrInt(g, ck::kStepFailure);
    pr.done = getAttrInt(g, ck::kDone) != 0;
    if (h5::hasAttr(g, ck::kFireAlpha)) { // FIRE preparation (files before it have none)
        pr.fire_alpha = getAttrDouble(g, ck::kFireAlpha);
        pr.fire_positive = getAttrInt(g, ck::kFirePositive);
    }
    pr.load_offset = h5::hasAttr(g, ck::kLoadOffset) ? getAttrDouble(g, ck::kLoadOffset) : 0;

    s.time = getAttrDouble(g, ck::kTime);
    s.step = getAttrInt(g, ck::kStep);
    s.work = getAttrDouble(g, ck::kWork);
    s.energy0 = getAttrDouble(g, ck::kEnergy0);
    // Files written before the Coulomb rescaling was booked apart have none: 0 (their
    // energy0 counted every spring as stored energy).
    s.reset_energy = h5::hasAttr(g, ck::kResetEnergy) ? getAttrDouble(g, ck::kResetEnergy) : 0;
    for (int k = 0; k < kTransitionCount; ++k) {
        s.transitions[k] = getAttrInt(g, std::string(ck::kTotalPrefix) + kTransitionNames[k]);
        s.transitions_sample[k] = getAttrInt(g, std::string(ck::kSamplePrefix) + kTransitionNames[k]);
    }
    validate(s, slot);
    if (info) {
        info->series_rows = getAttrInt(g, ck::kSeriesRows);
        info->steps_run = getAttrInt(g, ck::kStepsRun);
        info->wall_seconds = getAttrDouble(g, ck::kWallSeconds);
        info->sequence = getAttrInt(g, ck::kSequence);
    }
    if (extra) extra(g);
    return s;
}

} // namespace gs
