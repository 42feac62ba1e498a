// One case of the trade study, run in a child process (`grainscope tradeoff --case ID`):
// the runs it needs and the figures measured from them, into DIR/cases/ID.json (written
// to a temporary name and renamed, so that a file there is always complete).
#include "runfile/checkpoint.h"
#include "commands/commands.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"
#include "engine/setup.h"
#include "engine/simulation.h"
#include "tradeoff.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace gs::tradeoff {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec) + double(u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_stime.tv_usec);
}

std::vector<Override> overridesOf(const std::vector<std::string>& sets) {
    std::vector<Override> out;
    for (const auto& s : sets) out.push_back(parseOverride(s));
    return out;
}

// The value of `key` in a list of section.key=value overrides, or "".
std::string valueOf(const std::vector<std::string>& sets, const std::string& key) {
    std::string v;
    for (const auto& s : sets)
        if (s.rfind(key + "=", 0) == 0) v = s.substr(key.size() + 1);
    return v;
}

// The last line of the case's log that says what went wrong (the child's stderr).
std::string failureLine(const std::string& log) {
    std::fflush(stderr);
    std::ifstream in(log);
    std::string line, numerical, last;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        last = line;
        if (line.find("numerical failure") != std::string::npos) numerical = line;
    }
    return numerical.empty() ? last : numerical;
}

json summaryOf(const std::string& path) { return json::parse(runSummary(path, /*json=*/true)); }

double num(const json& j, const char* key) {
    auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : std::nan("");
}

} // namespace

HeadOn runHeadOn(Simulation& sim) {
    const auto& q0 = sim.state().particles;
    const Model& p = sim.params();
    const Real rs = q0.r[0] + q0.r[1], v0 = std::abs(q0.vx[0] - q0.vx[1]);
    const Real kn = p.contact.kn, gamma = p.contact.gamma_n;
    auto gapAndForce = [&](Real& delta, Real& f) {
        const auto& q = sim.state().particles;
        const Index a = q.id[0] == 0 ? 0 : 1, b = 1 - a;
        delta = rs - (q.x[b] - q.x[a]);
        f = kn * delta + gamma * (q.vx[a] - q.vx[b]); // approach speed along the line of centres
    };
    Real d0, f0, t_start = -1, t_end = -1;
    gapAndForce(d0, f0);
    while (!sim.done()) {
        const Real t0 = sim.state().time;
        sim.step();
        const Real t1 = sim.state().time;
        Real d1, f1;
        gapAndForce(d1, f1);
        if (t_start < 0 && d0 <= 0 && d1 > 0) t_start = t0 + (t1 - t0) * (-d0) / (d1 - d0);
        if (t_start >= 0 && t_end < 0 && f0 > 0 && f1 <= 0) t_end = t0 + (t1 - t0) * f0 / (f0 - f1);
        d0 = d1;
        f0 = f1;
    }
    const auto& q = sim.state().particles;
    const Index a = q.id[0] == 0 ? 0 : 1, b = 1 - a;
    return {(q.vx[b] - q.vx[a]) / v0, t_end - t_start};
}

namespace {

// Head-on collision of the scene's two disks (runHeadOn): restitution and contact duration
// against the exact clamped spring-dashpot.
json pairCase(const Study& s, const Setting& set) {
    // Head on, the tangential force stays zero: friction off changes nothing but lets Gear run
    // (the reader refuses it with friction).
    std::vector<Override> sets = overridesOf(set.sets);
    sets.push_back(parseOverride("contact.mu=0"));
    SceneParams p = loadScene(s.scenes + "/pair_head_on.toml", sets);
    p.integrator.threads = 1;
    Simulation sim(p, makeInitialState(p));
    const auto& q0 = sim.state().particles;
    const Real m = q0.mass[0];
    const Real kn = p.contact.kn, gamma = p.contact.gamma_n, m_eff = m / 2;
    const HeadOn h = runHeadOn(sim);
    const Real e = h.restitution;
    // Exact: F = 0 where tan(w t) = -2 beta w / (w0^2 - 2 beta^2), w t in (pi/2, pi].
    const Real w0 = std::sqrt(kn / m_eff), beta = gamma / (2 * m_eff), w = std::sqrt(w0 * w0 - beta * beta);
    const Real wt = kPi - std::atan2(2 * beta * w, w0 * w0 - 2 * beta * beta);
    const Real t_exact = wt / w;
    const Real e_exact = -std::exp(-beta * t_exact) * (std::cos(wt) - beta / w * std::sin(wt));
    return {{"restitution", e},
            {"restitution_exact", e_exact},
            {"restitution_error", std::abs(e - e_exact) / e_exact},
            {"duration", h.duration},
            {"duration_exact", t_exact},
            {"duration_error", std::abs(h.duration - t_exact) / t_exact},
            {"dt", sim.dt()},
            {"steps", sim.state().step}};
}

// Elastic frictionless free gas (gamma = 0, mu = 0): the largest and the final relative error
// of the total energy.
json gasCase(const Study& s, const Setting& set) {
    std::vector<Override> sets = overridesOf(set.sets);
    sets.push_back(parseOverride("contact.mu=0")); // a frictionless gas (Gear is refused with friction)
    SceneParams p = loadScene(s.scenes + "/pair_head_on.toml", sets); // the integrator settings
    const int n = s.quick ? 200 : 600;
    const Real box = s.quick ? 0.3 : 0.5, r = 0.01;
    Random rng(21);
    p.particles = {};
    p.particles.density = 1;
    int tries = 0;
    while (static_cast<int>(p.particles.x.size()) < n && tries++ < 1000000) {
        const Real x = rng.uniform(0, box), y = rng.uniform(0, box), ri = r * rng.uniform(0.7, 1.0);
        bool ok = true;
        for (std::size_t k = 0; k < p.particles.x.size() && ok; ++k)
            ok = std::hypot(x - p.particles.x[k], y - p.particles.y[k]) >= ri + p.particles.r[k];
        if (!ok) continue;
        p.particles.x.push_back(x);
        p.particles.y.push_back(y);
        p.particles.r.push_back(ri);
        p.particles.vx.push_back(rng.uniform(-1, 1));
        p.particles.vy.push_back(rng.uniform(-1, 1));
        p.particles.omega.push_back(rng.uniform(-1, 1) / r);
    }
    p.name = "tradeoff_gas";
    p.contact.gamma_n = p.contact.gamma_t = 0;
    p.contact.mu = 0;
    p.duration = s.quick ? 0.2 : 1.0;
    p.integrator.threads = 1;
    p.checks.interval = 0;
    Simulation sim(p, makeInitialState(p));
    const Real e0 = sim.state().energy0;
    Real worst = 0, last = 0;
    while (!sim.done()) {
        sim.step();
        if (sim.state().step % 10 == 0 || sim.done()) {
            last = (sim.kineticEnergy() + sim.elasticEnergy() - e0) / e0;
            worst = std::max(worst, std::abs(last));
        }
    }
    return {{"energy_error_max", worst},
            {"energy_drift", last},
            {"disks", p.particles.x.size()},
            {"collisions", sim.state().transitions[kOC] + sim.state().transitions[kOS]},
            {"steps", sim.state().step}};
}

} // namespace

int runCase(const Study& s, const Case& c, const std::string& dir) {
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpuSeconds();
    const Setting& set = s.settings[c.setting];
    const std::string log = dir + "/logs/" + c.id + ".log";
    json out = {{"id", c.id}, {"setting", set.id}, {"knob", set.knob}, {"value", set.value}, {"seed", c.seed}, {"n", set.n}};
    std::string status = "ok";
    json m;
    try {
        switch (c.kind) {
        case Kind::Pair:
            out["kind"] = "pair";
            m = pairCase(s, set);
            break;
        case Kind::Gas:
            out["kind"] = "gas";
            m = gasCase(s, set);
            break;
        case Kind::Lammps: {
            out["kind"] = "lammps";
            const double spc = std::stod(valueOf(set.sets, "integrator.steps_per_contact"));
            RunOptions ro;
            ro.scene = s.scenes + "/lammps_compression.toml";
            ro.output = dir + "/runs/" + c.id + ".h5";
            ro.force = ro.quiet = true;
            ro.sets = {fmt::format("integrator.dt={:.17g}", s.lammps_dt * 50 / spc),
                       fmt::format("run.steps={}", std::lround(double(s.lammps_steps) * spc / 50)),
                       "integrator.threads=1", "integrator.scheme=" + valueOf(set.sets, "integrator.scheme"),
                       "integrator.precision=" + valueOf(set.sets, "integrator.precision")};
            const int code = runCommand(ro);
            if (code == kExitInterrupted) return code; // no result: the case runs again next time
            if (code != 0) status = "failed: " + failureLine(log);
            if (code == 0 || code == 1) {
                const json j = summaryOf(ro.output);
                // The energy check is off in a deforming periodic box: an integration that goes
                // unstable shows as kinetic energy growing (the slow compression itself leaves
                // it near its start: 0.64 times it at the end at t_c/50).
                std::vector<double> ek;
                {
                    ek = RunFileReader(ro.output).requiredColumn(layout::series::kEkin);
                }
                const double e0 = ek.empty() ? std::nan("") : ek.front(), e1 = ek.empty() ? std::nan("") : ek.back();
                m = {{"pressure_end", num(j, "pressure_end")}, {"steps", num(j, "steps")}, {"ekin_start", e0},
                     {"ekin_end", e1}};
                if (e1 > 5 * e0) status = fmt::format("unstable: the kinetic energy grew from {:.3g} to {:.3g}", e0, e1);
            }
            break;
        }
        case Kind::Prep: {
            out["kind"] = "prep";
            RunOptions ro;
            ro.scene = s.scenes + "/" + s.biaxial_scene;
            ro.output = dir + "/runs/" + c.id + ".h5";
            ro.force = ro.quiet = true;
            // Stops at the first step of loading (load.max_time ~ 0): the prepared packing.
            // One thread: the cases run side by side, one per core (--jobs).
            ro.sets = {fmt::format("scene.seed={}", c.seed), fmt::format("packing.n={}", set.n), "render.views=[]",
                       "integrator.threads=1",
                       "output.snapshot_interval=0", "load.max_time=1e-9",
                       std::string("prepare.method=") + (set.fire ? "fire" : "dynamic")};
            const int code = runCommand(ro);
            if (code == kExitInterrupted) return code; // no result: the case runs again next time
            if (code != 0) status = "failed: " + failureLine(log);
            if (code == 0 || code == 1) {
                const json j = summaryOf(ro.output);
                double area = 0;
                {
                    const State st = RunFileReader(ro.output).checkpoint();
                    for (Real r : st.particles.r) area += kPi * r * r;
                }
                const double lx = num(j, "lx0"), ly = num(j, "ly0");
                m = {{"pressure", num(j, "pressure_end")},
                     {"packing_fraction", area / (lx * ly)},
                     {"contacts", num(j, "contacts_prepared")},
                     {"mean_overlap_ratio", num(j, "mean_overlap_ratio_prepared")},
                     {"ekin_left", set.fire ? num(j, "ekin_after_fire") : num(j, "ekin_after_grain_damping")},
                     {"ekin_after_global_damping", num(j, "ekin_after_global_damping")},
                     {"steps", num(j, "steps")}};
            }
            break;
        }
        case Kind::Load: {
            out["kind"] = "load";
            const std::string from = dir + "/runs/" + c.after + ".h5", file = dir + "/runs/" + c.id + ".h5";
            fs::copy_file(from, file, fs::copy_options::overwrite_existing);
            ResumeOptions ro;
            ro.file = file;
            ro.quiet = true;
            // (One thread, as the preparation: the thread count may not change mid-run.)
            ro.sets = {fmt::format("load.max_time={:.17g}", s.max_time)};
            for (const auto& q : set.sets)
                if (q.rfind("prepare.", 0) != 0) ro.sets.push_back(q);
            const int code = resumeCommand(ro);
            if (code == kExitInterrupted) return code; // no result: the case runs again next time
            if (code != 0) status = "failed: " + failureLine(log);
            if (code == 0 || code == 1) {
                const json j = summaryOf(file);
                const double ff = num(j, "failure_f_over_f0");
                int before = 0;
                double first = std::nan(""), sum = 0;
                json loads = json::array();
                if (auto it = j.find("precursors"); it != j.end())
                    for (const auto& e : *it) {
                        const double f = e.value("f_over_f0", std::nan(""));
                        if (std::isfinite(ff) && !(f < ff)) continue; // those before failure
                        loads.push_back(f);
                        if (before++ == 0) first = f;
                        sum += f;
                    }
                double ttest = std::nan("");
                if (auto it = j.find("regimes"); it != j.end() && it->contains("after_max"))
                    ttest = (*it)["after_max"].value("ttest_mean", std::nan(""));
                m = {{"failure_f_over_f0", ff},
                     {"sliding_max", num(j, "sliding_max")},
                     {"sliding_max_f_over_f0", num(j, "sliding_max_f_over_f0")},
                     {"precursors", before},
                     {"first_precursor_f_over_f0", first},
                     {"mean_precursor_f_over_f0", before ? sum / before : std::nan("")},
                     {"precursor_loads", loads},
                     {"ttest_after_max", ttest},
                     {"duration_loading", num(j, "duration_loading")},
                     {"steps_total", num(j, "steps")}};
            }
            break;
        }
        }
    } catch (const std::exception& e) {
        status = std::string("failed: ") + e.what();
    }
    // NaN is not JSON: such figures are left out (null).
    for (auto it = m.begin(); it != m.end(); ++it)
        if (it->is_number_float() && !std::isfinite(it->get<double>())) *it = nullptr;
    out["status"] = status;
    out["metrics"] = m;
    out["cpu_s"] = cpuSeconds() - cpu0;
    out["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out["complete"] = true;
    const std::string path = dir + "/cases/" + c.id + ".json", tmp = path + ".tmp";
    {
        std::ofstream f(tmp);
        f << out.dump(1) << "\n";
        if (!f) {
            std::fprintf(stderr, "grainscope tradeoff: cannot write %s\n", tmp.c_str());
            return kExitNumerical;
        }
    }
    fs::rename(tmp, path);
    return status == "ok" ? kExitOk : kExitNumerical;
}

} // namespace gs::tradeoff
