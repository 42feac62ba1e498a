#include "checkpoint.h"

#include <fmt/format.h>

namespace gs {

namespace {

using h5::getAttrDouble;
using h5::getAttrInt;
using h5::setAttr;

std::vector<std::int64_t> widen(const std::vector<Index>& v) { return {v.begin(), v.end()}; }

std::vector<Index> narrow(const std::vector<std::int64_t>& v) {
    std::vector<Index> out(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) out[k] = static_cast<Index>(v[k]);
    return out;
}

// Each per-disk array with its name.
template <class P, class F>
void forEachParticleArray(P& p, F&& f) {
    f("x", p.x);
    f("y", p.y);
    f("vx", p.vx);
    f("vy", p.vy);
    f("theta", p.theta);
    f("omega", p.omega);
    f("fx", p.fx);
    f("fy", p.fy);
    f("torque", p.torque);
    f("r", p.r);
    f("mass", p.mass);
    f("inertia", p.inertia);
}

template <class W, class F>
void forEachWallScalar(W& w, F&& f) {
    f("x_left", w.x_left);
    f("x_right", w.x_right);
    f("y_bottom", w.y_bottom);
    f("y_top", w.y_top);
    f("v_right", w.v_right);
    f("v_top", w.v_top);
    f("f_left", w.f_left);
    f("f_right", w.f_right);
    f("f_bottom", w.f_bottom);
    f("f_top", w.f_top);
    f("f_applied_x", w.f_applied_x);
    f("f_applied_y", w.f_applied_y);
}

const char* kTransitionNames[kTransitionCount] = {"cs", "sc", "so", "co", "os", "oc"};

} // namespace

void writeCheckpoint(hid_t file, const State& s) {
    h5::Handle g = h5::openOrCreateGroup(file, "checkpoint");
    setAttr(g, "complete", std::int64_t(0)); // set to 1 once everything below is written
    forEachParticleArray(s.particles, [&](const char* name, const std::vector<Real>& a) { h5::writeDoubles(g, name, a); });
    std::vector<std::int64_t> ids(s.particles.id.begin(), s.particles.id.end());
    h5::writeInts(g, "id", ids);

    const PairList& c = s.pairs;
    h5::writeInts(g, "pair_i", widen(c.i));
    h5::writeInts(g, "pair_j", widen(c.j));
    h5::writeDoubles(g, "pair_spring", c.spring);
    std::vector<std::int64_t> status(c.status.size());
    for (std::size_t k = 0; k < status.size(); ++k) status[k] = static_cast<std::int64_t>(c.status[k]);
    h5::writeInts(g, "pair_status", status);
    h5::writeDoubles(g, "pair_fn", c.fn);
    h5::writeDoubles(g, "pair_ft", c.ft);
    h5::writeDoubles(g, "x_ref", c.x_ref);
    h5::writeDoubles(g, "y_ref", c.y_ref);
    setAttr(g, "rebuilds", c.rebuilds);

    setAttr(g, "walls_present", std::int64_t(s.walls.present));
    forEachWallScalar(s.walls, [&](const char* name, const Real& v) { setAttr(g, std::string("wall_") + name, v); });

    const ProtocolState& pr = s.protocol;
    setAttr(g, "phase", std::int64_t(static_cast<int>(pr.phase)));
    setAttr(g, "t_load_start", pr.t_load_start);
    setAttr(g, "lx0", pr.lx0);
    setAttr(g, "ly0", pr.ly0);
    setAttr(g, "failed", std::int64_t(pr.failed));
    setAttr(g, "t_failure", pr.t_failure);
    setAttr(g, "f_over_f0_failure", pr.f_over_f0_failure);
    setAttr(g, "step_failure", pr.step_failure);
    setAttr(g, "done", std::int64_t(pr.done));

    setAttr(g, "time", s.time);
    setAttr(g, "step", s.step);
    setAttr(g, "work", s.work);
    setAttr(g, "energy0", s.energy0);
    for (int k = 0; k < kTransitionCount; ++k) {
        setAttr(g, std::string("total_") + kTransitionNames[k], s.transitions[k]);
        setAttr(g, std::string("sample_") + kTransitionNames[k], s.transitions_sample[k]);
    }
    setAttr(g, "complete", std::int64_t(1));
}

State readCheckpoint(hid_t file) {
    if (!h5::exists(file, "checkpoint")) throw h5::H5Error("the file has no /checkpoint");
    h5::Handle g = h5::openGroup(file, "checkpoint");
    if (getAttrInt(g, "complete") != 1)
        throw h5::H5Error("/checkpoint is incomplete (the run was killed while writing it)");
    State s;
    const auto ids = h5::readInts(g, "id");
    s.particles.resize(static_cast<Index>(ids.size()));
    forEachParticleArray(s.particles, [&](const char* name, std::vector<Real>& a) {
        a = h5::readDoubles(g, name);
        if (a.size() != ids.size()) throw h5::H5Error(fmt::format("/checkpoint/{} has the wrong length", name));
    });
    for (std::size_t k = 0; k < ids.size(); ++k) s.particles.id[k] = static_cast<Id>(ids[k]);

    PairList& c = s.pairs;
    c.i = narrow(h5::readInts(g, "pair_i"));
    c.j = narrow(h5::readInts(g, "pair_j"));
    c.spring = h5::readDoubles(g, "pair_spring");
    const auto status = h5::readInts(g, "pair_status");
    c.status.resize(status.size());
    for (std::size_t k = 0; k < status.size(); ++k) c.status[k] = static_cast<ContactStatus>(status[k]);
    c.fn = h5::readDoubles(g, "pair_fn");
    c.ft = h5::readDoubles(g, "pair_ft");
    c.x_ref = h5::readDoubles(g, "x_ref");
    c.y_ref = h5::readDoubles(g, "y_ref");
    c.rebuilds = getAttrInt(g, "rebuilds");

    s.walls.present = getAttrInt(g, "walls_present") != 0;
    forEachWallScalar(s.walls, [&](const char* name, Real& v) { v = getAttrDouble(g, std::string("wall_") + name); });

    ProtocolState& pr = s.protocol;
    pr.phase = static_cast<Phase>(getAttrInt(g, "phase"));
    pr.t_load_start = getAttrDouble(g, "t_load_start");
    pr.lx0 = getAttrDouble(g, "lx0");
    pr.ly0 = getAttrDouble(g, "ly0");
    pr.failed = getAttrInt(g, "failed") != 0;
    pr.t_failure = getAttrDouble(g, "t_failure");
    pr.f_over_f0_failure = getAttrDouble(g, "f_over_f0_failure");
    pr.step_failure = getAttrInt(g, "step_failure");
    pr.done = getAttrInt(g, "done") != 0;

    s.time = getAttrDouble(g, "time");
    s.step = getAttrInt(g, "step");
    s.work = getAttrDouble(g, "work");
    s.energy0 = getAttrDouble(g, "energy0");
    for (int k = 0; k < kTransitionCount; ++k) {
        s.transitions[k] = getAttrInt(g, std::string("total_") + kTransitionNames[k]);
        s.transitions_sample[k] = getAttrInt(g, std::string("sample_") + kTransitionNames[k]);
    }
    return s;
}

} // namespace gs
