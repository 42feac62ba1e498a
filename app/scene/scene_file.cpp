#include "scene_file.h"

#include "scene_reader.h"

#include "lammps_data.h"
#include "engine/observables.h"
#include "engine/setup.h"
#include "engine/simulation.h"
#include "render/views.h"
#include "engine/params_check.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

namespace gs {

namespace {

// Known keys per section; anything else is an error.
const SceneSchema kSchema = {
    {"scene", {"type", "name", "seed"}},
    {"packing", {"n", "r_min", "r_max", "density", "v_init", "box", "file", "format", "x_lo", "y_lo", "lx", "ly"}},
    {"particles", {"x", "y", "r", "vx", "vy", "omega", "density"}},
    {"contact", {"kn", "kt", "gamma_n", "gamma_t", "mu"}},
    {"walls", {"mass", "f0"}},
    {"prepare", {"method", "global_damping_time", "particle_damping_time", "global_damping", "particle_damping",
                 "fire_time", "fire_ekin", "fire_alpha", "fire_f_alpha", "fire_n_min"}},
    {"load", {"alpha", "ramp_time", "stop_strain", "failure_strain", "max_time"}},
    {"integrator", {"scheme", "steps_per_contact", "dt", "threads", "precision"}},
    {"neighbor", {"skin", "adaptive"}},
    {"checks", {"max_overlap", "energy_tolerance", "interval"}},
    {"run", {"duration", "steps"}},
    {"deform", {"erate_y"}},
    {"output", {"sample_interval", "snapshot_interval", "series", "dense_interval", "dense_snapshot_interval",
                "pretrigger", "dense_window"}},
    {"events", {"precursors", "states", "rule", "threshold", "recovery", "window", "cell", "significance", "noise_cells", "min_sliding"}},
    {"render", {"views", "interval", "every", "size", "fps", "crf", "preset", "movie", "frames", "hud", "legend", "zoom", "range", "on",
                "pretrigger_frames", "threads"}},
};

// [packing] keys by scene type: a biaxial scene's random packing, a periodic scene's file.
// The periodic scene's n .. ly are derived from the file: sceneToToml writes them so that a
// run file's scene describes its packing without the file (resume restores the disks from
// the checkpoint); loadScene checks them against the file when it reads it.
const std::set<std::string> kBiaxialPackingKeys = {"n", "r_min", "r_max", "density", "v_init", "box"};
const std::vector<std::string> kPeriodicDerivedKeys = {"n", "r_min", "r_max", "density", "x_lo", "y_lo", "lx", "ly"};

// The views the renderer knows (its registry, render/views/list.h), so that a scene is checked
// before it runs.
std::vector<std::string> viewNameList() {
    std::vector<std::string> names;
    for (render::View v : render::kAllViews) names.emplace_back(render::viewName(v));
    return names;
}

// The app's own keys ([output] trigger windows, [render]); the model's keys take the engine's
// rules (params_check.h), the one place of their ranges.
auto nonNegative = [](Real v) { return v >= 0 ? std::string() : std::string(">= 0"); };
auto anyReal = [](Real) { return std::string(); };

std::function<std::string(Real)> rule(const char* sec, const char* key) {
    return [sec, key](Real v) { return allowedValue(sec, key, v); };
}
std::function<std::string(std::int64_t)> intRule(const char* sec, const char* key) {
    return [sec, key](std::int64_t v) { return allowedValue(sec, key, static_cast<double>(v)); };
}
// A rule between keys (params_check.h), its ModelError as the reader's error.
template <class F>
void checked(const SceneReader& r, F&& check) {
    try {
        check();
    } catch (const ModelError& e) {
        r.error(e.section(), e.key(), e.detail());
    }
}

void readOutputAndEvents(const SceneReader& r, SceneParams& p) {
    auto& o = p.output;
    r.words("output", "series", o.series, {});
    try {
        needsOfColumns(o.series);
    } catch (const std::invalid_argument& e) {
        r.error("output", "series", e.what());
    }
    const Real si = o.sample_interval;
    // 0 (or absent) = derived from sample_interval.
    r.real("output", "dense_interval", o.dense_interval, [si](Real v) { return allowedDenseInterval(v, si); });
    o.dense_interval = denseInterval(o); // 0 = derived
    r.real("output", "dense_snapshot_interval", o.dense_snapshot_interval, nonNegative);
    if (o.dense_snapshot_interval <= 0) o.dense_snapshot_interval = 5 * si;
    r.real("output", "pretrigger", o.pretrigger, nonNegative);
    if (o.pretrigger <= 0) o.pretrigger = 50 * si;
    r.real("output", "dense_window", o.dense_window, nonNegative);
    if (o.dense_window <= 0) o.dense_window = 50 * si;
    auto& e = p.events;
    e.precursors = r.boolean("events", "precursors", p.type == SceneType::Biaxial);
    e.states = r.boolean("events", "states", true);
    e.rule = r.word("events", "rule", "averaged", {"averaged", "paper"}) == "paper" ? PrecursorRule::Paper
                                                                                   : PrecursorRule::Averaged;
    // The precursor rule's ranges are the engine's (params_check.cpp), the detector's own.
    // (A plain variable, not a structured binding, is captured: clang 14 cannot capture those.)
    for (const auto& entry : {std::pair{"threshold", &PrecursorParams::threshold}, std::pair{"recovery", &PrecursorParams::recovery},
                              std::pair{"window", &PrecursorParams::window}, std::pair{"cell", &PrecursorParams::cell},
                              std::pair{"significance", &PrecursorParams::significance},
                              std::pair{"noise_cells", &PrecursorParams::noise_cells},
                              std::pair{"min_sliding", &PrecursorParams::min_sliding}}) {
        const char* key = entry.first;
        r.real("events", key, e.*entry.second, [key](Real v) { return allowedValue("events", key, v); });
    }
    if (e.precursors && p.type != SceneType::Biaxial)
        r.error("events", "precursors", "= true needs a biaxial scene (precursors are detected during loading)");
}

// A periodic scene: the packing file and what was derived from it, the box's deformation.
void readPeriodic(const SceneReader& r, const toml::table& root, const std::string& origin, SceneParams& p) {
    for (const char* s : {"walls", "prepare", "load"})
        if (root.get(s))
            throw SceneError(fmt::format("{}: [{}] belongs to biaxial scenes, this scene has type = \"periodic\" "
                                         "(a periodic box has no walls and no preparation)", origin, s));
    if (root.get("particles"))
        throw SceneError(fmt::format("{}: [particles] belongs to free scenes, this scene has type = \"periodic\" "
                                     "(its disks come from [packing] file)", origin));
    for (const char* k : {"v_init", "box"})
        if (r.has("packing", k))
            r.error("packing", k, "belongs to biaxial scenes (a random packing), this scene has type = \"periodic\"");
    auto& q = p.periodic;
    p.packing_file = r.word("packing", "file", "", {}, /*required=*/true);
    // No control characters, as in scene.name: the run file's TOML must hold the path.
    if (p.packing_file.empty() || std::any_of(p.packing_file.begin(), p.packing_file.end(), [](char c) {
            return static_cast<unsigned char>(c) < 0x20 || c == 0x7F;
        }))
        r.error("packing", "file", fmt::format("= \"{}\" is not allowed: expected the path of a packing file (without "
                                               "control characters)", p.packing_file));
    p.packing_format = r.word("packing", "format", "lammps", {"lammps"});
    // The derived keys: all or none.
    std::vector<std::string> given, missing;
    for (const auto& k : kPeriodicDerivedKeys) (r.has("packing", k) ? given : missing).push_back(k);
    if (!given.empty() && !missing.empty())
        r.error("packing", missing.front(),
                fmt::format("missing: the keys derived from the packing file ({}) come all together (as the resolved "
                            "scene of a run file has them) or not at all (they are read from the file)",
                            fmt::join(kPeriodicDerivedKeys, ", ")));
    if (!given.empty()) {
        auto& k = p.packing;
        std::int64_t n = 0;
        r.integer("packing", "n", n, intRule("packing", "n"));
        k.n = static_cast<int>(n);
        r.real("packing", "r_min", k.r_min, rule("packing", "r_min"));
        r.real("packing", "r_max", k.r_max, rule("packing", "r_max"));
        checked(r, [&] { checkRadii(k); });
        r.real("packing", "density", k.density, rule("packing", "density"));
        r.real("packing", "x_lo", q.x_lo, anyReal);
        r.real("packing", "y_lo", q.y_lo, anyReal);
        r.real("packing", "lx", q.lx, rule("packing", "lx"));
        r.real("packing", "ly", q.ly, rule("packing", "ly"));
    } else {
        p.packing.n = 0; // not known until the file is read
        p.packing.r_min = p.packing.r_max = 0;
    }
    p.particles.density = p.packing.density;
    r.real("deform", "erate_y", q.erate_y, anyReal);
}

// [run] of free and periodic scenes: duration, or steps (duration = steps * dt).
void readRun(const SceneReader& r, SceneParams& p) {
    const bool has_steps = r.has("run", "steps");
    if (has_steps && r.has("run", "duration"))
        r.error("run", "steps", "and [run] duration are both given: give one (steps means duration = steps * dt)");
    if (!has_steps) {
        r.real("run", "duration", p.duration, rule("run", "duration"), /*required=*/true);
    } else {
        std::int64_t steps = 0;
        r.integer("run", "steps", steps, [](std::int64_t v) { return v >= 1 && v <= 1'000'000'000'000 ? "" : "in 1 .. 1e12"; });
        const Real dt = timeStep(p);
        if (!(dt > 0) || !std::isfinite(dt))
            r.error("run", "steps", "needs the time step, which is not known here (the packing file has not been "
                                    "read): give [run] duration or [integrator] dt");
        p.duration = static_cast<Real>(steps) * dt;
    }
    if (p.type == SceneType::Periodic && p.periodic.erate_y * p.duration <= -1)
        r.error("deform", "erate_y", fmt::format("= {} is out of range: the box height would reach 0 at t = {:.6g}, "
                                                 "before the end of the run (t = {:.6g})",
                                                 p.periodic.erate_y, -1 / p.periodic.erate_y, p.duration));
}

void readRender(const SceneReader& r, SceneParams& p) {
    auto& q = p.render;
    r.words("render", "views", q.views, viewNameList());
    r.real("render", "interval", q.interval, nonNegative);
    r.integer("render", "every", q.every, [](std::int64_t v) { return v >= 0 ? "" : ">= 0 (0 = use interval)"; });
    const toml::node* size = r.node("render", "size");
    if (size) {
        const std::string v = size->is_string() ? *size->value<std::string>() : std::string();
        int w = 0, h = 0;
        char x = 0, rest = 0;
        if (std::sscanf(v.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || x != 'x' || w < 16 || h < 16 ||
            w > 8192 || h > 8192 || w % 2 || h % 2)
            r.error("render", "size", fmt::format("= {} is not allowed: expected \"WIDTHxHEIGHT\" with even sizes in "
                                                  "16 .. 8192, e.g. \"1280x720\"", showToml(*size)));
        q.width = w;
        q.height = h;
    }
    std::int64_t v = q.fps;
    r.integer("render", "fps", v, [](std::int64_t x) { return x >= 1 && x <= 240 ? "" : "in 1 .. 240"; });
    q.fps = static_cast<int>(v);
    v = q.crf;
    r.integer("render", "crf", v, [](std::int64_t x) { return x >= 0 && x <= 51 ? "" : "in 0 .. 51 (x264: 0 lossless, 23 default)"; });
    q.crf = static_cast<int>(v);
    q.preset = r.word("render", "preset", q.preset,
                      {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow"});
    q.movie = r.boolean("render", "movie", q.movie);
    q.frames = r.boolean("render", "frames", q.frames);
    q.hud = r.boolean("render", "hud", q.hud);
    q.legend = r.boolean("render", "legend", q.legend);
    r.array("render", "zoom", q.zoom, false, anyReal);
    if (!q.zoom.empty() && (q.zoom.size() != 4 || q.zoom[2] <= q.zoom[0] || q.zoom[3] <= q.zoom[1]))
        r.error("render", "zoom", "is not allowed: expected [x0, y0, x1, y1] with x1 > x0 and y1 > y0 (or leave it out)");
    r.array("render", "range", q.range, false, anyReal);
    if (!q.range.empty() && (q.range.size() != 2 || !(q.range[1] > q.range[0])))
        r.error("render", "range", "is not allowed: expected [lo, hi] with hi > lo, the colour scale of every frame "
                                   "(or leave it out: each frame's own)");
    for (const char* log_view : {"ke", "ke-nonaffine"})
        if (q.range.size() == 2 && q.range[0] <= 0 && std::find(q.views.begin(), q.views.end(), log_view) != q.views.end())
            r.error("render", "range", fmt::format("is not allowed with the {} view: its scale is logarithmic, so lo "
                                                   "must be a kinetic energy > 0 (e.g. [1e-12, 1e-6])",
                                                   log_view));
    q.on = r.word("render", "on", q.on, {"always", "loading", "precursor"});
    v = q.pretrigger_frames;
    r.integer("render", "pretrigger_frames", v, [](std::int64_t x) { return x >= 0 && x <= 10000 ? "" : "in 0 .. 10000"; });
    q.pretrigger_frames = static_cast<int>(v);
    v = q.threads;
    r.integer("render", "threads", v, [](std::int64_t x) { return x >= 1 && x <= 64 ? "" : "in 1 .. 64"; });
    q.threads = static_cast<int>(v);
    if (!q.views.empty() && q.interval <= 0 && q.every <= 0)
        r.error("render", "views", "are set but neither render.interval nor render.every is: say how often to draw");
    if (q.on == "precursor" && !p.events.precursors)
        r.error("render", "on", "= \"precursor\" needs events.precursors = true");
    if (!q.views.empty() && !q.movie && !q.frames)
        r.error("render", "views", "are set but render.movie and render.frames are both false: nothing would be written");
}

SceneParams read(const toml::table& root, const std::string& origin, const std::set<std::string>& overridden) {
    SceneReader r(root, origin, overridden);
    r.checkUnknown(kSchema);
    SceneParams p;
    const std::string type = r.word("scene", "type", "", {"biaxial", "free", "periodic"}, /*required=*/true);
    p.type = type == "free" ? SceneType::Free : type == "periodic" ? SceneType::Periodic : SceneType::Biaxial;
    p.name = r.word("scene", "name", type, {});
    // The name makes the file name runs/<name>.h5. No control characters: they have no place
    // there, and toml++ 3.3 writes a string holding a newline and ''' as a multi-line
    // literal string that does not parse back (the run file's scene text).
    const bool control = std::any_of(p.name.begin(), p.name.end(), [](char c) {
        return static_cast<unsigned char>(c) < 0x20 || c == 0x7F;
    });
    if (p.name.empty() || p.name.find('/') != std::string::npos || control)
        r.error("scene", "name",
                fmt::format("= \"{}\" is not allowed: a non-empty name without '/' or control characters", p.name));
    std::int64_t seed = 1;
    r.integer("scene", "seed", seed, [](std::int64_t v) { return v >= 0 ? "" : ">= 0"; });
    p.seed = static_cast<unsigned long long>(seed);

    if (p.type == SceneType::Biaxial) {
        for (const char* s : {"particles", "run"})
            if (root.get(s))
                throw SceneError(fmt::format("{}: [{}] belongs to free scenes, this scene has type = \"biaxial\"", origin, s));
        if (root.get("deform"))
            throw SceneError(fmt::format("{}: [deform] belongs to periodic scenes, this scene has type = \"biaxial\"", origin));
        if (const toml::node* pk = root.get("packing"); pk && pk->is_table())
            for (const auto& [key, _] : *pk->as_table())
                if (!kBiaxialPackingKeys.count(std::string(key.str())))
                    r.error("packing", std::string(key.str()),
                            "belongs to periodic scenes (a packing read from a file), this scene has type = \"biaxial\"");
        std::int64_t n = 0;
        r.integer("packing", "n", n, intRule("packing", "n"), /*required=*/true);
        p.packing.n = static_cast<int>(n);
        r.real("packing", "r_min", p.packing.r_min, rule("packing", "r_min"));
        r.real("packing", "r_max", p.packing.r_max, rule("packing", "r_max"));
        deriveRadii(p.packing);
        checked(r, [&] { checkRadii(p.packing); });
        r.real("packing", "density", p.packing.density, rule("packing", "density"));
        r.real("packing", "v_init", p.packing.v_init, rule("packing", "v_init"));
        r.real("packing", "box", p.packing.box, rule("packing", "box"));
        r.real("walls", "mass", p.walls.mass, rule("walls", "mass"));
        r.real("walls", "f0", p.walls.f0, rule("walls", "f0"));
        p.prepare.method = r.word("prepare", "method", "dynamic", {"dynamic", "fire"}) == "fire" ? PrepareMethod::Fire
                                                                                              : PrepareMethod::Dynamic;
        r.real("prepare", "fire_time", p.prepare.fire_time, rule("prepare", "fire_time"));
        r.real("prepare", "fire_ekin", p.prepare.fire_ekin, rule("prepare", "fire_ekin"));
        r.real("prepare", "fire_alpha", p.prepare.fire_alpha, rule("prepare", "fire_alpha"));
        r.real("prepare", "fire_f_alpha", p.prepare.fire_f_alpha, rule("prepare", "fire_f_alpha"));
        std::int64_t n_min = p.prepare.fire_n_min;
        r.integer("prepare", "fire_n_min", n_min, intRule("prepare", "fire_n_min"));
        p.prepare.fire_n_min = static_cast<int>(n_min);
        r.real("prepare", "global_damping_time", p.prepare.global_damping_time, rule("prepare", "global_damping_time"));
        r.real("prepare", "particle_damping_time", p.prepare.particle_damping_time, rule("prepare", "particle_damping_time"));
        r.real("prepare", "global_damping", p.prepare.global_damping, rule("prepare", "global_damping"));
        r.real("prepare", "particle_damping", p.prepare.particle_damping, rule("prepare", "particle_damping"));
        r.real("load", "alpha", p.load.alpha, rule("load", "alpha"));
        r.real("load", "ramp_time", p.load.ramp_time, rule("load", "ramp_time"));
        r.real("load", "stop_strain", p.load.stop_strain, rule("load", "stop_strain"));
        r.real("load", "failure_strain", p.load.failure_strain, rule("load", "failure_strain"));
        r.real("load", "max_time", p.load.max_time, rule("load", "max_time"));
    } else if (p.type == SceneType::Periodic) {
        readPeriodic(r, root, origin, p);
    } else {
        for (const char* s : {"packing", "walls", "prepare", "load"})
            if (root.get(s))
                throw SceneError(fmt::format("{}: [{}] belongs to biaxial scenes, this scene has type = \"free\"", origin, s));
        if (root.get("deform"))
            throw SceneError(fmt::format("{}: [deform] belongs to periodic scenes, this scene has type = \"free\"", origin));
        auto& q = p.particles;
        r.array("particles", "x", q.x, true, anyReal);
        r.array("particles", "y", q.y, true, anyReal);
        r.array("particles", "r", q.r, true, rule("particles", "r"));
        r.array("particles", "vx", q.vx, false, anyReal);
        r.array("particles", "vy", q.vy, false, anyReal);
        r.array("particles", "omega", q.omega, false, anyReal);
        r.real("particles", "density", q.density, rule("particles", "density"));
        if (q.x.empty()) r.error("particles", "x", "is empty: a free scene needs at least one disk");
        const std::size_t n = q.x.size();
        const std::pair<const char*, const std::vector<Real>*> arrays[] = {
            {"y", &q.y}, {"r", &q.r}, {"vx", &q.vx}, {"vy", &q.vy}, {"omega", &q.omega}};
        for (const auto& [name, a] : arrays) {
            const bool optional = std::string(name) != "y" && std::string(name) != "r";
            if (optional && a->empty()) continue;
            if (a->size() != n)
                r.error("particles", name, fmt::format("has {} elements but [particles] x has {}: arrays must have equal length",
                                                       a->size(), n));
        }
        for (std::size_t a = 0; a < n; ++a)
            for (std::size_t b = a + 1; b < n; ++b) {
                const Real d = std::hypot(q.x[a] - q.x[b], q.y[a] - q.y[b]);
                if (d < q.r[a] + q.r[b])
                    r.error("particles", "x", fmt::format("disks {} and {} overlap (distance {}, radii {} + {}): "
                                                          "free scenes must start without overlap", a, b, d, q.r[a], q.r[b]));
            }
    }
    r.real("contact", "kn", p.contact.kn, rule("contact", "kn"));
    p.contact.kt = p.contact.kn;
    r.real("contact", "kt", p.contact.kt, rule("contact", "kt"));
    r.real("contact", "gamma_n", p.contact.gamma_n, rule("contact", "gamma_n"));
    p.contact.gamma_t = p.contact.gamma_n;
    r.real("contact", "gamma_t", p.contact.gamma_t, rule("contact", "gamma_t"));
    r.real("contact", "mu", p.contact.mu, rule("contact", "mu"));
    {
        const std::string scheme = r.word("integrator", "scheme", "verlet", {"verlet", "euler", "gear"});
        p.integrator.scheme = scheme == "euler" ? Scheme::Euler : scheme == "gear" ? Scheme::Gear : Scheme::Verlet;
        // Measured (bench/stability_limits.sh, docs/stability.md): Gear's corrector makes
        // frictional contacts chatter between sticking and sliding (98 % of the contacts of the
        // paper's disks slide at t_c/50, against 0.5 % with Verlet), at every step tried, so a
        // frictional Gear run is refused rather than run to a wrong answer.
        checked(r, [&] { checkSchemeFriction(p.integrator, p.contact); });
    }
    r.real("integrator", "steps_per_contact", p.integrator.steps_per_contact, rule("integrator", "steps_per_contact"));
    r.real("integrator", "dt", p.integrator.dt, rule("integrator", "dt"));
    std::int64_t threads = p.integrator.threads;
    r.integer("integrator", "threads", threads, intRule("integrator", "threads"));
    p.integrator.threads = static_cast<int>(threads);
    p.integrator.precision = r.word("integrator", "precision", "double", {"double", "float"}) == "float"
                                 ? Precision::Float
                                 : Precision::Double;
    if (p.type != SceneType::Biaxial) readRun(r, p);
    r.real("neighbor", "skin", p.neighbor.skin, rule("neighbor", "skin"));
    p.neighbor.adaptive = r.boolean("neighbor", "adaptive", p.neighbor.adaptive);
    r.real("checks", "max_overlap", p.checks.max_overlap, rule("checks", "max_overlap"));
    r.real("checks", "energy_tolerance", p.checks.energy_tolerance, rule("checks", "energy_tolerance"));
    std::int64_t interval = p.checks.interval;
    r.integer("checks", "interval", interval, intRule("checks", "interval"));
    p.checks.interval = static_cast<int>(interval);
    r.real("output", "sample_interval", p.output.sample_interval, rule("output", "sample_interval"));
    r.real("output", "snapshot_interval", p.output.snapshot_interval, rule("output", "snapshot_interval"));
    readOutputAndEvents(r, p);
    readRender(r, p);
    checked(r, [&] { validate(static_cast<const Model&>(p)); }); // each key was checked as read: a safety net
    // A time step at or beyond a stability limit of velocity Verlet (engine/stability.h)
    // would go unstable as soon as that mode is excited: refused. Closer to a limit than the
    // packing's own margin, the run starts and the checks stop it (docs/stability.md).
    const TimeStepChoice choice = chooseTimeStep(p);
    if (const int k = violatedLimit(choice); k >= 0 && std::isfinite(choice.dt)) {
        const StabilityLimit& l = choice.limits[static_cast<std::size_t>(k)];
        const bool unstable = !(choice.dt < l.h);
        const std::string limit =
            unstable ? fmt::format("the stability limit of velocity Verlet for the {}", l.what)
                     : fmt::format("the largest step at which the {} does not chatter ({} of the step where its mode "
                                   "starts to alternate in sign; its stability limit is {:.6g}; past this one the Coulomb "
                                   "cap turns the flips of its dashpot into sliding)",
                                   l.what, kChatterMargin, l.h);
        if (choice.given)
            r.error("integrator", "dt",
                    fmt::format("= {} is at or beyond {}: dt must be < {:.6g} (docs/stability.md)", p.integrator.dt,
                                limit, l.h_accept));
        const Real spc = p.integrator.steps_per_contact;
        r.error("integrator", "steps_per_contact",
                fmt::format("= {} gives dt = {:.6g}, at or beyond {} (dt must be < {:.6g}): steps_per_contact must be "
                            "> {:.4g} (docs/stability.md)",
                            spc, choice.dt, limit, l.h_accept, spc * choice.dt / l.h_accept));
    }
    return p;
}

// UTF-8 as TOML requires of every string: no overlong forms, surrogates or code points
// past U+10FFFF. toml++ checks this when it parses a file, not when a string is inserted.
bool validUtf8(std::string_view s) {
    std::size_t k = 0;
    while (k < s.size()) {
        const auto c = static_cast<unsigned char>(s[k]);
        int len = 0;
        char32_t cp = 0, min = 0;
        if (c < 0x80) {
            ++k;
            continue;
        } else if ((c & 0xE0) == 0xC0) {
            len = 2, cp = c & 0x1F, min = 0x80;
        } else if ((c & 0xF0) == 0xE0) {
            len = 3, cp = c & 0x0F, min = 0x800;
        } else if ((c & 0xF8) == 0xF0) {
            len = 4, cp = c & 0x07, min = 0x10000;
        } else {
            return false;
        }
        if (k + len > s.size()) return false;
        for (int b = 1; b < len; ++b) {
            const auto d = static_cast<unsigned char>(s[k + b]);
            if ((d & 0xC0) != 0x80) return false;
            cp = (cp << 6) | (d & 0x3F);
        }
        if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
        k += len;
    }
    return true;
}

} // namespace

Override parseOverride(const std::string& text) {
    const auto eq = text.find('=');
    const auto dot = text.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq)
        throw SceneError(fmt::format("--set {}: expected section.key=value (for example --set contact.mu=0.3)", text));
    return {text.substr(0, dot), text.substr(dot + 1, eq - dot - 1), text.substr(eq + 1)};
}

namespace {

// The TOML of a scene with the overrides applied; `overridden` collects "section.key".
toml::table parseRoot(const std::string& text, const std::string& origin, const std::vector<Override>& overrides,
                      std::set<std::string>& overridden) {
    toml::table root;
    try {
        root = toml::parse(text, origin);
    } catch (const toml::parse_error& e) {
        const auto& b = e.source().begin;
        throw SceneError(fmt::format("{}:{}:{}: TOML syntax error: {}", origin, b.line, b.column, e.description()));
    }
    for (const Override& o : overrides) {
        toml::table value;
        try {
            value = toml::parse("v = " + o.value);
        } catch (const toml::parse_error&) {
            // A bare word: take it as a string. It must be text that the TOML of the run
            // file can hold, or the scene would not read back the same (resume).
            if (!validUtf8(o.value))
                throw SceneError(fmt::format("--set {}.{}: the value is neither TOML nor a bare word of UTF-8 text",
                                             o.section, o.key));
            value.insert_or_assign("v", o.value);
        }
        toml::node* sec = root.get(o.section);
        if (!sec) {
            root.insert_or_assign(o.section, toml::table{});
            sec = root.get(o.section);
        }
        if (!sec->is_table()) throw SceneError(fmt::format("--set {}.{}: [{}] is not a table", o.section, o.key, o.section));
        sec->as_table()->insert_or_assign(o.key, *value.get("v"));
        overridden.insert(o.section + "." + o.key);
    }
    return root;
}

// A periodic scene's packing file: read, its path made absolute (a relative path is taken
// from the scene file's directory, or from the working directory when it comes from --set),
// and what is derived from it put into [packing] (checked against what the scene says
// where it says it already: the resolved scene of a run file). Returns the disks.
ParticleSpec loadPackingFile(toml::table& root, const std::string& path, const std::set<std::string>& overridden) {
    namespace fs = std::filesystem;
    const toml::node* type = root.get("scene") && root.get("scene")->is_table() ? root["scene"]["type"].node() : nullptr;
    if (!type || type->value<std::string>() != std::optional<std::string>("periodic")) return {};
    toml::node* pk = root.get("packing");
    if (!pk || !pk->is_table()) return {}; // read() names what is missing
    toml::table& t = *pk->as_table();
    const toml::node* file = t.get("file");
    if (!file || !file->is_string() || file->value<std::string>()->empty()) return {};
    const toml::node* format = t.get("format");
    if (format && format->value<std::string>() != std::optional<std::string>("lammps")) return {};
    const bool from_set = overridden.count("packing.file") > 0;
    const std::string where = from_set ? std::string("--set packing.file") : fmt::format("{}: [packing] file", path);
    fs::path f = *file->value<std::string>();
    if (f.is_relative() && !from_set) f = fs::path(path).parent_path() / f;
    std::error_code ec;
    fs::path abs = fs::absolute(f, ec);
    if (ec) abs = f;
    abs = abs.lexically_normal();
    LammpsData d;
    try {
        d = readLammpsData(abs.string());
    } catch (const LammpsDataError& e) {
        throw SceneError(fmt::format("{} = \"{}\": {}", where, *file->value<std::string>(), e.what()));
    }
    Real r_min = d.particles.r.front(), r_max = r_min;
    for (Real v : d.particles.r) r_min = std::min(r_min, v), r_max = std::max(r_max, v);
    const std::pair<const char*, double> derived[] = {
        {"r_min", r_min}, {"r_max", r_max}, {"density", d.particles.density}, {"x_lo", d.x_lo},
        {"y_lo", d.y_lo}, {"lx", d.lx()},   {"ly", d.ly()}};
    const auto n = static_cast<std::int64_t>(d.ids.size());
    auto differs = [&](const char* key, const std::string& given, const std::string& found) {
        throw SceneError(fmt::format("{}: [packing] {} = {}, but {} has {}: the packing file is not the one this "
                                     "scene was resolved with (leave out [packing] {} to take the file as it is)",
                                     overridden.count(std::string("packing.") + key) ? "--set" : path, key, given,
                                     abs.string(), found, fmt::join(kPeriodicDerivedKeys, ", ")));
    };
    if (const toml::node* v = t.get("n"); v && v->is_integer() && *v->value<std::int64_t>() != n)
        differs("n", fmt::format("{}", *v->value<std::int64_t>()), fmt::format("{} disks", n));
    for (const auto& [key, value] : derived)
        if (const toml::node* v = t.get(key); v && (v->is_floating_point() || v->is_integer()) &&
                                               *v->value<double>() != value)
            differs(key, fmt::format("{}", *v->value<double>()), fmt::format("{}", value));
    t.insert_or_assign("file", abs.string());
    t.insert_or_assign("n", n);
    for (const auto& [key, value] : derived) t.insert_or_assign(key, value);
    return std::move(d.particles);
}

} // namespace

SceneParams parseScene(const std::string& text, const std::string& origin, const std::vector<Override>& overrides) {
    std::set<std::string> overridden;
    const toml::table root = parseRoot(text, origin, overrides, overridden);
    return read(root, origin, overridden);
}

SceneParams parseStoredScene(const std::string& text, const std::string& origin, const std::vector<Override>& overrides) {
    std::set<std::string> overridden;
    const toml::table root = parseRoot(text, origin, overrides, overridden);
    SceneParams p = read(root, origin, overridden);
    if (!root["neighbor"]["adaptive"]) p.neighbor.adaptive = false;
    return p;
}

bool isSceneKey(const std::string& section, const std::string& key) {
    const auto it = kSchema.find(section);
    return it != kSchema.end() && it->second.count(key) > 0;
}

SceneParams loadScene(const std::string& path, const std::vector<Override>& overrides) {
    std::ifstream in(path);
    if (!in) throw SceneError(fmt::format("{}: cannot open the scene file", path));
    std::stringstream ss;
    ss << in.rdbuf();
    std::set<std::string> overridden;
    toml::table root = parseRoot(ss.str(), path, overrides, overridden);
    ParticleSpec disks = loadPackingFile(root, path, overridden);
    SceneParams p = read(root, path, overridden);
    if (p.type == SceneType::Periodic) {
        p.particles = std::move(disks);
        try {
            validate(static_cast<const Model&>(p)); // the disks of the packing file, as Simulation will check them
        } catch (const ModelError& e) {
            throw SceneError(fmt::format("{}: [packing] file: {}", path, e.what()));
        }
    }
    return p;
}

std::vector<std::string> sceneWarnings(const SceneParams& p) {
    std::vector<std::string> w;
    const TimeStepChoice c = chooseTimeStep(p);
    const Real dt = c.dt;
    if (c.closest >= 0 && c.closest_ratio > 0.3) // 0.25 exactly where a limit sets dt at 50 steps
        w.push_back(fmt::format("warning: dt = {:.4g} is {:.3g} of the stability limit h = {:.4g} of the {} "
                                "(velocity Verlet is unstable at dt/h = 1, and a packing sooner; docs/stability.md)",
                                dt, c.closest_ratio, c.limits[static_cast<std::size_t>(c.closest)].h,
                                c.limits[static_cast<std::size_t>(c.closest)].what));
    else if (c.t_c / dt < 10)
        w.push_back(fmt::format("warning: dt = {:.4g} is t_c/{:.3g} for the lightest pair (t_c = {:.4g}); "
                                "t_c/20 or less is needed to be accurate",
                                dt, c.t_c / dt, c.t_c));
    // Measured (bench/stability_limits.sh, docs/stability.md): Gear fails the overdamped pair
    // at any step tried (with friction it is refused above).
    if (p.integrator.scheme == Scheme::Gear && p.contact.gamma_n > 0)
        w.push_back("warning: integrator.scheme = \"gear\" with dashpots: its corrector is unstable for strong "
                    "damping (the overdamped pair fails at every step tried) and first order in the damped "
                    "restitution; use it for elastic checks (docs/stability.md)");
    if (p.type == SceneType::Biaxial && p.output.sample_interval < dt)
        w.push_back(fmt::format("warning: output.sample_interval = {} is shorter than dt = {:.4g}: a row every step",
                                p.output.sample_interval, dt));
    return w;
}

} // namespace gs
