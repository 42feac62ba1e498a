// The looking commands: show, get, events, contacts near, grain.
#include "session_internal.h"

#include "runfile/h5.h"
#include "engine/observables.h"
#include "runfile/recorder.h"

#include <algorithm>
#include <cmath>

namespace gs {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace session_detail;

CommandResult Session::show() {
    const Sample s = measure(*sim_, kAllNeeds);
    const auto& names = sampleNames();
    const auto v = sampleValues(s);
    CommandResult r;
    r.data = where();
    json q = json::object();
    std::string lines = whereText() + "\n";
    std::string row;
    for (std::size_t k = 0; k < names.size(); ++k) {
        q[names[k]] = num(v[k]);
        const bool whole = std::isfinite(v[k]) && v[k] == std::floor(v[k]) && std::abs(v[k]) < 1e15;
        std::string cell = whole ? fmt::format("{} = {:.0f}", names[k], v[k]) : fmt::format("{} = {:.6g}", names[k], v[k]);
        if (row.size() + cell.size() > 96) {
            lines += "  " + row + "\n";
            row.clear();
        }
        row += (row.empty() ? "" : ", ") + cell;
    }
    if (!row.empty()) lines += "  " + row + "\n";
    r.data["values"] = q;
    lines.pop_back();
    r.text = lines;
    return r;
}

CommandResult Session::get(const std::string& rest) {
    if (rest.empty()) throw CommandError("get: expected `get EXPR`, e.g. get sliding or get max(ekin)");
    const Expression e = Expression::parse(rest);
    const Sample m = measure(*sim_, e.needs() | kQState);
    const auto v = sampleValues(m);
    Extremes x = log_.extremes;
    x.include(v);
    const double value = e.evaluate(v, x);
    CommandResult r;
    r.data["expression"] = rest;
    r.data["value"] = num(value);
    r.data["t"] = sim_->state().time;
    r.data["step"] = sim_->state().step;
    r.text = fmt::format("{} = {:.10g}", rest, value);
    return r;
}

CommandResult Session::events() {
    CommandResult r;
    std::string text;
    const State& st = sim_->state();
    if (log_.ctx.loading_started) {
        r.data["loading_start"] = {{"t", log_.ctx.t_load_start}};
        text += fmt::format("loading start  t = {:.6f}\n", log_.ctx.t_load_start);
    }
    json list = json::array();
    auto add = [&](const Precursor& p, bool open) {
        list.push_back({{"t_start", p.t_start},
                        {"t_min", p.t_min},
                        {"t_end", num(p.t_end)},
                        {"f_over_f0", p.f_over_f0},
                        {"sliding_before", p.sliding_before},
                        {"sliding_min", p.sliding_min},
                        {"drop_fraction", p.drop_fraction},
                        {"ekin_peak", p.ekin_peak},
                        {"complete", p.complete},
                        {"open", open}});
        text += fmt::format("precursor {}  t = {:.6f} .. {}, f/f0 = {:.5f}, M_s {} -> {} (drop {:.3f}){}\n",
                            list.size() - 1, p.t_start, open ? std::string("(open)") : fmt::format("{:.6f}", p.t_end),
                            p.f_over_f0, p.sliding_before, p.sliding_min, p.drop_fraction,
                            open ? "" : p.complete ? "" : " closed at failure");
    };
    for (const Precursor& p : log_.precursors) add(p, false);
    if (log_.precursor_open) add(log_.open, true);
    r.data["precursors"] = list;
    if (st.protocol.failed) {
        r.data["failure"] = {{"t", st.protocol.t_failure},
                             {"f_over_f0", st.protocol.f_over_f0_failure},
                             {"step", st.protocol.step_failure}};
        text += fmt::format("failure  t = {:.6f}, f/f0 = {:.5f}, step {}\n", st.protocol.t_failure,
                            st.protocol.f_over_f0_failure, st.protocol.step_failure);
    }
    if (!watch_) text += "(precursor detection is off for this run)\n";
    else if (list.empty()) text += "no precursor so far\n";
    text.pop_back();
    r.text = text;
    return r;
}

CommandResult Session::contactsNear(const std::vector<std::string>& args) {
    double x = 0, y = 0, R = 0;
    if (args.size() != 4 || args[0] != "near" || !parseNumber(args[1], x) || !parseNumber(args[2], y) ||
        !parseNumber(args[3], R) || R <= 0)
        throw CommandError("contacts: expected `contacts near X Y R` with a radius R > 0 (the packing's coordinates)");
    const SnapshotData d = collectSnapshot(*sim_);
    struct Hit {
        std::size_t k;
        double dist;
    };
    std::vector<Hit> hits;
    for (std::size_t k = 0; k < d.contact_fn.size(); ++k) {
        const double dist = std::hypot(d.contact_point[2 * k] - x, d.contact_point[2 * k + 1] - y);
        if (dist <= R) hits.push_back({k, dist});
    }
    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.dist < b.dist; });
    CommandResult r;
    json list = json::array();
    std::string text = fmt::format("{} contacts within {} of ({}, {}):", hits.size(), R, x, y);
    int shown = 0;
    for (const Hit& h : hits) {
        const std::size_t k = h.k;
        const bool sliding = d.contact_status[k] == 1;
        list.push_back({{"i", d.contact_ij[2 * k]},
                        {"j", d.contact_ij[2 * k + 1]},
                        {"status", sliding ? "S" : "C"},
                        {"fn", d.contact_fn[k]},
                        {"ft", d.contact_ft[k]},
                        {"x", d.contact_point[2 * k]},
                        {"y", d.contact_point[2 * k + 1]},
                        {"distance", h.dist}});
        if (shown++ < 40)
            text += fmt::format("\n  {:>6} {:>6}  {}  fn = {:.5g}  ft = {:+.5g}  |ft|/(mu fn) = {:.3f}  at ({:.5f}, {:.5f})",
                                d.contact_ij[2 * k], d.contact_ij[2 * k + 1], sliding ? "S" : "C", d.contact_fn[k],
                                d.contact_ft[k],
                                d.contact_fn[k] > 0 ? std::abs(d.contact_ft[k]) / (scene_.contact.mu * d.contact_fn[k])
                                                    : 0.0,
                                d.contact_point[2 * k], d.contact_point[2 * k + 1]);
    }
    if (hits.size() > 40) text += fmt::format("\n  ... and {} more (--json lists all)", hits.size() - 40);
    r.data["contacts"] = list;
    r.data["count"] = hits.size();
    r.text = text;
    return r;
}

CommandResult Session::grain(const std::vector<std::string>& args) {
    long long id = -1;
    const Index n = sim_->state().particles.size();
    if (args.size() != 1 || !parseCount(args[0], id))
        throw CommandError(fmt::format("grain: expected `grain I` with a disk id 0 .. {}", n - 1));
    if (id < 0 || id >= n) throw CommandError(fmt::format("grain {}: no such disk; the ids are 0 .. {}", id, n - 1));
    const SnapshotData d = collectSnapshot(*sim_);
    const Particles& p = sim_->state().particles;
    Index slot = 0;
    for (Index k = 0; k < n; ++k)
        if (p.id[k] == id) slot = k;
    const double ke = 0.5 * p.mass[slot] * (p.vx[slot] * p.vx[slot] + p.vy[slot] * p.vy[slot]) +
                      0.5 * p.inertia[slot] * p.omega[slot] * p.omega[slot];
    CommandResult r;
    r.data = {{"id", id},
              {"x", d.x[2 * id]},
              {"y", d.x[2 * id + 1]},
              {"vx", d.v[2 * id]},
              {"vy", d.v[2 * id + 1]},
              {"theta", d.theta[id]},
              {"omega", d.omega[id]},
              {"r", d.r[id]},
              {"mass", p.mass[slot]},
              {"ke", ke},
              {"fx", p.fx[slot]},
              {"fy", p.fy[slot]}};
    std::string text = fmt::format("disk {}: x = ({:.6f}, {:.6f}), v = ({:+.4e}, {:+.4e}), omega = {:+.4e}, theta = {:.4f}, "
                                   "r = {:.5g}, ke = {:.4e}, force = ({:+.4e}, {:+.4e})",
                                   id, d.x[2 * id], d.x[2 * id + 1], d.v[2 * id], d.v[2 * id + 1], d.omega[id],
                                   d.theta[id], d.r[id], ke, p.fx[slot], p.fy[slot]);
    json list = json::array();
    for (std::size_t k = 0; k < d.contact_fn.size(); ++k) {
        const long long a = d.contact_ij[2 * k], b = d.contact_ij[2 * k + 1];
        if (a != id && b != id) continue;
        const bool sliding = d.contact_status[k] == 1;
        list.push_back({{"other", a == id ? b : a},
                        {"status", sliding ? "S" : "C"},
                        {"fn", d.contact_fn[k]},
                        {"ft", d.contact_ft[k]},
                        {"x", d.contact_point[2 * k]},
                        {"y", d.contact_point[2 * k + 1]}});
        text += fmt::format("\n  with {:>6}  {}  fn = {:.5g}  ft = {:+.5g}", a == id ? b : a, sliding ? "S" : "C",
                            d.contact_fn[k], d.contact_ft[k]);
    }
    r.data["contacts"] = list;
    if (list.empty()) text += "\n  no contacts";
    r.text = text;
    return r;
}

// The disk at a point: the one whose edge is nearest to (X, Y) (inside a disk: that disk).
CommandResult Session::pick(const std::vector<std::string>& args) {
    double x = 0, y = 0;
    if (args.size() != 2 || !parseNumber(args[0], x) || !parseNumber(args[1], y))
        throw CommandError("pick: expected `pick X Y` (a point of the packing, y up)");
    const Particles& p = sim_->state().particles;
    if (p.size() == 0) throw CommandError("pick: the packing has no disks");
    Index best = 0;
    double best_gap = std::numeric_limits<double>::infinity();
    for (Index k = 0; k < p.size(); ++k) {
        const double gap = std::hypot(p.x[k] - x, p.y[k] - y) - p.r[k];
        if (gap < best_gap) best_gap = gap, best = k;
    }
    const long long id = p.id[best];
    CommandResult r = grain({std::to_string(id)});
    r.data["pick"] = {{"x", x}, {"y", y}, {"gap", std::max(0.0, best_gap)}, {"inside", best_gap <= 0}};
    r.text = fmt::format("pick ({:.6f}, {:.6f}): {}\n", x, y,
                         best_gap <= 0 ? std::string("inside disk ") + std::to_string(id)
                                       : fmt::format("nearest disk {} ({:.4g} from its edge)", id, best_gap)) +
             r.text;
    return r;
}

CommandResult Session::series(const std::vector<std::string>& args) {
    const auto& names = sampleNames();
    if (args.empty())
        throw CommandError(fmt::format("series: expected `series NAME...` with columns among {}", fmt::join(names, ", ")));
    std::vector<std::size_t> cols;
    for (const std::string& a : args) {
        const auto it = std::find(names.begin(), names.end(), a);
        if (it == names.end())
            throw CommandError(fmt::format("series {}: no such column; the columns: {}", a, fmt::join(names, ", ")));
        cols.push_back(static_cast<std::size_t>(it - names.begin()));
    }
    const double now = sim_->state().time;
    const std::vector<std::vector<double>> values = regularColumns(cols, now);
    const std::size_t rows = values.empty() ? 0 : values[0].size();
    CommandResult r;
    json columns = json::object();
    for (std::size_t c = 0; c < cols.size(); ++c) {
        json col = json::array();
        for (double v : values[c]) col.push_back(num(v));
        columns[args[c]] = std::move(col);
    }
    r.data["columns"] = std::move(columns);
    r.data["rows"] = rows;
    r.data["t"] = now;
    r.text = fmt::format("{} regular rows of {} up to t = {:.6f} (--json has the values)", rows, fmt::join(args, ", "), now);
    return r;
}

std::vector<Session::SnapshotEntry> Session::listSnapshots() const {
    std::vector<SnapshotEntry> snaps = lineage_.snaps;
    const RunFileReader f(rec_->file(), rec_path_);
    for (const SnapshotInfo& s : f.snapshots())
        if (snaps.empty() || s.step > snaps.back().step) snaps.push_back({s.name, s.step, s.t, rec_path_, branch_});
    return snaps;
}

CommandResult Session::snapshots(const std::vector<std::string>& args) {
    if (!args.empty()) throw CommandError("snapshots: takes no arguments");
    const auto snaps = listSnapshots();
    CommandResult r;
    json list = json::array();
    std::string text = fmt::format("{} snapshots", snaps.size());
    for (std::size_t k = 0; k < snaps.size(); ++k) {
        list.push_back({{"name", snaps[k].name}, {"step", snaps[k].step}, {"t", snaps[k].t}, {"branch", snaps[k].branch}});
        if (k < 40) text += fmt::format("\n  step {:>10}  t = {:.6f}", snaps[k].step, snaps[k].t);
    }
    if (snaps.size() > 40) text += fmt::format("\n  ... and {} more (--json lists all)", snaps.size() - 40);
    r.data["snapshots"] = list;
    r.data["count"] = snaps.size();
    // How the recording's last segment stopped ("done": at the run's stop condition; "until":
    // elsewhere; "": running): whether its last snapshot is the run's end.
    r.data["last_stop"] = RunFileReader(rec_->file(), rec_path_).rootString(layout::kLastStop).value_or("");
    r.text = text;
    return r;
}

} // namespace gs
