#include "snapshot_state.h"

#include "engine/contact_law.h"
#include "layout.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>
#include <unordered_map>

namespace gs {

Simulation simulationFromSnapshot(const SnapshotData& d, const SceneParams& scene, hid_t file) {
    const Index n = static_cast<Index>(d.r.size());
    const bool biaxial = scene.type == SceneType::Biaxial;
    const Real density = biaxial ? scene.packing.density : scene.particles.density;
    State st;
    Particles& p = st.particles;
    p.resize(n);
    for (Index k = 0; k < n; ++k) {
        p.x[k] = d.x[2 * k];
        p.y[k] = d.x[2 * k + 1];
        p.vx[k] = d.v[2 * k];
        p.vy[k] = d.v[2 * k + 1];
        p.theta[k] = d.theta[k];
        p.omega[k] = d.omega[k];
        p.r[k] = d.r[k];
        p.mass[k] = density * kPi * d.r[k] * d.r[k];
        p.inertia[k] = 0.5 * p.mass[k] * d.r[k] * d.r[k];
        p.id[k] = static_cast<Id>(k);
    }
    if (biaxial) {
        Walls& w = st.walls;
        w.present = true;
        w.x_left = d.walls[0];
        w.x_right = d.walls[1];
        w.y_bottom = d.walls[2];
        w.y_top = d.walls[3];
        w.f_applied_x = d.f_x;
        w.f_applied_y = d.f_y;
        st.protocol.phase = static_cast<Phase>(d.phase);
        const std::string loading_start = layout::join(layout::kEvents, layout::event::kLoadingStart);
        if (h5::exists(file, loading_start)) {
            h5::Handle ev = h5::openGroup(file, loading_start);
            st.protocol.t_load_start = h5::getAttrDouble(ev, layout::event::kT);
            st.protocol.lx0 = h5::getAttrDouble(ev, layout::event::kLx);
            st.protocol.ly0 = h5::getAttrDouble(ev, layout::event::kLy);
        }
    } else {
        st.protocol.phase = Phase::Free;
    }
    if (d.periodic) {
        st.box.periodic = true;
        st.box.x_lo = d.box[0];
        st.box.y_lo = d.box[1];
        st.box.lx = d.box[2];
        st.box.ly = d.box[3];
    }
    st.time = d.t;
    st.step = d.step;
    // The touching pairs with their springs recovered from the recorded tangential forces.
    const ContactParams& c = scene.contact;
    PairList& pl = st.pairs;
    const std::size_t m = d.contact_fn.size();
    std::unordered_map<std::uint64_t, std::size_t> index;
    // rebuildPairs (in the Simulation constructor) re-attaches the history only from a list
    // sorted by (i, j); the snapshot lists the contacts in the engine's slot order.
    std::vector<std::size_t> order(m);
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::sort(order.begin(), order.end(), [&d](std::size_t u, std::size_t v) {
        return std::pair(d.contact_ij[2 * u], d.contact_ij[2 * u + 1]) <
               std::pair(d.contact_ij[2 * v], d.contact_ij[2 * v + 1]);
    });
    for (const std::size_t q : order) {
        const Index i = static_cast<Index>(d.contact_ij[2 * q]), j = static_cast<Index>(d.contact_ij[2 * q + 1]);
        const Real dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
        const Real dist = std::hypot(dx, dy);
        const Real nx = dx / dist, ny = dy / dist, tx = -ny, ty = nx;
        const Real vt = (p.vx[i] - p.vx[j]) * tx + (p.vy[i] - p.vy[j]) * ty;
        const Real rate = -p.r[i] * p.omega[i] - p.r[j] * p.omega[j] + (p.r[i] + p.r[j]) / dist * vt;
        pl.i.push_back(i);
        pl.j.push_back(j);
        pl.spring.push_back(c.kt > 0 ? -(d.contact_ft[q] + c.gamma_t * rate) / c.kt : 0);
        pl.status.push_back(d.contact_status[q] == 1 ? ContactStatus::Sliding : ContactStatus::Closed);
        pl.fn.push_back(d.contact_fn[q]);
        pl.ft.push_back(d.contact_ft[q]);
        index[(static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint32_t>(j)] = q;
    }
    pl.x_ref = p.x;
    pl.y_ref = p.y;
    Simulation sim(scene, std::move(st));
    // The recorded statuses and forces win over the recomputed ones (rounding at the cap).
    State& s = sim.mutableState();
    for (Index k = 0; k < s.pairs.size(); ++k) {
        Index a = s.particles.id[s.pairs.i[k]], b = s.particles.id[s.pairs.j[k]];
        if (a > b) std::swap(a, b);
        const auto it = index.find((static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b));
        if (it == index.end()) continue;
        s.pairs.status[k] = d.contact_status[it->second] == 1 ? ContactStatus::Sliding : ContactStatus::Closed;
        s.pairs.fn[k] = d.contact_fn[it->second];
    }
    return sim;
}

} // namespace gs
