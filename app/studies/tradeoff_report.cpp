// The trade study's report: each setting's cost and errors against the reference
// (tradeoff.csv, tradeoff.md) and its Pareto figure, from the cases' JSON files.
#include "tradeoff.h"

#include "commands/commands.h"
#include "commands/plot.h"
#include "runfile/version.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace gs::tradeoff {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;


struct Stat {
    int n = 0;
    double mean = std::nan(""), sd = std::nan("");
};
Stat statOf(const std::vector<double>& v) {
    Stat s;
    std::vector<double> ok;
    for (double x : v)
        if (std::isfinite(x)) ok.push_back(x);
    s.n = static_cast<int>(ok.size());
    if (ok.empty()) return s;
    double sum = 0;
    for (double x : ok) sum += x;
    s.mean = sum / s.n;
    if (s.n > 1) {
        double q = 0;
        for (double x : ok) q += (x - s.mean) * (x - s.mean);
        s.sd = std::sqrt(q / (s.n - 1));
    }
    return s;
}

std::string g4(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "—"; }
std::string g3e(double v) { return std::isfinite(v) ? fmt::format("{:.2e}", v) : "—"; }
std::string pm(const Stat& s, int digits = 4) {
    if (s.n == 0) return "—";
    if (s.n == 1 || !std::isfinite(s.sd)) return fmt::format("{:.{}g}", s.mean, digits);
    return fmt::format("{:.{}g} ± {:.2g}", s.mean, digits, s.sd);
}

// The difference of a setting's mean from the reference's, called an error only beyond the
// spread of the seeds: |d| > 2 sqrt(sd_ref^2/n_ref + sd^2/n) (with one seed on either side,
// the other side's sd stands for both).
struct Diff {
    double d = std::nan(""), bound = std::nan("");
    bool significant = false;
};
Diff diffOf(const Stat& ref, const Stat& s) {
    Diff d;
    if (ref.n == 0 || s.n == 0) return d;
    d.d = s.mean - ref.mean;
    const double sr = std::isfinite(ref.sd) ? ref.sd : s.sd, ss = std::isfinite(s.sd) ? s.sd : ref.sd;
    if (std::isfinite(sr) && std::isfinite(ss)) d.bound = 2 * std::sqrt(sr * sr / ref.n + ss * ss / s.n);
    d.significant = std::isfinite(d.bound) ? std::abs(d.d) > d.bound : d.d != 0;
    return d;
}
// Settings that load the same prepared packings (the integrator's and the load rate's) are
// compared seed by seed: the mean of the paired differences, an error only beyond twice
// their standard error (the seed-to-seed spread of the packings cancels). With fewer than
// two common seeds, or for settings with packings of their own (FIRE, another N), the means
// are compared as in diffOf.
Diff pairedDiff(const std::map<int, double>& base, const std::map<int, double>& x, double base_sd) {
    std::vector<double> d;
    for (const auto& [seed, v] : x)
        if (auto it = base.find(seed); it != base.end() && std::isfinite(v) && std::isfinite(it->second))
            d.push_back(v - it->second);
    Diff out;
    if (d.size() == 1 && std::isfinite(base_sd)) { // one common seed: against the seeds' spread
        out.d = d[0];
        out.bound = 2 * base_sd;
        out.significant = std::abs(out.d) > out.bound;
        return out;
    }
    if (d.size() < 2) return out;
    const Stat s = statOf(d);
    out.d = s.mean;
    out.bound = 2 * s.sd / std::sqrt(double(s.n));
    out.significant = std::abs(out.d) > out.bound;
    return out;
}

std::string diffText(const Diff& d) {
    if (!std::isfinite(d.d)) return "—";
    if (!d.significant) return fmt::format("{:+.3g} (within ±{:.2g})", d.d, d.bound);
    return fmt::format("**{:+.3g}**", d.d);
}

struct Row {
    const Setting* st;
    std::map<std::string, Stat> bx;   // biaxial figures over seeds
    std::map<std::string, std::map<int, double>> by_seed; // the same, seed by seed
    Stat cpu, wall;                   // of the loading (or the preparation for prep rows)
    std::map<std::string, double> micro; // pair, gas, lammps figures
    double micro_cpu = std::nan("");
    std::vector<std::string> failures;
    int seeds_done = 0, seeds_planned = 0;
};

const char* kBiaxial[] = {"failure_f_over_f0", "sliding_max", "sliding_max_per_disk", "sliding_max_f_over_f0", "precursors", "precursors_settled",
                          "first_precursor_f_over_f0", "mean_precursor_f_over_f0", "ttest_after_max"};
const char* kPacking[] = {"pressure", "packing_fraction", "contacts", "mean_overlap_ratio", "ekin_left"};

std::string machine() {
    std::ifstream f("/proc/cpuinfo");
    std::string line, model = "unknown cpu";
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    return fmt::format("{}, {} cores", model, std::thread::hardware_concurrency());
}

// The precursors past the loading's start-up: the detector also flags the ringing of M_s as
// friction takes hold in the first time units of the loading (most of FIRE's events, f/f0 <
// 1.03), so the report counts apart those whose load comes after t_load = ramp_time + window
// (the ramp, then one look-back window of the loading proper). t_load from f/f0 through the
// load law f = f0 + alpha t^2 / (2 T) (t < T), f0 + alpha (t - T/2) after.
double settledPrecursors(const Study& s, const Setting& st, const json& loads) {
    double alpha = s.alpha0;
    for (const auto& q : st.sets)
        if (q.rfind("load.alpha=", 0) == 0) alpha = std::stod(q.substr(11));
    if (!loads.is_array() || !(alpha > 0) || !(s.f0 > 0)) return std::nan("");
    const double t_settled = s.ramp_time + s.window, T = s.ramp_time;
    int n = 0;
    for (const auto& v : loads) {
        if (!v.is_number()) continue;
        const double df = (v.get<double>() - 1) * s.f0; // f - f0
        const double t = df <= alpha * T / 2 ? std::sqrt(std::max(0.0, 2 * T * df / alpha)) : df / alpha + T / 2;
        n += t >= t_settled;
    }
    return n;
}

} // namespace

int writeReport(const Study& s, const TradeoffOptions& o, double elapsed) {
    std::vector<Row> rows(s.settings.size());
    std::map<std::string, std::map<std::string, std::vector<double>>> prep; // prep kind-n -> figure -> values
    std::map<std::string, std::vector<double>> prep_cpu;
    int done = 0, total = static_cast<int>(s.cases.size());
    for (std::size_t k = 0; k < rows.size(); ++k) rows[k].st = &s.settings[k];
    std::map<int, std::map<std::string, std::vector<double>>> acc;
    std::map<int, std::vector<double>> cpu, wall;
    double cpu_sum = 0;
    for (const Case& c : s.cases) {
        json j;
        if (!caseDone(o.dir, c, &j)) continue;
        ++done;
        cpu_sum += j.value("cpu_s", 0.0);
        Row& r = rows[c.setting];
        const std::string status = j.value("status", "");
        const json& m = j["metrics"];
        auto get = [&](const char* key) {
            return m.contains(key) && m[key].is_number() ? m[key].get<double>() : std::nan("");
        };
        if (status != "ok") r.failures.push_back(c.id + ": " + status);
        switch (c.kind) {
        case Kind::Pair:
            r.micro["restitution_error"] = get("restitution_error");
            r.micro["duration_error"] = get("duration_error");
            break;
        case Kind::Gas:
            r.micro["gas_energy_error"] = get("energy_error_max");
            r.micro["gas_drift"] = get("energy_drift");
            r.micro["gas_cpu"] = j.value("cpu_s", std::nan(""));
            break;
        case Kind::Lammps:
            r.micro["lammps_pressure"] = get("pressure_end");
            r.micro["lammps_ekin_ratio"] = get("ekin_end") / get("ekin_start");
            r.micro["lammps_cpu"] = j.value("cpu_s", std::nan(""));
            break;
        case Kind::Prep: {
            const std::string key = fmt::format("{} N={}", s.settings[c.setting].fire ? "fire" : "dynamic", s.settings[c.setting].n);
            for (const char* f : kPacking) prep[key][f].push_back(get(f));
            prep_cpu[key].push_back(j.value("cpu_s", std::nan("")));
            break;
        }
        case Kind::Load:
            for (const char* f : kBiaxial) {
                const std::string name = f;
                const double v = name == "precursors_settled"
                                     ? settledPrecursors(s, s.settings[c.setting],
                                                         m.contains("precursor_loads") ? m["precursor_loads"] : json())
                                 : name == "sliding_max_per_disk" ? get("sliding_max") / s.settings[c.setting].n // M_s is extensive
                                                                  : get(f);
                acc[c.setting][f].push_back(status == "ok" ? v : std::nan(""));
                if (status == "ok") r.by_seed[f][c.seed] = v;
            }
            if (status == "ok") {
                cpu[c.setting].push_back(j.value("cpu_s", std::nan("")));
                wall[c.setting].push_back(j.value("wall_s", std::nan("")));
                ++r.seeds_done;
            }
            break;
        }
    }
    for (std::size_t k = 0; k < rows.size(); ++k) {
        rows[k].seeds_planned = seedsFor(s, s.settings[k]);
        for (const char* f : kBiaxial) rows[k].bx[f] = statOf(acc[int(k)][f]);
        rows[k].cpu = statOf(cpu[int(k)]);
        rows[k].wall = statOf(wall[int(k)]);
    }
    const Row& ref = rows[0];
    // What a setting's biaxial figures are compared with: an integrator setting with the
    // finest (steps_per_contact 200, when it is in the matrix), a protocol setting (load rate,
    // preparation, N) with the reference, whose integration it shares.
    // The finest setting is the base of the integrator's settings when it has three seeds or
    // more (all of them in --quick); with fewer (the full study runs t_c/200 on two seeds, its
    // cost) they are compared with the reference over all their common seeds, and the
    // reference's own row gives its difference from t_c/200.
    const Row* finest = nullptr;
    for (const Row& r : rows)
        if (r.st->id == "spc_200" && r.bx.at("failure_f_over_f0").n > 0) finest = &r;
    const bool finest_is_base = finest && finest->bx.at("failure_f_over_f0").n >= std::min(3, s.seeds);
    auto baseOf = [&](const Row& r) -> const Row& {
        if (!r.st->base.empty())
            for (const Row& b : rows)
                if (b.st->id == r.st->base) return b;
        if (!r.st->integration) return ref;
        if (finest_is_base) return *finest;
        if (&r == &ref && finest) return *finest; // the reference against t_c/200
        return &r == finest ? *finest : ref;        // t_c/200 itself: the base of the reference
    };
    auto compare = [&](const Row& r, const char* fig) {
        const Row& b = baseOf(r);
        if (&b == &r) return Diff{};
        // The seeds' spread from a base of three seeds or more, else from the reference's.
        Stat bs = b.bx.at(fig), rs = r.bx.at(fig);
        const double spread = bs.n >= 3 ? bs.sd : ref.bx.at(fig).sd;
        const bool paired = r.st->n == b.st->n && r.st->fire == b.st->fire;
        if (paired && r.by_seed.count(fig) && b.by_seed.count(fig)) {
            const Diff d = pairedDiff(b.by_seed.at(fig), r.by_seed.at(fig), spread);
            if (std::isfinite(d.d)) return d;
        }
        if (bs.n < 3 && std::isfinite(spread)) bs.sd = spread;
        if (rs.n < 2 && std::isfinite(spread)) rs.sd = spread;
        return diffOf(bs, rs);
    };
    // The finest setting of the LAMMPS workload: steps_per_contact 200.
    double p_fine = std::nan("");
    for (const Row& r : rows)
        if (r.st->id == "spc_200") p_fine = r.micro.count("lammps_pressure") ? r.micro.at("lammps_pressure") : std::nan("");
    auto micro = [](const Row& r, const char* k) { return r.micro.count(k) ? r.micro.at(k) : std::nan(""); };

    // ---- CSV ----
    {
        std::ofstream f(o.dir + "/tradeoff.csv");
        f << "setting,knob,value,n,seeds,cpu_load_s,cpu_load_sd,wall_load_s,speedup";
        for (const char* b : kBiaxial) f << "," << b << "," << b << "_sd," << b << "_diff," << b << "_significant";
        f << ",restitution_error,duration_error,gas_energy_error,gas_drift,gas_cpu_s,lammps_pressure,lammps_error_vs_finest,"
             "lammps_error_vs_lammps,lammps_cpu_s,failures\n";
        for (const Row& r : rows) {
            f << fmt::format("{},{},\"{}\",{},{},{},{},{},{}", r.st->id, r.st->knob, r.st->value, r.st->n, r.seeds_done,
                             r.cpu.mean, r.cpu.sd, r.wall.mean, ref.cpu.mean / r.cpu.mean);
            for (const char* b : kBiaxial) {
                const Stat& q = r.bx.at(b);
                const Diff d = compare(r, b);
                f << fmt::format(",{},{},{},{}", q.mean, q.sd, d.d, d.significant ? 1 : 0);
            }
            const double p = micro(r, "lammps_pressure");
            f << fmt::format(",{},{},{},{},{},{},{},{},{},{}", micro(r, "restitution_error"), micro(r, "duration_error"),
                             micro(r, "gas_energy_error"), micro(r, "gas_drift"), micro(r, "gas_cpu"), p,
                             std::abs(p - p_fine) / p_fine, std::abs(p - 1.1885) / 1.1885, micro(r, "lammps_cpu"),
                             r.failures.size());
            f << "\n";
        }
    }

    // ---- the figure: loading CPU time against the error of f/f0 at failure ----
    std::string pareto_msg;
    {
        struct P {
            double x, y;
            bool sig;
            std::string label;
        };
        std::vector<P> pts;
        const double f_ref = ref.bx.at("failure_f_over_f0").mean;
        const Stat& sref = ref.bx.at("failure_f_over_f0");
        const double floor_y = 1e-5;
        for (const Row& r : rows) {
            const Stat& q = r.bx.at("failure_f_over_f0");
            if (!std::isfinite(r.cpu.mean) || q.n == 0 || !std::isfinite(f_ref) || &baseOf(r) == &r) continue;
            const Diff d = compare(r, "failure_f_over_f0");
            pts.push_back({r.cpu.mean, std::max(floor_y, std::abs(d.d) / f_ref), d.significant,
                           r.st->id == "reference" ? "reference" : r.st->knob == "reference" ? r.st->id : r.st->id});
        }
        // Pareto front: points no other point beats in both time and error.
        std::vector<P> front;
        for (const P& p : pts) {
            bool dominated = false;
            for (const P& q : pts)
                if ((q.x <= p.x && q.y < p.y) || (q.x < p.x && q.y <= p.y)) dominated = true;
            if (!dominated) front.push_back(p);
        }
        std::sort(front.begin(), front.end(), [](const P& a, const P& b) { return a.x < b.x; });
        std::string body = "set grid lc rgb '#e4e4e4'\nset logscale xy\nset format y '10^{%L}'\n"
                           "set offsets graph 0.02, graph 0.25, graph 0.1, graph 0.05\n";
        body += fmt::format("set title {} noenhanced\n",
                            gnuplotQuote(fmt::format("grainscope tradeoff{}: N = {}, {} seeds (label: the setting)",
                                                     s.quick ? " --quick" : "", s.n0, ref.bx.at("failure_f_over_f0").n)));
        body += "set xlabel 'CPU seconds of the loading (mean over seeds)'\n";
        body += std::string("set ylabel '|Δ f_{fail}| / f_{fail}  (") +
                (finest_is_base ? "integrator: from t_c/200" : "from the reference; the reference from t_c/200") +
                "; N: from N = " + std::to_string(s.n0) + " with FIRE, α ×16)'\n"
                "set key top right\n";
        if (std::isfinite(sref.sd) && std::isfinite(f_ref))
            body += fmt::format("set arrow from graph 0, first {0} to graph 1, first {0} nohead dt 2 lc rgb '#909090'\n"
                                "set label 'seed-to-seed sd of the reference' at graph 0.02, first {1} tc rgb '#707070'\n",
                                sref.sd / f_ref, sref.sd / f_ref * 1.25);
        body += "$SIG << EOD\n";
        for (const P& p : pts)
            if (p.sig) body += fmt::format("{:.8g} {:.8g} \"{}\"\n", p.x, p.y, p.label);
        body += "EOD\n$NOT << EOD\n";
        for (const P& p : pts)
            if (!p.sig) body += fmt::format("{:.8g} {:.8g} \"{}\"\n", p.x, p.y, p.label);
        body += "EOD\n$FRONT << EOD\n";
        for (const P& p : front) body += fmt::format("{:.8g} {:.8g}\n", p.x, p.y);
        body += "EOD\n";
        body += "plot $FRONT using 1:2 with steps lw 2 lc rgb '#2e8b57' title 'Pareto front', "
                "$SIG using 1:2 with points pt 7 ps 1.3 lc rgb '#c0392b' title 'beyond the spread of the seeds (an error)', "
                "$NOT using 1:2 with points pt 6 ps 1.3 lc rgb '#1f4e9c' title 'within the spread of the seeds', "
                "$SIG using 1:2:3 with labels offset 0.8,0.6 left noenhanced font ',9' notitle, "
                "$NOT using 1:2:3 with labels offset 0.8,-0.6 left noenhanced font ',9' notitle\n";
        if (pts.empty()) body = "set label 'no finished biaxial case yet' at graph 0.3, graph 0.5\nplot [0:1] [0:1] NaN notitle\n";
        for (const char* ext : {".png", ".svg"}) {
            const std::string msg = gnuplotDraw(o.dir + "/pareto" + ext, 1100, 750, body);
            if (!msg.empty()) pareto_msg += msg + "\n";
        }
    }

    // ---- the table ----
    std::ostringstream md;
    char stamp[64];
    const std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    md << fmt::format("# grainscope tradeoff{}\n\n", s.quick ? " --quick" : "");
    md << fmt::format("{} of {} cases finished ({} CPU in all, {} in the child processes{}); written {}; {}; grainscope {}.\n\n",
                      done, total, hms(cpu_sum), "summed",
                      elapsed > 0 ? fmt::format("; this invocation ran {}", hms(elapsed)) : std::string(), stamp,
                      machine(), gitCommit());
    md << fmt::format("Biaxial scene `{}` (N = {} unless the setting says), seeds 1..{}; one knob at a time about the "
                      "reference (verlet, double, steps_per_contact 50, load.alpha ×1 = {:.4g}, dynamic preparation). "
                      "Every loading starts from the packing that the reference (or FIRE) preparation of its seed gave. "
                      "Mean ± seed-to-seed standard deviation. Δ: the difference from the finest setting "
                      "(steps_per_contact 200; the reference while t_c/200 has no finished seed) for the integrator's settings, from the "
                      "reference for the protocol's (load rate, preparation); N is varied about FIRE and load.alpha ×16 (the "
                      "reference protocol at N = 16384 would take hours), from N = {} with those, itself compared with the "
                      "reference. Settings that load the same packings "
                      "(the integrator's, the load rate's) are compared seed by seed: Δ is the mean of the paired "
                      "differences, bold (an error) only beyond twice their standard error (with one common seed: "
                      "beyond twice the base's seed-to-seed sd), else shown with that "
                      "bound; FIRE and another N (packings of their own) compare the means, with twice the standard "
                      "error of the two. CPU seconds of the "
                      "loading per case (a child process on one core); speed-up against the reference. Precursors: all that "
                      "the detector found before failure, and those after the loading's start-up (t_load >= "
                      "load.ramp_time + events.window = {:.3g}: before it the detector also flags the ringing of M_s as "
                      "friction takes hold). M_s grows with N: compare M_s max / N across N.\n\n",
                      s.biaxial_scene, s.n0, s.seeds, s.alpha0, s.n0, s.ramp_time + s.window);
    md << "| setting | seeds | CPU s (loading) | speed-up | f/f0 at failure | Δ | M_s max | Δ | f/f0 at M_s max | Δ | "
          "precursors | Δ | after the start-up | Δ | first precursor f/f0 | t-test after M_s max | Δ | M_s max / N | Δ |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
        auto b = [&](const char* k) { return r.bx.at(k); };
        auto d = [&](const char* k) {
            return &baseOf(r) == &r ? std::string("(base)") : diffText(compare(r, k));
        };
        const std::string name = r.st->knob == "reference" ? "**reference**" : fmt::format("`{}` = {}", r.st->knob, r.st->value);
        md << fmt::format("| {} | {}/{} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", name,
                          r.seeds_done, r.seeds_planned, pm(r.cpu, 3),
                          std::isfinite(r.cpu.mean) ? fmt::format("{:.2f}×", ref.cpu.mean / r.cpu.mean) : "—",
                          pm(b("failure_f_over_f0"), 5), d("failure_f_over_f0"), pm(b("sliding_max"), 4), d("sliding_max"),
                          pm(b("sliding_max_f_over_f0"), 4), d("sliding_max_f_over_f0"), pm(b("precursors"), 3),
                          d("precursors"), pm(b("precursors_settled"), 3), d("precursors_settled"),
                          pm(b("first_precursor_f_over_f0"), 4), pm(b("ttest_after_max"), 3),
                          d("ttest_after_max"), pm(b("sliding_max_per_disk"), 3), d("sliding_max_per_disk"));
    }
    md << "\n## Integrator settings on the verification cases\n\n";
    md << "Head-on pair (`pair_head_on.toml`, γ = 0.19): relative errors of the restitution and of the contact "
          "duration against the exact clamped spring-dashpot. Elastic frictionless gas: the largest relative "
          "error of the total energy over the run, and its value at the end (drift). LAMMPS workload "
          "(`lammps_compression.toml`, 16384 disks, one thread): the pressure at the end against the finest "
          "setting (steps_per_contact 200) and against LAMMPS's 1.1885 (that figure is for the full 22000 steps).\n\n";
    md << "| setting | restitution error | duration error | gas: max energy error | gas: drift | gas CPU s | LAMMPS P | vs finest | vs LAMMPS 1.1885 | LAMMPS CPU s |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
        if (!r.st->integration) continue;
        const double p = micro(r, "lammps_pressure");
        const std::string name = r.st->knob == "reference" ? "**reference**" : fmt::format("`{}` = {}", r.st->knob, r.st->value);
        const double ek = micro(r, "lammps_ekin_ratio");
        const std::string pt = !std::isfinite(p) ? "—"
                               : ek > 5          ? fmt::format("{:.6f} (**unstable**: E_kin ×{:.2g})", p, ek)
                                                 : fmt::format("{:.6f}", p);
        md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", name, g3e(micro(r, "restitution_error")),
                          g3e(micro(r, "duration_error")), g3e(micro(r, "gas_energy_error")), g3e(micro(r, "gas_drift")),
                          g4(micro(r, "gas_cpu")), pt,
                          g3e(std::abs(p - p_fine) / p_fine),
                          s.quick ? std::string("— (a tenth of the steps)") : g3e(std::abs(p - 1.1885) / 1.1885),
                          g4(micro(r, "lammps_cpu")));
    }
    md << "\n## The preparations\n\nThe packing each preparation gives at the start of loading (mean ± sd over seeds); "
          "CPU seconds of the preparation.\n\n";
    md << "| preparation | seeds | CPU s | pressure | packing fraction | contacts | mean overlap / r | kinetic energy left |\n";
    md << "|---|---|---|---|---|---|---|---|\n";
    for (const auto& [key, figs] : prep) {
        md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |\n", key, prep_cpu[key].size(),
                          pm(statOf(prep_cpu[key]), 3), pm(statOf(figs.at("pressure")), 5),
                          pm(statOf(figs.at("packing_fraction")), 5), pm(statOf(figs.at("contacts")), 5),
                          pm(statOf(figs.at("mean_overlap_ratio")), 4), pm(statOf(figs.at("ekin_left")), 3));
    }
    md << "\n## Precursors against the loading rate\n\n| load.alpha | precursors before failure | after the start-up | "
          "f/f0 at failure |\n|---|---|---|---|\n";
    for (const Row& r : rows)
        if (r.st->knob == "reference" || r.st->knob == "load.alpha")
            md << fmt::format("| {} | {} | {} | {} |\n", r.st->knob == "reference" ? fmt::format("x1 = {:.4g}", s.alpha0) : r.st->value,
                              pm(r.bx.at("precursors"), 3), pm(r.bx.at("precursors_settled"), 3),
                              pm(r.bx.at("failure_f_over_f0"), 5));
    const Stat& ff = ref.bx.at("failure_f_over_f0");
    md << fmt::format("\nSeed to seed at N = {}, the reference's f/f0 at failure moves by sd {} (range over {} seeds: ",
                      s.n0, g4(ff.sd), ff.n);
    {
        std::vector<double> v;
        for (const Case& c : s.cases) {
            json j;
            if (c.kind == Kind::Load && c.setting == 0 && caseDone(o.dir, c, &j) && j["metrics"].contains("failure_f_over_f0") &&
                j["metrics"]["failure_f_over_f0"].is_number())
                v.push_back(j["metrics"]["failure_f_over_f0"].get<double>());
        }
        if (!v.empty()) md << fmt::format("{:.5g} .. {:.5g}", *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end()));
        md << ").\n";
    }
    // The cases that failed, those with the same message together (a refused setting fails
    // the same way for every seed).
    std::vector<std::pair<std::string, std::vector<std::string>>> failed; // message, ids (in order)
    for (const Row& r : rows)
        for (const auto& f : r.failures) {
            const auto colon = f.find(": ");
            const std::string id = f.substr(0, colon), msg = colon == std::string::npos ? "" : f.substr(colon + 2);
            auto it = std::find_if(failed.begin(), failed.end(), [&](const auto& e) { return e.first == msg; });
            if (it == failed.end()) failed.push_back({msg, {id}});
            else it->second.push_back(id);
        }
    if (!failed.empty()) md << "\n## Cases that failed\n\n";
    for (const auto& [msg, ids] : failed) {
        std::string list;
        for (const auto& id : ids) list += (list.empty() ? "" : ", ") + id;
        md << "- " << list << ": " << msg << "\n";
    }
    md << "\n![Pareto](pareto.svg)\n";
    std::ofstream(o.dir + "/tradeoff.md") << md.str();
    std::printf("wrote %s/tradeoff.csv, tradeoff.md, pareto.png, pareto.svg (%d of %d cases)\n", o.dir.c_str(), done, total);
    if (!pareto_msg.empty()) {
        std::fprintf(stderr, "grainscope tradeoff: %s", pareto_msg.c_str());
        return kExitNumerical;
    }
    return kExitOk;
}

} // namespace gs::tradeoff
