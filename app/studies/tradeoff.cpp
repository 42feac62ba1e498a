// The trade study's matrix and its scheduler (child processes, progress, resume); its report is
// tradeoff_report.cpp.
#include "tradeoff.h"

#include "case_runner.h"

#include "commands/commands.h"
#include "scene/scene_file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>


namespace gs {

const char* const kTradeoffHelp = R"(
The matrix varies one knob at a time about the reference setting (verlet, double,
steps_per_contact 50, load.alpha x1, dynamic preparation, the base N):
  integrator.steps_per_contact 5 10 20 100 200; integrator.precision float;
  integrator.scheme euler gear; load.alpha x4 x16 x64; prepare.method fire;
  N 1024 4096 16384 (full; --quick 256 1024) about FIRE and load.alpha x16.
The full study runs 5 seeds of each biaxial setting but 2 of steps_per_contact 100 and 200,
3 of N 4096 and 1 of N 16384: 2 h 20 min of CPU, 75-85 minutes on two cores here (--seeds 4:
about an hour); --quick runs all at --seeds (about 1.5 minutes). Each case runs on one thread.
Biaxial cases (biaxial_small.toml; --quick: biaxial_tiny.toml) are prepared once per seed and N
with the reference settings (dynamic, or FIRE for prepare.method), and every setting loads a
copy of that packing (resume --set). Integrator settings are also measured on the head-on pair
(pair_head_on.toml, against the exact collision), an elastic free gas (energy error) and the
LAMMPS workload (lammps_compression.toml: pressure at the end; --quick a tenth of the steps).
Each case is a child process `grainscope tradeoff --case ID -o DIR`; a case whose
DIR/cases/ID.json exists is not run again (an interrupted study resumes where it stopped).
Writes DIR/tradeoff.csv, DIR/tradeoff.md and DIR/pareto.png, DIR/pareto.svg. docs/tradeoff.md.)";

namespace tradeoff {

namespace fs = std::filesystem;
using nlohmann::json;

bool caseDone(const std::string& dir, const Case& c, json* out) {
    std::ifstream f(dir + "/cases/" + c.id + ".json");
    if (!f) return false;
    try {
        json j = json::parse(f);
        if (!j.value("complete", false)) return false;
        if (out) *out = std::move(j);
        return true;
    } catch (...) {
        return false;
    }
}

std::string hms(double s) {
    const long t = std::lround(std::max(0.0, s));
    return fmt::format("{}:{:02}:{:02}", t / 3600, (t / 60) % 60, t % 60);
}


int seedsFor(const Study& s, const Setting& st) {
    if (s.quick || st.seeds <= 0) return s.seeds;
    return std::min(s.seeds, st.seeds);
}

std::string prepId(const Study& s, int setting, int seed) {
    const Setting& st = s.settings[setting];
    return fmt::format("prep-{}-n{}-s{}", st.fire ? "fire" : "dynamic", st.n, seed);
}

Setting setting(std::string id, std::string knob, std::string value, std::vector<std::string> sets, int n,
                bool integration, bool fire, double cost, int seeds = 0, std::string base = "") {
    return {std::move(id), std::move(knob), std::move(value), std::move(sets), n, integration, fire, cost, seeds,
            std::move(base)};
}

Study makeStudy(const TradeoffOptions& o) {
    Study s;
    s.quick = o.quick;
    s.scenes = o.scenes;
    s.seeds = o.seeds;
    s.biaxial_scene = o.quick ? "biaxial_tiny.toml" : "biaxial_small.toml";
    const SceneParams base = loadScene(s.scenes + "/" + s.biaxial_scene);
    s.n0 = base.packing.n;
    s.alpha0 = base.load.alpha;
    s.max_time = base.load.max_time;
    s.f0 = base.walls.f0;
    s.ramp_time = base.load.ramp_time;
    s.window = base.events.window;
    s.lammps_dt = 4.82331804587748e-06; // the scene's dt = t_c/50 (scenes/lammps_compression.toml)
    s.lammps_steps = o.quick ? 2200 : 22000;
    const std::vector<std::string> ref = {"integrator.steps_per_contact=50", "integrator.scheme=verlet",
                                          "integrator.precision=double"};
    auto with = [&](const std::string& key, const std::string& value) {
        std::vector<std::string> v;
        for (const auto& q : ref)
            if (q.rfind(key + "=", 0) != 0) v.push_back(q);
        v.push_back(key + "=" + value);
        return v;
    };
    auto add = [&](Setting st) { s.settings.push_back(std::move(st)); };
    add(setting("reference", "reference", "", ref, s.n0, true, false, 1));
    // The finer steps cost 2 and 4 times the reference: two seeds each, compared seed by seed
    // (their paired differences are a tenth of the seeds' spread, docs/tradeoff.md).
    for (int spc : {5, 10, 20, 100, 200})
        add(setting(fmt::format("spc_{}", spc), "integrator.steps_per_contact", std::to_string(spc),
             with("integrator.steps_per_contact", std::to_string(spc)), s.n0, true, false, spc / 50.0,
             spc > 50 ? 2 : 0));
    add(setting("float", "integrator.precision", "float", with("integrator.precision", "float"), s.n0, true, false, 0.8));
    add(setting("euler", "integrator.scheme", "euler", with("integrator.scheme", "euler"), s.n0, true, false, 1));
    add(setting("gear", "integrator.scheme", "gear", with("integrator.scheme", "gear"), s.n0, true, false, 1.4));
    for (int x : {4, 16, 64}) {
        std::vector<std::string> v = ref;
        v.push_back(fmt::format("load.alpha={:.17g}", s.alpha0 * x));
        add(setting(fmt::format("alpha_x{}", x), "load.alpha", fmt::format("x{} = {:.4g}", x, s.alpha0 * x), v, s.n0, false,
             false, 1.0 / x));
    }
    add(setting("fire", "prepare.method", "fire", ref, s.n0, false, true, 1));
    // N: the mass per disk falls as 1/N (the paper's total mass), so t_c and dt as 1/sqrt(N) and
    // a unit of time costs (N/N0)^1.5: the reference protocol at N = 16384 is 64 times the
    // reference (hours). N is therefore varied about a fast protocol, FIRE preparation and
    // load.alpha x16, whose base N is in the matrix too (compared with the reference).
    {
        std::vector<std::string> v = ref;
        v.push_back(fmt::format("load.alpha={:.17g}", s.alpha0 * 16));
        const std::string base = fmt::format("n_{}", s.n0);
        for (int f : o.quick ? std::vector<int>{1, 4} : std::vector<int>{1, 4, 16}) {
            const int n = f * s.n0;
            add(setting(fmt::format("n_{}", n), "N (FIRE, load.alpha x16)", std::to_string(n), v, n, false, true,
                 std::pow(double(f), 1.5) / 16, f == 1 ? 0 : f == 4 ? 3 : 1, f == 1 ? "reference" : base));
        }
    }

    if (!o.only.empty()) {
        for (const auto& id : o.only)
            if (std::none_of(s.settings.begin(), s.settings.end(), [&](const Setting& st) { return st.id == id; })) {
                std::string known;
                for (const auto& st : s.settings) known += " " + st.id;
                throw SceneError(fmt::format("--settings {}: no such setting; the settings are{}", id, known));
            }
        std::vector<Setting> kept;
        for (const auto& st : s.settings)
            if (st.id == "reference" || std::find(o.only.begin(), o.only.end(), st.id) != o.only.end()) kept.push_back(st);
        s.settings = std::move(kept);
    }
    // Cases: the cheap verifications first, then for each N, the largest first, the reference's
    // seeds and the other settings seed by seed (each after its preparation; the cheaper first).
    auto& cs = s.cases;
    for (int k = 0; k < static_cast<int>(s.settings.size()); ++k) {
        const Setting& st = s.settings[k];
        if (!st.integration) continue;
        cs.push_back({"pair-" + st.id, Kind::Pair, k, 0, "", 0.02});
        cs.push_back({"gas-" + st.id, Kind::Gas, k, 0, "", 0.1 * st.cost});
        cs.push_back({"lammps-" + st.id, Kind::Lammps, k, 0, "", 0.3 * st.cost});
    }
    std::set<std::string> preps;
    // At each N the reference's seeds come first (the seed-to-seed spread), then the other
    // settings seed by seed.
    // Within a seed the cheaper settings first, so that an interrupted study has the most
    // settings measured.
    std::vector<int> by_cost(s.settings.size());
    for (std::size_t k = 0; k < by_cost.size(); ++k) by_cost[k] = static_cast<int>(k);
    std::stable_sort(by_cost.begin(), by_cost.end(),
                     [&](int a, int b) { return s.settings[a].cost < s.settings[b].cost; });
    auto loadsAt = [&](int n) {
        for (int pass = 0; pass < 2; ++pass)
        for (int seed = 1; seed <= s.seeds; ++seed)
            for (int k : by_cost) {
                const Setting& st = s.settings[k];
                if (st.n != n || seed > seedsFor(s, st) || (pass == 0) != (k == 0 || st.id.rfind("n_", 0) == 0)) continue;
                const std::string prep = prepId(s, k, seed);
                if (preps.insert(prep).second)
                    cs.push_back({prep, Kind::Prep, k, seed, "", (st.fire ? 0.05 : 0.45) * std::pow(double(n) / s.n0, 1.5)});
                cs.push_back({fmt::format("load-{}-s{}", st.id, seed), Kind::Load, k, seed, prep, st.cost});
            }
    };
    // The largest N first: its preparation and loading are the longest cases, and started
    // early they run beside the many short ones instead of alone at the end.
    std::set<int, std::greater<>> ns;
    for (const auto& st : s.settings) ns.insert(st.n);
    for (int n : ns) loadsAt(n);
    return s;
}

namespace {

// A case is a child `grainscope tradeoff --case ID -o DIR [--quick] [--seeds S] [--scenes D]
// [--settings ...]`, its output in DIR/logs/ID.log, run by the studies' case runner
// (case_runner.h): here, or on the ranks of an MPI job.
studies::Job caseJob(const TradeoffOptions& o, const Case& c) {
    studies::Job j;
    j.id = c.id;
    j.after = c.after;
    j.log = o.dir + "/logs/" + c.id + ".log";
    j.args = {"tradeoff", "--case", c.id, "-o", o.dir, "--seeds", std::to_string(o.seeds), "--scenes", o.scenes};
    if (o.quick) j.args.push_back("--quick");
    for (const auto& id : o.only) {
        j.args.push_back("--settings");
        j.args.push_back(id);
    }
    return j;
}

int runStudy(const studies::World& w, const Study& s, const TradeoffOptions& o) {
    for (const char* sub : {"cases", "runs", "logs"}) fs::create_directories(o.dir + "/" + sub);
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    const int n = static_cast<int>(s.cases.size());
    double cost_total = 0, cost_done = 0, cost_before = 0;
    int finished = 0;
    // A finished preparation whose run file is gone (results copied without DIR/runs) runs
    // again when a loading still needs it.
    std::set<std::string> needed;
    for (const Case& c : s.cases)
        if (!c.after.empty() && !caseDone(o.dir, c)) needed.insert(c.after);
    for (const Case& c : s.cases)
        if (c.kind == Kind::Prep && needed.count(c.id) && caseDone(o.dir, c) && !fs::exists(o.dir + "/runs/" + c.id + ".h5"))
            fs::remove(o.dir + "/cases/" + c.id + ".json");
    std::vector<studies::Job> jobs;
    std::map<std::string, const Case*> of_job;
    for (const Case& c : s.cases) {
        cost_total += c.cost;
        if (caseDone(o.dir, c)) {
            ++finished;
            cost_before += c.cost;
            continue;
        }
        jobs.push_back(caseJob(o, c));
        of_job[c.id] = &c;
    }
    // A case whose preparation is finished already has no `after` among the jobs: it is ready.
    std::printf("grainscope tradeoff%s: %d cases, %d already finished in %s; %d at a time%s\n", o.quick ? " --quick" : "",
                n, finished, o.dir.c_str(), o.jobs, w.size > 1 ? fmt::format(" on each of {} ranks", w.size).c_str() : "");
    std::fflush(stdout);
    auto failedRecord = [&](const Case& c, const std::string& status) {
        const json j = {{"id", c.id}, {"setting", s.settings[c.setting].id}, {"seed", c.seed}, {"status", status},
                        {"metrics", json::object()}, {"complete", true}};
        std::ofstream(o.dir + "/cases/" + c.id + ".json") << j.dump(1) << "\n";
    };
    studies::PoolCallbacks cb;
    // A loading whose preparation failed is not run: it fails with the preparation's status.
    cb.blocked = [&](const studies::Job& job) -> std::string {
        if (job.after.empty()) return {};
        for (const Case& c : s.cases) {
            json j;
            if (c.id == job.after && caseDone(o.dir, c, &j) && j.value("status", "") != "ok")
                return job.after + " " + j.value("status", "");
        }
        return {};
    };
    bool stopping = false;
    cb.ended = [&](const studies::Job& job, const studies::JobEnd& e) {
        const Case& c = *of_job.at(job.id);
        json j;
        if (e.exit_code == -1) {
            failedRecord(c, "failed: needs " + e.reason);
        } else if (!caseDone(o.dir, c, &j)) {
            if (e.exit_code == kExitInterrupted || e.exit_code > 128) {
                stopping = true; // interrupted: the next start runs it again
                return;
            }
            // The child died without a result (crash, kill): record it, the study goes on.
            failedRecord(c, fmt::format("failed: the child process ended with status {} without a result (log: "
                                        "logs/{}.log)",
                                        e.exit_code, c.id));
        }
        caseDone(o.dir, c, &j);
        ++finished;
        cost_done += c.cost;
        const double el = elapsed();
        const double eta = cost_done > 0 ? el / cost_done * (cost_total - cost_before - cost_done) : 0;
        std::printf("[%d/%d] %-28s %-8s %7.1f s CPU   elapsed %s, about %s left\n", finished, n, c.id.c_str(),
                    j.value("status", "?").substr(0, 6).c_str(), j.value("cpu_s", 0.0), hms(el).c_str(), hms(eta).c_str());
        std::fflush(stdout);
    };
    const int code = studies::runJobs(w, jobs, o.jobs, cb);
    if (code == kExitInterrupted || stopping) {
        std::printf("interrupted: %d of %d cases finished; run the same command again to go on\n", finished, n);
        writeReport(s, o, elapsed());
        return kExitInterrupted;
    }
    return writeReport(s, o, elapsed());
}

} // namespace

} // namespace tradeoff

int tradeoffCommand(const TradeoffOptions& o) {
    using namespace tradeoff;
    try {
        if (o.jobs < 1) throw SceneError(fmt::format("--jobs {}: must be at least 1", o.jobs));
        if (o.seeds < 1) throw SceneError(fmt::format("--seeds {}: must be at least 1", o.seeds));
        const Study s = makeStudy(o);
        if (o.list) {
            for (const Case& c : s.cases) std::printf("%s%s\n", c.id.c_str(), c.after.empty() ? "" : (" (after " + c.after + ")").c_str());
            std::printf("%zu cases, %zu settings\n", s.cases.size(), s.settings.size());
            return kExitOk;
        }
        if (o.dir.empty()) throw SceneError("-o DIR is required");
        {
            std::error_code ec;
            if (fs::exists(o.dir, ec) && !fs::is_directory(o.dir, ec))
                throw SceneError(fmt::format("-o {}: that is a file; the study needs a directory (created if absent; "
                                             "an existing study's directory resumes it)",
                                             o.dir));
        }
        if (!o.case_id.empty()) {
            for (const Case& c : s.cases)
                if (c.id == o.case_id) return runCase(s, c, o.dir);
            throw SceneError(fmt::format("--case {}: no such case (--list lists them)", o.case_id));
        }
        if (o.report_only) {
            fs::create_directories(o.dir);
            return writeReport(s, o, 0);
        }
        studies::World w = studies::startWorld();
        if (w.rank > 0) { // a rank that runs the cases rank 0 hands out
            const int code = studies::serveJobs(w);
            studies::finishWorld(w);
            return code;
        }
        int code = kExitNumerical;
        try {
            code = runStudy(w, s, o);
        } catch (...) {
            studies::releaseRanks(w);
            studies::finishWorld(w);
            throw;
        }
        studies::releaseRanks(w);
        studies::finishWorld(w);
        return code;
    } catch (const SceneError& e) {
        std::fprintf(stderr, "grainscope tradeoff: %s\n", e.what());
        return kExitUsage;
    } catch (const fs::filesystem_error& e) {
        std::fprintf(stderr, "grainscope tradeoff: -o %s: cannot create the study's directories there (%s)\n",
                     o.dir.c_str(), e.code().message().c_str());
        return kExitUsage;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "grainscope tradeoff: %s\n", e.what());
        return kExitUsage;
    }
}

} // namespace gs
