// The scene writer: a resolved SceneParams back to TOML text, the scene a run file keeps
// (recorder.cpp) and its parameter changes compare; scene_file.cpp reads it back:
// parseScene(sceneToToml(p)) gives p.
#include "scene_file.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <sstream>

namespace gs {

namespace {

toml::array toStringArray(const std::vector<std::string>& v) {
    toml::array a;
    for (const std::string& x : v) a.push_back(x);
    return a;
}

toml::array toArray(const std::vector<Real>& v) {
    toml::array a;
    for (Real x : v) a.push_back(x);
    return a;
}

} // namespace

std::string sceneToToml(const SceneParams& p) {
    toml::table root;
    const bool free = p.type == SceneType::Free;
    const bool periodic = p.type == SceneType::Periodic;
    root.insert("scene", toml::table{{"type", free ? "free" : periodic ? "periodic" : "biaxial"},
                                     {"name", p.name},
                                     {"seed", static_cast<std::int64_t>(p.seed)}});
    if (free) {
        const auto& q = p.particles;
        toml::table t{{"x", toArray(q.x)}, {"y", toArray(q.y)}, {"r", toArray(q.r)}, {"density", q.density}};
        if (!q.vx.empty()) t.insert("vx", toArray(q.vx));
        if (!q.vy.empty()) t.insert("vy", toArray(q.vy));
        if (!q.omega.empty()) t.insert("omega", toArray(q.omega));
        root.insert("particles", std::move(t));
        root.insert("run", toml::table{{"duration", p.duration}});
    } else if (periodic) {
        // The file reference and what was derived from it, not the disks: a resumed run takes
        // them from its checkpoint, and `run` on this text reads the file again (and checks it).
        const auto& q = p.periodic;
        toml::table t{{"file", p.packing_file}, {"format", p.packing_format}};
        if (p.packing.n > 0) {
            const auto& k = p.packing;
            t.insert("n", static_cast<std::int64_t>(k.n));
            t.insert("r_min", k.r_min);
            t.insert("r_max", k.r_max);
            t.insert("density", k.density);
            t.insert("x_lo", q.x_lo);
            t.insert("y_lo", q.y_lo);
            t.insert("lx", q.lx);
            t.insert("ly", q.ly);
        }
        root.insert("packing", std::move(t));
        root.insert("deform", toml::table{{"erate_y", q.erate_y}});
        root.insert("run", toml::table{{"duration", p.duration}});
    } else {
        const auto& k = p.packing;
        root.insert("packing", toml::table{{"n", static_cast<std::int64_t>(k.n)}, {"r_min", k.r_min}, {"r_max", k.r_max},
                                           {"density", k.density}, {"v_init", k.v_init}, {"box", k.box}});
        root.insert("walls", toml::table{{"mass", p.walls.mass}, {"f0", p.walls.f0}});
        const auto& pr = p.prepare;
        toml::table prep{{"method", pr.method == PrepareMethod::Fire ? "fire" : "dynamic"},
                         {"global_damping_time", pr.global_damping_time},
                         {"particle_damping_time", pr.particle_damping_time},
                         {"global_damping", pr.global_damping},
                         {"particle_damping", pr.particle_damping}};
        if (pr.method == PrepareMethod::Fire) {
            prep.insert("fire_time", pr.fire_time);
            prep.insert("fire_ekin", pr.fire_ekin);
            prep.insert("fire_alpha", pr.fire_alpha);
            prep.insert("fire_f_alpha", pr.fire_f_alpha);
            prep.insert("fire_n_min", static_cast<std::int64_t>(pr.fire_n_min));
        }
        root.insert("prepare", std::move(prep));
        const auto& l = p.load;
        root.insert("load", toml::table{{"alpha", l.alpha}, {"ramp_time", l.ramp_time}, {"stop_strain", l.stop_strain},
                                        {"failure_strain", l.failure_strain}, {"max_time", l.max_time}});
    }
    const auto& c = p.contact;
    root.insert("contact", toml::table{{"kn", c.kn}, {"kt", c.kt}, {"gamma_n", c.gamma_n}, {"gamma_t", c.gamma_t}, {"mu", c.mu}});
    const Scheme sch = p.integrator.scheme;
    toml::table integ{{"scheme", sch == Scheme::Euler ? "euler" : sch == Scheme::Gear ? "gear" : "verlet"},
                      {"steps_per_contact", p.integrator.steps_per_contact},
                      {"threads", static_cast<std::int64_t>(p.integrator.threads)},
                      {"precision", p.integrator.precision == Precision::Float ? "float" : "double"}};
    if (p.integrator.dt > 0) integ.insert("dt", p.integrator.dt);
    root.insert("integrator", std::move(integ));
    root.insert("neighbor", toml::table{{"skin", p.neighbor.skin}, {"adaptive", p.neighbor.adaptive}});
    root.insert("checks", toml::table{{"max_overlap", p.checks.max_overlap},
                                      {"energy_tolerance", p.checks.energy_tolerance},
                                      {"interval", static_cast<std::int64_t>(p.checks.interval)}});
    const auto& o = p.output;
    toml::table out{{"sample_interval", o.sample_interval},
                    {"snapshot_interval", o.snapshot_interval},
                    {"dense_interval", o.dense_interval},
                    {"dense_snapshot_interval", o.dense_snapshot_interval},
                    {"pretrigger", o.pretrigger},
                    {"dense_window", o.dense_window}};
    if (!o.series.empty()) out.insert("series", toStringArray(o.series));
    root.insert("output", std::move(out));
    root.insert("events", toml::table{{"precursors", p.events.precursors && p.type == SceneType::Biaxial},
                                      {"states", p.events.states},
                                      {"rule", p.events.rule == PrecursorRule::Paper ? "paper" : "averaged"},
                                      {"threshold", p.events.threshold},
                                      {"recovery", p.events.recovery},
                                      {"window", p.events.window},
                                      {"cell", p.events.cell},
                                      {"significance", p.events.significance},
                                      {"noise_cells", p.events.noise_cells},
                                      {"min_sliding", p.events.min_sliding}});
    const auto& q = p.render;
    toml::table ren{{"interval", q.interval},
                    {"every", q.every},
                    {"size", fmt::format("{}x{}", q.width, q.height)},
                    {"fps", static_cast<std::int64_t>(q.fps)},
                    {"crf", static_cast<std::int64_t>(q.crf)},
                    {"preset", q.preset},
                    {"movie", q.movie},
                    {"frames", q.frames},
                    {"hud", q.hud},
                    {"legend", q.legend},
                    {"on", q.on},
                    {"pretrigger_frames", static_cast<std::int64_t>(q.pretrigger_frames)},
                    {"threads", static_cast<std::int64_t>(q.threads)}};
    ren.insert("views", toStringArray(q.views));
    if (!q.zoom.empty()) ren.insert("zoom", toArray(q.zoom));
    if (!q.range.empty()) ren.insert("range", toArray(q.range));
    root.insert("render", std::move(ren));
    std::ostringstream s;
    s << root << "\n";
    return s.str();
}

} // namespace gs
