#include "snapshot.h"

#include <limits>

#include "layout.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace gs {

std::string snapshotName(std::int64_t step) { return fmt::format("{:010d}", step); }

namespace {
// The datasets of a snapshot group and the SnapshotData arrays they hold (cols: 0 = 1-D).
template <class T>
struct SnapshotArray {
    const char* name;
    std::vector<T> SnapshotData::*field;
    std::size_t cols;
};
const SnapshotArray<double> kSnapshotDoubles[] = {
    {layout::snapshot::kX, &SnapshotData::x, 2},
    {layout::snapshot::kV, &SnapshotData::v, 2},
    {layout::snapshot::kTheta, &SnapshotData::theta, 0},
    {layout::snapshot::kOmega, &SnapshotData::omega, 0},
    {layout::snapshot::kR, &SnapshotData::r, 0},
    {layout::snapshot::kWalls, &SnapshotData::walls, 0},
    {layout::snapshot::kContactFn, &SnapshotData::contact_fn, 0},
    {layout::snapshot::kContactFt, &SnapshotData::contact_ft, 0},
    {layout::snapshot::kContactPoint, &SnapshotData::contact_point, 2},
    {layout::snapshot::kContactNormal, &SnapshotData::contact_normal, 2},
};
const SnapshotArray<std::int64_t> kSnapshotInts[] = {
    {layout::snapshot::kContactIj, &SnapshotData::contact_ij, 2},
    {layout::snapshot::kContactStatus, &SnapshotData::contact_status, 0},
};
} // namespace

SnapshotData collectSnapshot(const Simulation& sim) {
    const State& st = sim.state();
    const Particles& p = st.particles;
    // The disks in id order (row k is disk k in every snapshot): the caught state's copy.
    SnapshotData d = snapshotOfState(captureState(sim, std::numeric_limits<double>::quiet_NaN()));
    d.dense = false;
    d.has_contacts = true;
    d.periodic = st.box.periodic;
    d.box[0] = st.box.x_lo;
    d.box[1] = st.box.y_lo;
    d.box[2] = st.box.lx;
    d.box[3] = st.box.ly;
    if (st.walls.present) d.wall_v = {st.walls.v_right, st.walls.v_top};

    // Touching pairs: ij (ids, i < j), status 0 = C / 1 = S, forces, contact point and
    // the normal from i to j. The force on j is fn n + ft t with t = (-n_y, n_x).
    const PairList& c = st.pairs;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        Index a = c.i[k], b = c.j[k];
        if (p.id[a] > p.id[b]) std::swap(a, b);
        const Real dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a];
        const Real dist = std::hypot(dx, dy);
        const Real nx = dx / dist, ny = dy / dist;
        // The engine stores ft as the force on slot i along perp((x_i - x_j)/d). Reversing
        // both the normal and the disk flips the sign twice, so with n from the smaller id
        // to the larger, ft is the force on the larger-id disk along perp(n) in either order.
        const Real along = p.r[a] - Real(0.5) * (p.r[a] + p.r[b] - dist);
        d.contact_ij.push_back(p.id[a]);
        d.contact_ij.push_back(p.id[b]);
        d.contact_status.push_back(c.status[k] == ContactStatus::Sliding ? 1 : 0);
        d.contact_fn.push_back(c.fn[k]);
        d.contact_ft.push_back(c.ft[k]);
        d.contact_point.push_back(p.x[a] + along * nx);
        d.contact_point.push_back(p.y[a] + along * ny);
        d.contact_normal.push_back(nx);
        d.contact_normal.push_back(ny);
    }
    return d;
}

SnapshotData snapshotOfState(const EventState& s) {
    SnapshotData d;
    d.t = s.t;
    d.step = s.step;
    d.phase = s.phase;
    d.f_x = s.f_x;
    d.f_y = s.f_y;
    d.dense = true;
    d.x = s.x;
    d.v = s.v;
    d.theta = s.theta;
    d.omega = s.omega;
    d.r = s.r;
    d.walls = s.walls;
    d.has_contacts = false;
    return d;
}

void writeSnapshotData(hid_t snaps, const SnapshotData& d, const std::string& given, h5::Storage z) {
    const std::string name = given.empty() ? snapshotName(d.step) : given;
    h5::remove(snaps, name);
    h5::Handle g = h5::openOrCreateGroup(snaps, name);
    h5::setAttr(g, layout::snapshot::kT, d.t);
    h5::setAttr(g, layout::snapshot::kStep, d.step);
    h5::setAttr(g, layout::snapshot::kFY, d.f_y);
    h5::setAttr(g, layout::snapshot::kFX, d.f_x);
    h5::setAttr(g, layout::snapshot::kPhase, d.phase);
    h5::setAttr(g, layout::snapshot::kDense, std::int64_t(d.dense));
    for (const auto& a : kSnapshotDoubles) h5::writeDoubles(g, a.name, d.*(a.field), a.cols, z);
    for (const auto& a : kSnapshotInts) h5::writeInts(g, a.name, d.*(a.field), a.cols, z);
    if (d.periodic) h5::writeDoubles(g, layout::snapshot::kBox, std::vector<double>(d.box, d.box + 4), 0, z);
}

SnapshotData readSnapshotData(hid_t g) {
    SnapshotData d;
    d.t = h5::getAttrDouble(g, layout::snapshot::kT);
    d.step = h5::getAttrInt(g, layout::snapshot::kStep);
    d.f_y = h5::getAttrDouble(g, layout::snapshot::kFY);
    d.f_x = h5::getAttrDouble(g, layout::snapshot::kFX);
    d.phase = h5::getAttrInt(g, layout::snapshot::kPhase);
    d.dense = h5::hasAttr(g, layout::snapshot::kDense) && h5::getAttrInt(g, layout::snapshot::kDense) != 0;
    for (const auto& a : kSnapshotDoubles) d.*(a.field) = h5::readDoubles(g, a.name);
    for (const auto& a : kSnapshotInts) d.*(a.field) = h5::readInts(g, a.name);
    if (h5::exists(g, layout::snapshot::kBox)) { // periodic scenes only
        const std::vector<double> box = h5::readDoubles(g, layout::snapshot::kBox);
        if (box.size() != 4)
            throw h5::H5Error(fmt::format("snapshot {}: box has {} values, expected 4 (x_lo, y_lo, lx, ly)",
                                          snapshotName(d.step), box.size()));
        d.periodic = true;
        std::copy(box.begin(), box.end(), d.box);
    }
    const std::size_t n = d.r.size(), m = d.contact_fn.size();
    if (d.x.size() != 2 * n || d.v.size() != 2 * n || d.theta.size() != n || d.omega.size() != n ||
        d.walls.size() != 4 || d.contact_ij.size() != 2 * m || d.contact_status.size() != m ||
        d.contact_ft.size() != m || d.contact_point.size() != 2 * m || d.contact_normal.size() != 2 * m)
        throw h5::H5Error(fmt::format("snapshot {} has arrays of inconsistent lengths (N = {}, M = {})",
                                      snapshotName(d.step), n, m));
    return d;
}

} // namespace gs
