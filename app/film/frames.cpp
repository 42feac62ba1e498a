#include "frames.h"

#include "engine/analysis.h"

#include <algorithm>
#include <cmath>

namespace gs {

void FrameContext::setReference(const SnapshotData& d) {
    const std::size_t n = d.r.size();
    x0 = d.x;
    theta0 = d.theta;
    if (x0.size() != 2 * n || theta0.size() != n) return;
    x_left0 = d.walls[0];
    y_bottom0 = d.walls[2];
    lx0 = d.walls[1] - d.walls[0];
    ly0 = d.walls[3] - d.walls[2];
    t_load_start = d.t;
    loading_started = true;
    has_reference = true;
}

bool FrameContext::wallVelocities(double t, double& v_right, double& v_top) const {
    const std::size_t n = std::min({box_t.size(), box_lx.size(), box_ly.size()});
    if (n < 2) return false;
    // The rows either side of t (rows are in time order; the two first or last at the ends),
    // and around a row exactly at t (a snapshot's own) its neighbours.
    const std::size_t k = static_cast<std::size_t>(std::upper_bound(box_t.begin(), box_t.begin() + n, t) - box_t.begin());
    const std::size_t b = std::clamp<std::size_t>(k, 1, n - 1);
    std::size_t a = b - 1;
    if (box_t[a] == t && a > 0 && box_t[b] > t) --a;
    const double dt = box_t[b] - box_t[a];
    if (!(dt > 0)) return false;
    v_right = (box_lx[b] - box_lx[a]) / dt;
    v_top = (box_ly[b] - box_ly[a]) / dt;
    return true;
}

std::vector<double> nonAffineKineticEnergy(const SnapshotData& d, const FrameContext& ctx, double density,
                                           std::string& how) {
    const std::size_t n = d.r.size();
    double v_right = 0, v_top = 0;
    how.clear();
    const bool walls = !d.periodic && d.walls.size() == 4 && d.walls[1] > d.walls[0] && d.walls[3] > d.walls[2];
    if (walls && d.wall_v.size() == 2) {
        v_right = d.wall_v[0], v_top = d.wall_v[1];
        how = "the walls' velocities";
    } else if (walls && ctx.wallVelocities(d.t, v_right, v_top)) {
        how = "the walls' velocities from the box size's rows";
    }
    const double lx = walls ? d.walls[1] - d.walls[0] : 1, ly = walls ? d.walls[3] - d.walls[2] : 1;
    const double x_left = walls ? d.walls[0] : 0, y_bottom = walls ? d.walls[2] : 0;
    std::vector<double> e(n);
    for (std::size_t k = 0; k < n; ++k) {
        const double mass = density * kPi * d.r[k] * d.r[k], inertia = 0.5 * mass * d.r[k] * d.r[k];
        const double ux = d.v[2 * k] - v_right * (d.x[2 * k] - x_left) / lx;
        const double uy = d.v[2 * k + 1] - v_top * (d.x[2 * k + 1] - y_bottom) / ly;
        e[k] = 0.5 * mass * (ux * ux + uy * uy) + 0.5 * inertia * d.omega[k] * d.omega[k];
    }
    return e;
}

FrameContext contextFromFile(const RunFileReader& file, const SceneParams& scene, double t) {
    FrameContext ctx;
    ctx.title = scene.name;
    if (const auto ev = file.event(layout::event::kLoadingStart)) {
        const std::int64_t step = ev->integer(layout::event::kStep);
        if (file.hasSnapshot(step)) {
            ctx.setReference(file.snapshot(step));
        } else { // recorded before the loading-start snapshot existed: times only
            ctx.t_load_start = ev->number(layout::event::kT);
            ctx.loading_started = true;
            ctx.lx0 = ev->number(layout::event::kLx);
            ctx.ly0 = ev->number(layout::event::kLy);
        }
    }
    auto col = [&](const char* name) { return file.columnOrEmpty(name); };
    namespace c = layout::series;
    const auto ts = col(c::kT), ph = col(c::kPhase), fo = col(c::kFOverF0), ms = col(c::kSliding), ek = col(c::kEkin),
               dense = col(c::kDense);
    const std::size_t rows = std::min({ts.size(), ph.size(), fo.size(), ms.size(), ek.size()});
    ctx.box_t = ts;
    ctx.box_lx = col("lx");
    ctx.box_ly = col("ly");
    for (std::size_t k = 0; k < rows && ts[k] <= t; ++k) {
        if (ph[k] != 2 || (k < dense.size() && dense[k] != 0)) continue;
        ctx.history.push_back({static_cast<float>(fo[k]), static_cast<float>(ms[k]), static_cast<float>(ek[k])});
        ctx.history_t.push_back(ts[k]);
    }
    return ctx;
}

render::RenderSettings renderSettings(const RenderParams& q) {
    render::RenderSettings r;
    r.width = q.width;
    r.height = q.height;
    r.hud = q.hud;
    r.legend = q.legend;
    if (q.range.size() == 2) r.range = render::ColourRange{q.range[0], q.range[1], "scene's range"};
    if (q.zoom.size() == 4) {
        r.has_zoom = true;
        r.zx0 = q.zoom[0];
        r.zy0 = q.zoom[1];
        r.zx1 = q.zoom[2];
        r.zy1 = q.zoom[3];
    }
    return r;
}

std::vector<double> nonAffineDisplacement(const SnapshotData& d, const FrameContext& ctx) {
    const std::size_t n = d.r.size();
    std::vector<double> u(2 * n, 0.0);
    if (!ctx.has_reference || ctx.x0.size() != 2 * n || !(ctx.lx0 > 0 && ctx.ly0 > 0)) return u;
    if (!d.periodic && d.walls.size() != 4) return u;
    // The affine part: the box (the walls, or a periodic box) stretched from its size at the
    // start of loading, its left and bottom sides fixed.
    const double x_left = d.periodic ? d.box[0] : d.walls[0], y_bottom = d.periodic ? d.box[1] : d.walls[2];
    const double x_right = d.periodic ? d.box[0] + d.box[2] : d.walls[1];
    const double y_top = d.periodic ? d.box[1] + d.box[3] : d.walls[3];
    const double sx = (x_right - x_left) / ctx.lx0, sy = (y_top - y_bottom) / ctx.ly0;
    for (std::size_t k = 0; k < n; ++k) {
        u[2 * k] = d.x[2 * k] - (x_left + (ctx.x0[2 * k] - ctx.x_left0) * sx);
        u[2 * k + 1] = d.x[2 * k + 1] - (y_bottom + (ctx.x0[2 * k + 1] - ctx.y_bottom0) * sy);
    }
    return u;
}

render::Frame buildFrame(const SnapshotData& d, const SceneParams& scene, const render::FrameNeeds& needs,
                         FrameContext& ctx) {
    render::Frame f;
    const std::size_t n = d.r.size(), m = d.contact_fn.size();
    const bool biaxial = scene.type == SceneType::Biaxial;
    const double density = diskDensity(scene);
    f.t = d.t;
    f.step = d.step;
    f.phase = static_cast<int>(d.phase);
    f.title = ctx.title;
    f.t_load = ctx.loading_started && d.phase == static_cast<int>(Phase::Loading) ? d.t - ctx.t_load_start : 0;
    f.has_walls = biaxial;
    if (biaxial) {
        f.x_left = d.walls[0];
        f.x_right = d.walls[1];
        f.y_bottom = d.walls[2];
        f.y_top = d.walls[3];
        f.f_over_f0 = d.f_y / scene.walls.f0;
        if (ctx.has_reference && ctx.lx0 > 0 && ctx.ly0 > 0)
            f.strain = (f.x_right - f.x_left - ctx.lx0) / ctx.lx0 - (f.y_top - f.y_bottom - ctx.ly0) / ctx.ly0;
    } else if (d.periodic) { // the periodic box frames the picture
        f.x_left = d.box[0];
        f.x_right = d.box[0] + d.box[2];
        f.y_bottom = d.box[1];
        f.y_top = d.box[1] + d.box[3];
    } else {
        double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
        for (std::size_t k = 0; k < n; ++k) {
            x0 = std::min(x0, d.x[2 * k] - d.r[k]);
            x1 = std::max(x1, d.x[2 * k] + d.r[k]);
            y0 = std::min(y0, d.x[2 * k + 1] - d.r[k]);
            y1 = std::max(y1, d.x[2 * k + 1] + d.r[k]);
        }
        if (n > 0) {
            f.x_left = x0;
            f.x_right = x1;
            f.y_bottom = y0;
            f.y_top = y1;
        }
    }
    f.x.resize(n);
    f.y.resize(n);
    f.r.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        f.x[k] = static_cast<float>(d.x[2 * k]);
        f.y[k] = static_cast<float>(d.x[2 * k + 1]);
        f.r[k] = static_cast<float>(d.r[k]);
    }
    // Kinetic energy per disk: m = rho pi r^2, I = m r^2 / 2 (engine/params.h).
    std::vector<double> ke(n);
    double total = 0;
    for (std::size_t k = 0; k < n; ++k) {
        const double mass = density * kPi * d.r[k] * d.r[k];
        const double inertia = 0.5 * mass * d.r[k] * d.r[k];
        const double vx = d.v[2 * k], vy = d.v[2 * k + 1];
        ke[k] = 0.5 * mass * (vx * vx + vy * vy) + 0.5 * inertia * d.omega[k] * d.omega[k];
        total += ke[k];
    }
    f.ekin = total;
    const HotDisks hot = hotDisks(ke);
    f.ke_hot_fraction = hot.fraction;
    f.ke_hot_share = hot.share;
    if (needs.kinetic) f.ke.assign(ke.begin(), ke.end());
    if (needs.nonaffine_kinetic) {
        std::string how;
        const std::vector<double> na = nonAffineKineticEnergy(d, ctx, density, how);
        f.ke_nonaffine.assign(na.begin(), na.end());
        f.affine_source = how;
        double sum = 0;
        for (double e : na) sum += e;
        f.ekin_nonaffine = sum;
    }
    if (needs.velocity) {
        f.vx.resize(n);
        f.vy.resize(n);
        for (std::size_t k = 0; k < n; ++k) {
            f.vx[k] = static_cast<float>(d.v[2 * k]);
            f.vy[k] = static_cast<float>(d.v[2 * k + 1]);
        }
    }
    const bool have_ref = ctx.has_reference && ctx.x0.size() == 2 * n;
    if (needs.rotation) {
        f.rotation.assign(n, 0.0f);
        if (have_ref)
            for (std::size_t k = 0; k < n; ++k) f.rotation[k] = static_cast<float>(d.theta[k] - ctx.theta0[k]);
    }
    if (needs.displacement) {
        const std::vector<double> u = nonAffineDisplacement(d, ctx);
        f.dx.resize(n);
        f.dy.resize(n);
        for (std::size_t k = 0; k < n; ++k) {
            f.dx[k] = static_cast<float>(u[2 * k]);
            f.dy[k] = static_cast<float>(u[2 * k + 1]);
        }
    }
    std::int64_t sliding = 0;
    for (std::size_t c = 0; c < m; ++c) sliding += d.contact_status[c] == 1;
    f.contacts_count = static_cast<std::int64_t>(m);
    f.sliding_count = sliding;
    f.contacts_known = d.has_contacts;
    if (needs.contacts || needs.changed) {
        f.contacts.resize(m);
        std::unordered_map<std::uint64_t, std::int64_t> now;
        if (needs.changed) now.reserve(m);
        for (std::size_t c = 0; c < m; ++c) {
            render::FrameContact& fc = f.contacts[c];
            fc.i = static_cast<std::int32_t>(d.contact_ij[2 * c]);
            fc.j = static_cast<std::int32_t>(d.contact_ij[2 * c + 1]);
            fc.px = static_cast<float>(d.contact_point[2 * c]);
            fc.py = static_cast<float>(d.contact_point[2 * c + 1]);
            fc.fn = static_cast<float>(d.contact_fn[c]);
            fc.status = static_cast<std::uint8_t>(d.contact_status[c]);
            if (needs.changed) {
                const std::uint64_t key = (static_cast<std::uint64_t>(d.contact_ij[2 * c]) << 32) |
                                          static_cast<std::uint32_t>(d.contact_ij[2 * c + 1]);
                const auto it = ctx.previous_status.find(key);
                // Against the previous moment; a first frame has none to compare with.
                fc.changed = !std::isnan(ctx.previous_status_t) &&
                             (it == ctx.previous_status.end() || it->second != d.contact_status[c]);
                now.emplace(key, d.contact_status[c]);
            }
        }
        if (needs.changed) {
            f.changed_since = ctx.previous_status_t;
            ctx.previous_status = std::move(now);
            ctx.previous_status_t = d.t;
        }
    }
    if (needs.boxes) {
        // The t-test's boxes (engine/analysis.h): side 4 mean diameters over the box.
        std::vector<double> px, py;
        for (std::size_t c = 0; c < m; ++c)
            if (d.contact_status[c] == 1) {
                px.push_back(d.contact_point[2 * c]);
                py.push_back(d.contact_point[2 * c + 1]);
            }
        double mean_d = 0;
        for (double r : d.r) mean_d += 2 * r;
        if (n > 0) mean_d /= static_cast<double>(n);
        const BoxCount b = countInBoxes(px, py, f.x_left, f.y_bottom, f.x_right - f.x_left, f.y_top - f.y_bottom,
                                        4 * mean_d);
        f.boxes.nx = b.nx;
        f.boxes.ny = b.ny;
        f.boxes.x0 = b.x0;
        f.boxes.y0 = b.y0;
        f.boxes.wx = b.wx;
        f.boxes.wy = b.wy;
        f.boxes.counts = b.counts;
    }
    f.history = ctx.history;
    return f;
}

void seedPreviousStatus(FrameContext& ctx, const RunFileReader& f, const SceneParams& scene, double t) {
    const std::vector<SnapshotInfo> all = f.snapshots();
    const SnapshotInfo* before = nullptr;
    for (const SnapshotInfo& s : all)
        if (s.t < t && (!before || s.t > before->t)) before = &s;
    ctx.previous_status.clear();
    ctx.previous_status_t = std::numeric_limits<double>::quiet_NaN();
    if (!before) return;
    render::FrameNeeds needs;
    needs.changed = true;
    FrameContext scratch = ctx;
    buildFrame(f.snapshot(*before), scene, needs, scratch);
    ctx.previous_status = std::move(scratch.previous_status);
    ctx.previous_status_t = scratch.previous_status_t;
}

} // namespace gs
