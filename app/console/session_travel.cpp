// Time travel and changes: mark, rewind, save, next / prev / goto, set.
#include "session_internal.h"

#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "scene/param_changes.h"
#include "scene/scene_file.h"
#include "runfile/snapshot_state.h"

#include <toml++/toml.h>

#include <algorithm>
#include <memory>
#include <sstream>

namespace gs {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace session_detail;

// ---------------------------------------------------------------------------
// Time travel
// ---------------------------------------------------------------------------

CommandResult Session::mark(const std::vector<std::string>& args) {
    if (args.size() != 1) throw CommandError("mark: expected `mark NAME`");
    if (broken_) throw CommandError("mark: the state is unusable after a numerical failure");
    startBranch();
    auto m = std::make_unique<Mark>(Mark{*sim_, log_, rec_->mark(*sim_), branch_});
    const bool replaced = marks_.count(args[0]) > 0;
    marks_[args[0]] = std::move(m);
    CommandResult r;
    r.data = where();
    r.data["name"] = args[0];
    r.data["replaced"] = replaced;
    r.text = fmt::format("mark {}{}: {}", args[0], replaced ? " (replaced)" : "", whereText());
    return r;
}

CommandResult Session::rewind(const std::vector<std::string>& args) {
    if (args.size() != 1) throw CommandError("rewind: expected `rewind NAME`");
    const auto it = marks_.find(args[0]);
    if (it == marks_.end()) {
        std::vector<std::string> names;
        for (const auto& [n, m] : marks_) names.push_back(n);
        throw CommandError(fmt::format("rewind {}: no such mark; {}", args[0],
                                       names.empty() ? std::string("there are none (mark NAME makes one)")
                                                     : fmt::format("the marks: {}", fmt::join(names, ", "))));
    }
    const Mark& m = *it->second;
    if (m.branch != branch_)
        throw CommandError(fmt::format("rewind {}: the mark belongs to an earlier recording (before a walk to a "
                                       "snapshot started a new one)",
                                       args[0]));
    *sim_ = m.sim;
    log_ = m.log;
    rec_->rewind(m.rec);
    scene_ = m.rec.scene; // the scene of the mark (set changes it with the simulation's)
    broken_ = false;
    at_snapshot_ = false;
    CommandResult r;
    r.data = where();
    r.data["name"] = args[0];
    r.text = fmt::format("rewound to {}: {}", args[0], whereText());
    return r;
}

CommandResult Session::save(const std::vector<std::string>& args) {
    bool force = false;
    std::string out;
    for (const std::string& a : args) {
        if (a == "--force" || a == "-f") force = true;
        else if (out.empty()) out = a;
        else throw CommandError("save: expected `save FILE.h5 [--force]`");
    }
    if (out.empty()) throw CommandError("save: expected `save FILE.h5 [--force]`");
    checkOutputPath("save", out, ".h5");
    if (fs::exists(out) && !force)
        throw CommandError(fmt::format("save {}: the file exists; `save {} --force` overwrites it", out, out));
    if (broken_) throw CommandError("save: the state is unusable after a numerical failure; rewind first");
    startBranch();
    // The recording now holds a final snapshot and a checkpoint of this moment, as a stop by
    // --until leaves it; the copy gets the rows its trigger still holds, as such a stop writes.
    rec_->beginSegment(*sim_);
    rec_->writeStopSnapshot(*sim_);
    rec_->writeCheckpoint(*sim_);
    rec_->finishSegment(*sim_, "until");
    std::error_code ec;
    fs::remove(out + ".journal", ec);
    fs::copy_file(rec_path_, out, fs::copy_options::overwrite_existing);
    {
        // The copy's own watch holds the checkpoint's detector state while its held rows are written.
        const std::unique_ptr<PrecursorWatch> copy_watch = makePrecursorWatch(scene_);
        auto copy = Recorder::open(out);
        CheckpointInfo info;
        const State st = readCheckpoint(copy->file(), &info);
        copy->setScene(scene_);
        if (copy_watch) copy->setWatch(*copy_watch);
        copy->restoreTriggerFromCheckpoint();
        copy->rollBack(info, st.step, st.time);
        copy->beginSegment(*sim_);
        copy->drain();
        copy->finishSegment(*sim_, "until");
    }
    CommandResult r;
    r.data = where();
    r.data["file"] = out;
    r.text = fmt::format("{}: the run up to {}; continue it with `grainscope resume {}`", out, whereText(), out);
    return r;
}

CommandResult Session::walk(const std::string& word, const std::vector<std::string>& args, const std::string& rest) {
    using Snap = SnapshotEntry;
    if ((word == "next" || word == "prev") && !args.empty()) throw CommandError(fmt::format("{}: takes no arguments", word));
    std::string a = rest;
    a.erase(std::remove(a.begin(), a.end(), ' '), a.end());
    double want = 0;
    const bool by_t = a.rfind("t=", 0) == 0, by_step = a.rfind("step=", 0) == 0;
    if (word == "goto" && ((!by_t && !by_step) || !parseNumber(a.substr(by_t ? 2 : 5), want)))
        throw CommandError("goto: expected `goto t=T` (run time) or `goto step=S`");
    const std::vector<Snap> snaps = listSnapshots();
    if (snaps.empty())
        throw CommandError(fmt::format("{}: the recording has no snapshots (set output.snapshot_interval, or advance to "
                                       "the loading, whose start is one)",
                                       word));
    const std::int64_t now = sim_->state().step;
    const Snap* pick = nullptr;
    if (word == "next") {
        for (const Snap& s : snaps)
            if (s.step > now) {
                pick = &s;
                break;
            }
        if (!pick) throw CommandError(fmt::format("next: no snapshot after step {} (the last is step {}, t = {:.6f})", now,
                                                  snaps.back().step, snaps.back().t));
    } else if (word == "prev") {
        for (const Snap& s : snaps)
            if (s.step < now) pick = &s;
        if (!pick) throw CommandError(fmt::format("prev: no snapshot before step {} (the first is step {}, t = {:.6f})",
                                                  now, snaps.front().step, snaps.front().t));
    } else {
        for (const Snap& s : snaps)
            if (!pick || std::abs((by_t ? s.t : double(s.step)) - want) < std::abs((by_t ? pick->t : double(pick->step)) - want))
                pick = &s;
    }
    // The snapshot from its recording (this one, or one this branch continues), the loading's
    // start from the recording that has it.
    const RunFileReader here(rec_->file(), rec_path_);
    std::vector<std::unique_ptr<RunFileReader>> opened; // read-only, closed at the end of the walk
    auto reader = [&](const std::string& path) -> const RunFileReader& {
        if (path == rec_path_) return here;
        for (const auto& o : opened)
            if (o->path() == path) return *o;
        opened.push_back(std::make_unique<RunFileReader>(path));
        return *opened.back();
    };
    const SnapshotData d = reader(pick->path).snapshotByName(pick->name);
    *sim_ = simulationFromSnapshot(d, scene_, reader(loadingStartFile(pick->path)).file());
    rebuildLog(d.t);
    at_snapshot_ = true;
    snapshot_step_ = d.step;
    broken_ = false;
    CommandResult r;
    r.data = where();
    r.data["snapshot"] = pick->name;
    r.data["snapshots"] = snaps.size();
    r.data["branch"] = pick->branch;
    r.text = fmt::format("snapshot step {} ({} of {}): {}; advancing from here records a new branch (the state rebuilt "
                         "from the snapshot: walls at rest, springs from the recorded forces)",
                         pick->step, (pick - snaps.data()) + 1, snaps.size(), whereText());
    return r;
}

CommandResult Session::set(const std::vector<std::string>& args) {
    CommandResult r;
    // A key's value in a scene, as the scene's TOML writes it ("(default)" when it has none).
    auto valueIn = [](const toml::table& t, const std::string& section, const std::string& key) -> std::string {
        const toml::node* sec = t.get(section);
        const toml::node* v = sec && sec->is_table() ? sec->as_table()->get(key) : nullptr;
        if (!v) return "(default)";
        std::ostringstream s;
        if (const auto d = v->value<double>(); d && v->is_floating_point()) return fmt::format("{}", *d);
        v->visit([&s](auto&& x) { s << x; });
        return s.str();
    };
    if (args.empty()) {
        const toml::table t = toml::parse(sceneToToml(scene_));
        json values = json::object();
        for (const std::string& k : changeableKeys()) {
            const auto dot = k.find('.');
            const std::string section = k.substr(0, dot), key = k.substr(dot + 1);
            if (key != "*") {
                values[k] = valueIn(t, section, key);
            } else if (const toml::node* sec = t.get(section); sec && sec->is_table()) {
                for (const auto& [name, node] : *sec->as_table()) // a whole section: the keys the scene has
                    values[section + "." + std::string(name.str())] = valueIn(t, section, std::string(name.str()));
            }
        }
        r.data["changeable"] = changeableKeys();
        r.data["values"] = values;
        r.text = fmt::format("may change mid-run: {}", fmt::join(changeableKeys(), ", "));
        return r;
    }
    if (args.size() < 2 || args[0].find('.') == std::string::npos)
        throw CommandError("set: expected `set section.key value` (e.g. set integrator.dt 1e-5); `set` alone lists "
                           "what may change");
    std::string value;
    for (std::size_t k = 1; k < args.size(); ++k) value += (k > 1 ? " " : "") + args[k];
    const Override o = parseOverride(args[0] + "=" + value);
    auto current = [&](const SceneParams& p) -> std::string {
        return valueIn(toml::parse(sceneToToml(p)), o.section, o.key);
    };
    const SceneParams next = changedScene(scene_, {o}, "set");
    const std::string before = current(scene_), after = current(next);
    const double dt0 = sim_->dt();
    sim_->setParams(next);
    if (!at_snapshot_) rec_->updateScene(next);
    scene_ = next;
    r.data = where();
    r.data["key"] = o.section + "." + o.key;
    r.data["old"] = before;
    r.data["new"] = after;
    r.text = fmt::format("{}.{}: {} -> {}", o.section, o.key, before, after);
    if (sim_->dt() != dt0) r.text += fmt::format(" (dt {:.6g} -> {:.6g})", dt0, sim_->dt());
    return r;
}

} // namespace gs
