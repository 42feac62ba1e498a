#include "observables.h"

#include <cmath>
#include <limits>

namespace gs {

namespace {
// Keep names and fields in one table.
struct Column {
    const char* name;
    Real Sample::*field;
};
const Column kColumns[] = {
    {"t", &Sample::t},
    {"step", &Sample::step},
    {"phase", &Sample::phase},
    {"t_load", &Sample::t_load},
    {"f_x", &Sample::f_x},
    {"f_y", &Sample::f_y},
    {"f_over_f0", &Sample::f_over_f0},
    {"lx", &Sample::lx},
    {"ly", &Sample::ly},
    {"volume", &Sample::volume},
    {"strain", &Sample::strain},
    {"stress", &Sample::stress},
    {"ekin", &Sample::ekin},
    {"ekin_walls", &Sample::ekin_walls},
    {"e_elastic", &Sample::e_elastic},
    {"work", &Sample::work},
    {"contacts", &Sample::contacts},
    {"sliding", &Sample::sliding},
    {"fn_mean", &Sample::fn_mean},
    {"fn_sliding_mean", &Sample::fn_sliding_mean},
    {"fw_left", &Sample::fw_left},
    {"fw_right", &Sample::fw_right},
    {"fw_bottom", &Sample::fw_bottom},
    {"fw_top", &Sample::fw_top},
    {"cs", &Sample::cs},
    {"sc", &Sample::sc},
    {"so", &Sample::so},
    {"co", &Sample::co},
    {"os", &Sample::os},
    {"oc", &Sample::oc},
};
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

Sample measure(const Simulation& sim) {
    const State& st = sim.state();
    const auto& w = st.walls;
    const auto& pr = st.protocol;
    const SceneParams& p = sim.params();
    Sample s;
    s.t = st.time;
    s.step = static_cast<Real>(st.step);
    s.phase = static_cast<Real>(static_cast<int>(pr.phase));
    s.t_load = pr.phase == Phase::Loading ? st.time - pr.t_load_start : 0;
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
    s.ekin = sim.kineticEnergy();
    s.ekin_walls = sim.wallKineticEnergy();
    s.e_elastic = sim.elasticEnergy();
    s.work = st.work;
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
    const Real nan = std::numeric_limits<Real>::quiet_NaN();
    s.contacts = static_cast<Real>(m);
    s.sliding = static_cast<Real>(ms);
    s.fn_mean = m > 0 ? fsum / m : nan;
    s.fn_sliding_mean = ms > 0 ? fsum_s / ms : nan;
    const auto& tr = st.transitions_sample;
    s.cs = static_cast<Real>(tr[kCS]);
    s.sc = static_cast<Real>(tr[kSC]);
    s.so = static_cast<Real>(tr[kSO]);
    s.co = static_cast<Real>(tr[kCO]);
    s.os = static_cast<Real>(tr[kOS]);
    s.oc = static_cast<Real>(tr[kOC]);
    return s;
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
