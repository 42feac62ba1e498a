#include "observables.h"

#include "analysis.h"
#include "stiffness.h"

#include <atomic>
#include <stdexcept>

#include <cmath>
#include <limits>

namespace gs {

namespace {
// Keep names, fields and what each needs in one table.
struct Column {
    const char* name;
    Real Sample::*field;
    Needs needs;
};
const Column kColumns[] = {
    {"t", &Sample::t, kQState},
    {"step", &Sample::step, kQState},
    {"phase", &Sample::phase, kQState},
    {"t_load", &Sample::t_load, kQState},
    {"f_x", &Sample::f_x, kQState},
    {"f_y", &Sample::f_y, kQState},
    {"f_over_f0", &Sample::f_over_f0, kQState},
    {"lx", &Sample::lx, kQState},
    {"ly", &Sample::ly, kQState},
    {"volume", &Sample::volume, kQState},
    {"strain", &Sample::strain, kQState},
    {"stress", &Sample::stress, kQState},
    {"ekin", &Sample::ekin, kQEkin},
    {"ekin_walls", &Sample::ekin_walls, kQEkinWalls},
    {"e_elastic", &Sample::e_elastic, kQElastic},
    {"work", &Sample::work, kQState},
    {"contacts", &Sample::contacts, kQContacts},
    {"sliding", &Sample::sliding, kQContacts},
    {"fn_mean", &Sample::fn_mean, kQContacts},
    {"fn_sliding_mean", &Sample::fn_sliding_mean, kQContacts},
    {"fw_left", &Sample::fw_left, kQState},
    {"fw_right", &Sample::fw_right, kQState},
    {"fw_bottom", &Sample::fw_bottom, kQState},
    {"fw_top", &Sample::fw_top, kQState},
    {"cs", &Sample::cs, kQTransitions},
    {"sc", &Sample::sc, kQTransitions},
    {"so", &Sample::so, kQTransitions},
    {"co", &Sample::co, kQTransitions},
    {"os", &Sample::os, kQTransitions},
    {"oc", &Sample::oc, kQTransitions},
    {"ttest", &Sample::ttest, kQTTest},
    {"ttest_mean", &Sample::ttest_mean, kQTTest},
    {"ttest_var", &Sample::ttest_var, kQTTest},
    {"ttest_boxes", &Sample::ttest_boxes, kQTTest},
    {"stiffness", &Sample::stiffness, kQStiffness},
    {"power", &Sample::power, kQPower},
    {"ke_hot_fraction", &Sample::ke_hot_fraction, kQHot},
    {"ke_hot_share", &Sample::ke_hot_share, kQHot},
    {"dense", &Sample::dense, kQState},
    {"pressure", &Sample::pressure, kQContacts},
};

std::atomic<std::int64_t> g_ttest{0}, g_stiffness{0}, g_hot{0}, g_elastic{0};
} // namespace

const std::vector<std::string>& sampleNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> v;
        for (const auto& c : kColumns) v.emplace_back(c.name);
        return v;
    }();
    return names;
}

std::vector<Real> sampleValues(const Sample& s) {
    std::vector<Real> v;
    v.reserve(std::size(kColumns));
    for (const auto& c : kColumns) v.push_back(s.*(c.field));
    return v;
}

void setSampleValues(Sample& s, const std::vector<Real>& values) {
    for (std::size_t k = 0; k < std::size(kColumns) && k < values.size(); ++k) s.*(kColumns[k].field) = values[k];
}

std::vector<Real> sampleValues(const Sample& s, const std::vector<int>& index) {
    std::vector<Real> v;
    v.reserve(index.size());
    for (int k : index) v.push_back(s.*(kColumns[k].field));
    return v;
}

std::vector<int> columnIndex(const std::vector<std::string>& names) {
    std::vector<int> out;
    for (const std::string& n : names) {
        int found = -1;
        for (std::size_t k = 0; k < std::size(kColumns); ++k)
            if (n == kColumns[k].name) found = static_cast<int>(k);
        if (found < 0) {
            std::string all;
            for (const auto& c : kColumns) all += (all.empty() ? "" : ", ") + std::string(c.name);
            throw std::invalid_argument("unknown series column '" + n + "': the columns are " + all);
        }
        out.push_back(found);
    }
    return out;
}

Needs needsOfColumns(const std::vector<std::string>& names) {
    Needs n = 0;
    for (int k : columnIndex(names)) n |= kColumns[k].needs;
    return n;
}

EvaluationCounts evaluationCounts() {
    return {g_ttest.load(), g_stiffness.load(), g_hot.load(), g_elastic.load()};
}

Sample measure(const Simulation& sim, Needs needs, bool workers) {
    if (workers && (needs & kQStiffness) && sim.threads() > 1) {
        // The stiffness (a pass over the pairs, about half of a whole row at 16384 disks:
        // bench/observables_cost.cpp) beside everything else.
        Sample s;
        Real k = 0;
        sim.alongside([&] { s = measure(sim, needs & ~kQStiffness); },
                      [&] {
                          ++g_stiffness;
                          k = stiffnessQuotient(sim);
                      });
        s.stiffness = k;
        s.measured = needs;
        return s;
    }
    const State& st = sim.state();
    const auto& w = st.walls;
    const auto& pr = st.protocol;
    const Model& p = sim.params();
    const Real nan = std::numeric_limits<Real>::quiet_NaN();
    Sample s;
    for (const auto& c : kColumns) s.*(c.field) = nan;
    s.measured = needs;
    s.transitions_total = st.transitions;
    s.dense = 0;
    if (needs & kQState) {
        s.t = st.time;
        s.step = static_cast<Real>(st.step);
        s.phase = static_cast<Real>(static_cast<int>(pr.phase));
        s.t_load = pr.phase == Phase::Loading ? st.time - pr.t_load_start : 0;
        s.work = st.work;
        s.f_x = s.f_y = s.f_over_f0 = s.lx = s.ly = s.volume = s.strain = s.stress = 0;
        s.fw_left = s.fw_right = s.fw_bottom = s.fw_top = 0;
        if (w.present) {
            s.f_x = w.f_applied_x;
            s.f_y = w.f_applied_y;
            s.f_over_f0 = w.f_applied_y / p.walls.f0;
            s.lx = w.lx();
            s.ly = w.ly();
            s.volume = s.lx * s.ly;
            s.strain = sim.strain();
            s.stress = w.f_applied_y / s.lx - w.f_applied_x / s.ly;
            s.fw_left = w.f_left;
            s.fw_right = w.f_right;
            s.fw_bottom = w.f_bottom;
            s.fw_top = w.f_top;
        }
        if (st.box.periodic) {
            s.lx = st.box.lx;
            s.ly = st.box.ly;
            s.volume = s.lx * s.ly;
        }
    } else {
        s.t = st.time; // every row knows when it is
        s.step = static_cast<Real>(st.step);
    }
    if (needs & kQEkin) s.ekin = sim.kineticEnergy();
    if (needs & kQEkinWalls) s.ekin_walls = sim.wallKineticEnergy();
    if (needs & kQElastic) {
        ++g_elastic;
        s.e_elastic = sim.elasticEnergy();
    }
    if (needs & kQContacts) {
        const auto& c = st.pairs;
        std::int64_t m = 0, ms = 0;
        Real fsum = 0, fsum_s = 0;
        for (Index k = 0; k < c.size(); ++k) {
            if (c.status[k] == ContactStatus::Open) continue;
            ++m;
            fsum += c.fn[k];
            if (c.status[k] == ContactStatus::Sliding) {
                ++ms;
                fsum_s += c.fn[k];
            }
        }
        s.contacts = static_cast<Real>(m);
        s.sliding = static_cast<Real>(ms);
        s.fn_mean = m > 0 ? fsum / m : nan;
        s.fn_sliding_mean = ms > 0 ? fsum_s / ms : nan;
        s.pressure = contactPressure(sim);
    }
    if (needs & kQTransitions) {
        const auto& tr = st.transitions_sample;
        s.cs = static_cast<Real>(tr[kCS]);
        s.sc = static_cast<Real>(tr[kSC]);
        s.so = static_cast<Real>(tr[kSO]);
        s.co = static_cast<Real>(tr[kCO]);
        s.os = static_cast<Real>(tr[kOS]);
        s.oc = static_cast<Real>(tr[kOC]);
    }
    if (needs & kQTTest) {
        ++g_ttest;
        const TTest tt = slidingTTest(sim);
        s.ttest = tt.t;
        s.ttest_mean = tt.mean;
        s.ttest_var = tt.var;
        s.ttest_boxes = tt.boxes;
    }
    if (needs & kQStiffness) {
        ++g_stiffness;
        s.stiffness = stiffnessQuotient(sim);
    }
    if (needs & kQPower) s.power = wallPower(sim);
    if (needs & kQHot) {
        ++g_hot;
        const HotGrains h = hotGrains(sim);
        s.ke_hot_fraction = h.fraction;
        s.ke_hot_share = h.share;
    }
    return s;
}

Real contactPressure(const Simulation& sim) {
    const State& st = sim.state();
    const auto& p = st.particles;
    const auto& c = st.pairs;
    const bool periodic = st.box.periodic;
    const Real lx = periodic ? st.box.lx : st.walls.lx(), ly = periodic ? st.box.ly : st.walls.ly();
    if (!periodic && !st.walls.present) return std::numeric_limits<Real>::quiet_NaN();
    Real sum = 0;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        const Index a = c.i[k], b = c.j[k];
        Real dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
        if (periodic) {
            dx -= lx * std::nearbyint(dx / lx);
            dy -= ly * std::nearbyint(dy / ly);
        }
        sum += c.fn[k] * std::sqrt(dx * dx + dy * dy);
    }
    return sum / (2 * lx * ly);
}

Real meanOverlapRatio(const Simulation& sim) {
    const auto& p = sim.state().particles;
    const auto& c = sim.state().pairs;
    Real sum = 0;
    std::int64_t m = 0;
    for (Index k = 0; k < c.size(); ++k) {
        const Index a = c.i[k], b = c.j[k];
        const Real delta = p.r[a] + p.r[b] - std::hypot(p.x[a] - p.x[b], p.y[a] - p.y[b]);
        if (delta <= 0) continue;
        sum += delta / (Real(0.5) * (p.r[a] + p.r[b]));
        ++m;
    }
    return m > 0 ? sum / m : 0;
}

} // namespace gs
