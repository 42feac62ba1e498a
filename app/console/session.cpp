#include "session.h"
#include "session_internal.h"

#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "scene/param_changes.h"
#include "runfile/run_file.h"
#include "engine/runner.h"
#include "scene/scene_file.h"
#include "engine/setup.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

namespace gs {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace session_detail;

namespace {

std::vector<std::string> splitWords(const std::string& s) {
    std::istringstream in(s);
    std::vector<std::string> out;
    for (std::string w; in >> w;) out.push_back(w);
    return out;
}

struct CommandHelp {
    const char* name;
    const char* usage;
    const char* what;
};

const CommandHelp kCommands[] = {
    {"step", "step N", "advance N time steps"},
    {"run", "run T", "advance T of simulated time"},
    {"until", "until EXPR | until precursor | until failure",
     "advance to the first step at which EXPR holds (series columns, numbers, + - * /, < <= > >= == !=, and/or/not, "
     "abs(x), max(NAME) and min(NAME) over the run so far; evaluated after every step), or to the confirmation of the "
     "next precursor (the row at which the detector of /events/precursors confirms it), or to the failure step"},
    {"show", "show", "the current observables (every series column)"},
    {"get", "get EXPR", "the value of an expression now (e.g. get sliding, get max(ekin), get f_over_f0 - 1)"},
    {"events", "events", "the loading start, the precursors found so far (and one still open) and the failure"},
    {"contacts", "contacts near X Y R", "the contacts whose contact point lies within R of (X, Y): disks, status, forces"},
    {"grain", "grain I", "disk I's state (position, velocity, spin, kinetic energy) and its contacts"},
    {"pick", "pick X Y", "the disk at the point (X, Y) of the packing (the one whose edge is nearest), as `grain` shows it"},
    {"series", "series NAME...", "the regular rows of the recording so far: the columns NAME (e.g. series t sliding ekin)"},
    {"snapshots", "snapshots", "the snapshots of the recording (step, t): what next, prev and goto walk"},
    {"view", "view V", "the view of snap and record: ke, ke-hot, velocity, sliding, boxes, forces, status, rotation, "
                       "displacement"},
    {"zoom", "zoom x0 y0 x1 y1 | zoom off", "draw exactly this rectangle of the packing (y up), or all of it"},
    {"snap", "snap FILE.png", "draw the current state in the current view into a PNG (render.size, render.hud)"},
    {"record", "record FILE.mp4 [every N | every t=T] | record stop",
     "film the current view into an MP4: one frame now and one at the end of every advancing command, or every N "
     "steps / every T of simulated time while advancing; `record stop` finishes the file"},
    {"mark", "mark NAME", "keep the whole state in memory under NAME (simulation, recording, bookkeeping)"},
    {"rewind", "rewind NAME", "return to mark NAME bit-identically (the recording is cut back to it)"},
    {"save", "save FILE.h5 [--force]", "write the run so far as a run file that `grainscope resume` continues"},
    {"next", "next", "go to the next snapshot of the recording"},
    {"prev", "prev", "go to the previous snapshot of the recording"},
    {"goto", "goto t=T | goto step=S", "go to the snapshot nearest to run time T (or step S)"},
    {"set", "set section.key value | set", "change a parameter from now on (load rate, time step, damping, checks, "
                                           "output cadences, render settings); `set` alone lists what may change"},
    {"help", "help [COMMAND]", "this list, or one command's help"},
    {"quit", "quit", "end the session (also exit, or end of input)"},
};

} // namespace

json CommandResult::toJson() const {
    json j = data.is_object() ? data : json::object();
    j["command"] = command;
    j["ok"] = ok;
    if (ok) j["text"] = text;
    else j["error"] = error;
    if (interrupted) j["interrupted"] = true;
    return j;
}

// ---------------------------------------------------------------------------
// What the session keeps
// ---------------------------------------------------------------------------

// Watches an advance: keeps the session's bookkeeping, and stops it when its rule holds.
class Session::Watch : public Observer {
public:
    enum class Rule { None, Steps, Time, Condition, Precursor, Failure };
    Watch(Session& s, Rule rule) : s_(s), rule_(rule), started0_(s.log_.started) {}

    long long steps_wanted = 0;
    std::optional<Expression> condition;
    long long steps = 0;
    std::string stopped; // why it stopped itself ("" = it did not)
    double value = kNaN; // the condition's values when it held (for the result)

    Needs needs() const override { return kQState | kQContacts | kQEkin; }
    void onSample(const Simulation& sim, const Sample& s) override {
        if (!s.regular) return;
        // The run's watch heard of this row first: a precursor it confirmed here is counted.
        s_.onRegularRow(s, sim.state().protocol.phase, s_.watch_.get());
        if (rule_ == Rule::Precursor && s_.log_.started > started0_) stop("precursor");
    }
    void onPhase(const Simulation& sim, Phase phase) override {
        if (phase == Phase::Loading) s_.log_.ctx.setReference(collectSnapshot(sim));
    }
    void onFailure(const Simulation&) override {
        if (rule_ == Rule::Failure) stop("failure");
    }
    std::int64_t stepEvery(const Simulation&) const override {
        // `until precursor` under the averaged rule: its watch confirms on the step that closes
        // a cell (precursor_watch.h), between rows.
        const bool every_step = rule_ == Rule::Steps || rule_ == Rule::Condition ||
                                (rule_ == Rule::Precursor && s_.watch_ && s_.watch_->averaged()) ||
                                (s_.pic_ && s_.pic_->movie && (s_.pic_->every_steps > 0 || s_.pic_->every_time > 0));
        return every_step ? 1 : 0;
    }
    void onEvery(const Simulation& sim) override {
        ++steps;
        if (s_.pic_ && s_.pic_->movie) {
            const Picture& p = *s_.pic_;
            if ((p.every_steps > 0 && sim.state().step % p.every_steps == 0) ||
                (p.every_time > 0 && sim.state().time >= p.next_frame_t - 0.5 * sim.dt()))
                s_.addMovieFrame();
        }
        if (rule_ == Rule::Steps && steps >= steps_wanted) stop("steps");
        if (rule_ == Rule::Precursor && s_.log_.started > started0_) stop("precursor");
        if (rule_ == Rule::Condition) {
            const Sample m = measure(sim, condition->needs() | kQState);
            const auto v = sampleValues(m);
            s_.log_.extremes.include(v);
            const double r = condition->evaluate(v, s_.log_.extremes);
            if (!std::isnan(r) && r != 0) stop("condition");
        }
    }

private:
    void stop(const char* why) {
        if (!stopped.empty()) return;
        stopped = why;
        s_.interrupt_.store(true);
    }
    Session& s_;
    Rule rule_;
    int started0_; // precursors confirmed before this advance
};

// ---------------------------------------------------------------------------
// Opening
// ---------------------------------------------------------------------------

Session::~Session() {
    if (pic_ && pic_->movie) {
        try {
            pic_->movie->finish();
        } catch (const std::exception&) {
        }
    }
    pic_.reset();
    rec_.reset();
    if (!scratch_dir_.empty()) {
        std::error_code ec;
        fs::remove_all(scratch_dir_, ec);
    }
}

namespace {
std::string makeScratchDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/grainscope-step-XXXXXX";
    std::vector<char> buf(templ.begin(), templ.end());
    buf.push_back('\0');
    if (!mkdtemp(buf.data())) throw SessionError(fmt::format("cannot create a scratch directory {}", templ));
    return buf.data();
}

} // namespace

std::unique_ptr<Session> Session::open(const std::string& target, const std::vector<std::string>& sets) {
    std::unique_ptr<Session> s(new Session());
    h5::silenceErrors();
    s->pic_ = std::make_unique<Picture>();
    try {
        std::vector<Override> overrides;
        for (const auto& t : sets) overrides.push_back(parseOverride(t));
        if (!fs::exists(target)) throw SessionError(fmt::format("{}: no such file", target));
        s->scratch_dir_ = makeScratchDir();
        if (!looksLikeHdf5(target) && fs::path(target).extension() == ".h5")
            throw SessionError(fmt::format("{} is not a run file: it is not an HDF5 file (a run file begins \"GRAINSCOPE "
                                           "RUN\" and its HDF5 part); give a run file to continue or a scene (.toml) "
                                           "to start",
                                           target));
        if (!looksLikeHdf5(target)) {
            // A scene: a fresh run, recorded from its first row like `grainscope run`.
            s->scene_ = loadScene(target, overrides);
            s->watch_ = makePrecursorWatch(s->scene_);
            if (s->watch_) s->watch_->subscribe(*s);
            State initial = makeInitialState(s->scene_);
            s->sim_ = std::make_unique<Simulation>(s->scene_, std::move(initial));
            s->startRecording(s->scene_, /*fresh=*/true);
        } else {
            // A run file: its checkpoint, in a copy (the file itself is never changed).
            checkRunFilePath(target);
            openRunFile(target); // damage is told about the user's file, before any copy
            s->rec_path_ = s->scratch_dir_ + "/" + fs::path(target).filename().string();
            fs::copy_file(target, s->rec_path_);
            if (fs::exists(target + ".journal")) fs::copy_file(target + ".journal", s->rec_path_ + ".journal");
            s->rec_ = Recorder::open(s->rec_path_);
            const SceneParams scene = parseStoredScene(readSceneText(s->rec_->file(), target), target + ":/scene");
            CheckpointInfo info;
            State st = readCheckpoint(s->rec_->file(), &info);
            checkCheckpointFitsScene(st, scene, target);
            checkAppendable(s->rec_->file(), target);
            s->rec_->setScene(scene);
            s->watch_ = makePrecursorWatch(scene); // the precursor rule is fixed for the run
            if (s->watch_) {
                s->watch_->subscribe(*s);
                s->rec_->setWatch(*s->watch_);
            }
            s->rec_->restoreTriggerFromCheckpoint();
            s->rec_->rollBack(info, st.step, st.time);
            s->scene_ = scene;
            s->sim_ = std::make_unique<Simulation>(scene, std::move(st), /*forces_valid=*/true);
            if (!overrides.empty()) {
                s->scene_ = changedScene(scene, overrides, "--set");
                s->sim_->setParams(s->scene_);
                s->rec_->updateScene(s->scene_);
            }
            s->rebuildLog(s->sim_->state().time);
        }
    } catch (const SessionError&) {
        throw;
    } catch (const SceneError& e) {
        throw SessionError(e.what());
    } catch (const SetupError& e) {
        throw SessionError(fmt::format("{}: {}", target, e.what()));
    } catch (const LockError& e) {
        throw SessionError(e.what());
    } catch (const h5::H5Error& e) {
        const std::string m = e.what();
        throw SessionError(m.rfind(target, 0) == 0 ? m : target + ": " + m);
    } catch (const fs::filesystem_error& e) {
        throw SessionError(fmt::format("{}: {}", target, e.what()));
    }
    return s;
}

void Session::startRecording(const SceneParams& scene, bool fresh) {
    rec_.reset();
    rec_path_ = branch_ == 0 ? fmt::format("{}/{}.h5", scratch_dir_, scene.name)
                             : fmt::format("{}/{}-branch{}.h5", scratch_dir_, scene.name, branch_);
    rec_ = Recorder::create(rec_path_, scene);
    if (watch_) {
        if (!fresh) { // a branch: a new recording, whose watch starts afresh (as its file's rows do)
            watch_->reset();
            if (log_.precursor_open) { // the earlier recording's open event ends at the snapshot
                log_.precursors.push_back(log_.open);
                log_.precursor_open = false;
            }
        }
        rec_->setWatch(*watch_);
    }
    rec_->beginSegment(*sim_);
    if (fresh) {
        log_ = SessionLog{};
        log_.ctx.title = scene.name;
        Watch w(*this, Watch::Rule::None);
        sampleNow(*sim_, observers({rec_.get(), &w}));
    } else {
        // The bookkeeping has this row already (the snapshot's); the new watch's first row starts nothing.
        sampleNow(*sim_, observers({rec_.get()}));
    }
    rec_->writeCheckpoint(*sim_);
    rec_->finishSegment(*sim_, "until");
}

// A walk put the session on a snapshot; advancing from it records a new branch, which
// continues the past of that snapshot (its lineage).
void Session::startBranch() {
    if (!at_snapshot_) return;
    lineage_ = lineageAt(snapshot_step_, sim_->state().time);
    ++branch_;
    startRecording(scene_, /*fresh=*/false);
    at_snapshot_ = false;
}

void Session::onRegularRow(const Sample& s, Phase phase, const PrecursorWatch* watch) {
    log_.extremes.include(sampleValues(s));
    log_.last = s;
    log_.has_last = true;
    if (phase == Phase::Loading) log_.ctx.history.push_back(
        {static_cast<float>(s.f_over_f0), static_cast<float>(s.sliding), static_cast<float>(s.ekin)});
    if (log_.precursor_open && watch && watch->active()) log_.open = watch->current(); // its extremes so far
}

void Session::onPrecursorStart(const Precursor& so_far) {
    ++log_.started;
    log_.precursor_open = true;
    log_.open = so_far;
}

void Session::onPrecursorEnd(const Precursor& record, PrecursorClose) {
    log_.precursors.push_back(record);
    log_.precursor_open = false;
}

std::vector<Observer*> Session::observers(std::vector<Observer*> others) const {
    if (watch_) others.insert(others.begin(), watch_.get());
    return others;
}

Session::Lineage Session::lineageAt(std::int64_t step, double t) const {
    constexpr double eps = 1e-12;
    Lineage l;
    for (const SnapshotEntry& s : listSnapshots())
        if (s.step <= step) l.snaps.push_back(s);
    for (const Sample& s : recordedRows())
        if (s.t < t - eps) l.rows.push_back(s);
    const RunFileReader f(rec_->file(), rec_path_);
    for (const PrecursorRow& c : lineage_.cells)
        if (c.t < t - eps) l.cells.push_back(c);
    for (const PrecursorRow& c : f.cells().value_or(std::vector<PrecursorRow>{}))
        if (c.t < t - eps) l.cells.push_back(c);
    if (const auto ev = f.event(layout::event::kLoadingStart); ev && ev->number(layout::event::kT) <= t + eps)
        l.loading_file = rec_path_;
    else if (lineage_.reference.loading_started && lineage_.reference.t_load_start <= t + eps)
        l.loading_file = lineage_.loading_file;
    if (const auto ev = f.event(layout::event::kFailure); ev && ev->number(layout::event::kT) <= t + eps)
        l.t_failure = ev->number(layout::event::kT);
    else if (lineage_.t_failure <= t + eps)
        l.t_failure = lineage_.t_failure;
    if (log_.ctx.loading_started && log_.ctx.t_load_start <= t + eps) {
        l.reference = log_.ctx;
        l.reference.history.clear();
        l.reference.history_t.clear();
        l.reference.previous_status.clear();
    }
    return l;
}

std::string Session::loadingStartFile(const std::string& snapshot_file) const {
    if (snapshot_file != rec_path_ && RunFileReader(snapshot_file).hasEvent(layout::event::kLoadingStart))
        return snapshot_file;
    if (RunFileReader(rec_->file(), rec_path_).hasEvent(layout::event::kLoadingStart)) return rec_path_;
    return lineage_.loading_file.empty() ? snapshot_file : lineage_.loading_file;
}

// Every row of this state's past: the lineage's, those written to the recording's /series and
// those its trigger still holds.
std::vector<Sample> Session::recordedRows() const {
    const RunFileReader f(rec_->file(), rec_path_);
    const auto& names = sampleNames();
    std::vector<std::vector<double>> cols(names.size());
    std::size_t rows = 0;
    for (std::size_t k = 0; k < names.size(); ++k) {
        cols[k] = f.columnOrEmpty(names[k]);
        rows = std::max(rows, cols[k].size());
    }
    std::vector<Sample> all = lineage_.rows;
    all.reserve(all.size() + rows);
    for (std::size_t r = 0; r < rows; ++r) {
        std::vector<double> v(names.size(), kNaN);
        for (std::size_t k = 0; k < names.size(); ++k)
            if (r < cols[k].size()) v[k] = cols[k][r];
        Sample s;
        setSampleValues(s, v);
        s.regular = s.dense == 0;
        all.push_back(s);
    }
    for (const Sample& h : rec_->heldRows())
        if (all.empty() || h.t > all.back().t) all.push_back(h);
    return all;
}

std::vector<std::vector<double>> Session::regularColumns(const std::vector<std::size_t>& cols, double now) const {
    constexpr double eps = 1e-12;
    const auto& names = sampleNames();
    std::vector<std::vector<double>> out(cols.size());
    auto add = [&](const Sample& s) {
        if (!s.regular || s.t > now + eps) return;
        const auto v = sampleValues(s);
        for (std::size_t c = 0; c < cols.size(); ++c) out[c].push_back(v[cols[c]]);
    };
    for (const Sample& s : lineage_.rows) add(s);
    const RunFileReader f(rec_->file(), rec_path_);
    const std::vector<double> t = f.columnOrEmpty(layout::series::kT), dense = f.columnOrEmpty(layout::series::kDense);
    std::vector<std::vector<double>> read(cols.size());
    for (std::size_t c = 0; c < cols.size(); ++c) read[c] = f.columnOrEmpty(names[cols[c]]);
    double last_t = lineage_.rows.empty() ? -std::numeric_limits<double>::infinity() : lineage_.rows.back().t;
    for (std::size_t r = 0; r < t.size(); ++r) {
        last_t = t[r];
        if ((r < dense.size() && dense[r] != 0) || t[r] > now + eps) continue;
        for (std::size_t c = 0; c < cols.size(); ++c) out[c].push_back(r < read[c].size() ? read[c][r] : kNaN);
    }
    for (const Sample& h : rec_->heldRows())
        if (h.t > last_t) {
            add(h);
            last_t = h.t;
        }
    return out;
}

// The bookkeeping of the run up to time t, from the recording's rows (those written and
// those its trigger still holds).
void Session::rebuildLog(double t) {
    log_ = SessionLog{};
    const RunFileReader f(rec_->file(), rec_path_);
    log_.ctx = contextFromFile(f, scene_, t);
    if (!log_.ctx.loading_started && lineage_.reference.loading_started) log_.ctx = lineage_.reference; // a branch's
    log_.ctx.history.clear();
    log_.ctx.history_t.clear();
    double t_failure = lineage_.t_failure;
    if (const auto failure = f.event(layout::event::kFailure)) t_failure = failure->number(layout::event::kT);
    // The events from a replay of those rows (the run's watch keeps its own state: the
    // checkpoint's, or a branch's fresh one).
    std::unique_ptr<PrecursorWatch> replay = makePrecursorWatch(scene_);
    if (replay) replay->subscribe(*this);
    const std::vector<Sample> all = recordedRows();
    // The averaged rule's cells, each replayed before the first row at or after its end (the
    // step that closed it came no later than that row).
    std::vector<PrecursorRow> cells;
    if (replay && replay->averaged()) {
        cells = lineage_.cells;
        for (const PrecursorRow& c : f.cells().value_or(std::vector<PrecursorRow>{})) cells.push_back(c);
    }
    const double half = replay ? replay->params().cell / 2 : 0;
    std::size_t next_cell = 0;
    for (const Sample& s : all) {
        if (!s.regular || s.t > t + 1e-12) continue;
        const Phase phase = static_cast<Phase>(static_cast<int>(s.phase));
        while (next_cell < cells.size() && cells[next_cell].t + half <= s.t + 1e-12) replay->observeCell(cells[next_cell++]);
        if (replay) replay->observe(s, phase, s.t >= t_failure);
        onRegularRow(s, phase, replay.get());
    }
}

// ---------------------------------------------------------------------------
// Commands
// ---------------------------------------------------------------------------

std::vector<std::string> Session::commandNames() {
    std::vector<std::string> out;
    for (const auto& c : kCommands) out.emplace_back(c.name);
    return out;
}

std::string Session::help(const std::string& command) {
    if (!command.empty()) {
        for (const auto& c : kCommands)
            if (command == c.name) return fmt::format("{}\n  {}\n", c.usage, c.what);
        throw CommandError(fmt::format("help {}: no such command; the commands: {}", command,
                                       fmt::join(commandNames(), ", ")));
    }
    std::string out = "Commands (help COMMAND for one):\n";
    for (const auto& c : kCommands) out += fmt::format("  {:<44} {}\n", c.usage, c.what);
    return out;
}

CommandResult Session::execute(const std::string& line) {
    std::string text = line;
    if (const auto hash = text.find('#'); hash != std::string::npos) text.resize(hash);
    const auto words = splitWords(text);
    CommandResult r;
    if (words.empty()) return r;
    const std::string word = words[0];
    const std::vector<std::string> args(words.begin() + 1, words.end());
    std::string rest;
    if (const auto p = text.find(word); p != std::string::npos) rest = text.substr(p + word.size());
    rest.erase(0, rest.find_first_not_of(" \t"));
    while (!rest.empty() && std::isspace(static_cast<unsigned char>(rest.back()))) rest.pop_back();
    try {
        r = run(word, args, rest);
    } catch (const CommandError& e) {
        r.ok = false;
        r.error = e.what();
    } catch (const ExpressionError& e) {
        r.ok = false;
        r.error = fmt::format("{}: {}", word, e.what());
    } catch (const SceneError& e) {
        r.ok = false;
        r.error = e.what();
    } catch (const std::invalid_argument& e) { // parseView and friends name the value
        r.ok = false;
        r.error = fmt::format("{}: {}", word, e.what());
    } catch (const h5::H5Error& e) {
        r.ok = false;
        r.error = fmt::format("{}: the recording {}: {}", word, rec_path_, e.what());
    } catch (const std::exception& e) { // PNG, movie or GL failures name their path
        r.ok = false;
        r.error = fmt::format("{}: {}", word, e.what());
    }
    r.command = word;
    return r;
}

CommandResult Session::run(const std::string& word, const std::vector<std::string>& args, const std::string& rest) {
    auto noArguments = [&] {
        if (!args.empty()) throw CommandError(fmt::format("{}: takes no arguments", word));
    };
    if (word == "step" || word == "run" || word == "until") return advance(word, args, rest);
    if (word == "show") {
        noArguments();
        return show();
    }
    if (word == "get") return get(rest);
    if (word == "events") {
        noArguments();
        return events();
    }
    if (word == "contacts") return contactsNear(args);
    if (word == "grain") return grain(args);
    if (word == "pick") return pick(args);
    if (word == "series") return series(args);
    if (word == "snapshots") return snapshots(args);
    if (word == "view") return view(args);
    if (word == "zoom") return zoom(args);
    if (word == "snap") return snap(args);
    if (word == "record") return record(args);
    if (word == "mark") return mark(args);
    if (word == "rewind") return rewind(args);
    if (word == "save") return save(args);
    if (word == "next" || word == "prev" || word == "goto") return walk(word, args, rest);
    if (word == "set") return set(args);
    if (word == "help") {
        if (args.size() > 1) throw CommandError("help: expected `help [COMMAND]`");
        CommandResult r;
        r.text = help(args.empty() ? "" : args[0]);
        r.data["commands"] = commandNames();
        return r;
    }
    if (word == "quit" || word == "exit") {
        CommandResult r;
        r.quit = true;
        r.text = "bye";
        return r;
    }
    throw CommandError(fmt::format("unknown command '{}'; the commands: {} (help COMMAND for one)", word,
                                   fmt::join(commandNames(), ", ")));
}

json Session::where() const {
    const State& st = sim_->state();
    json j;
    j["t"] = st.time;
    j["step"] = st.step;
    j["phase"] = phaseName(st.protocol.phase);
    if (scene_.type == SceneType::Biaxial) {
        j["f_over_f0"] = st.walls.f_applied_y / scene_.walls.f0;
        j["strain"] = sim_->strain();
        j["t_load"] = st.protocol.phase == Phase::Loading ? st.time - st.protocol.t_load_start : 0.0;
    }
    j["failed"] = st.protocol.failed;
    j["done"] = st.protocol.done;
    j["at_snapshot"] = at_snapshot_;
    j["dt"] = sim_->dt();
    return j;
}

std::string Session::whereText() const {
    const State& st = sim_->state();
    std::string s = fmt::format("t = {:.6f}, step {}, {}", st.time, st.step, phaseName(st.protocol.phase));
    if (scene_.type == SceneType::Biaxial && st.protocol.phase == Phase::Loading)
        s += fmt::format(", f/f0 = {:.5f}, strain = {:.5f}", st.walls.f_applied_y / scene_.walls.f0, sim_->strain());
    if (st.protocol.failed) s += " (failed)";
    return s;
}

CommandResult Session::advance(const std::string& word, const std::vector<std::string>& args, const std::string& rest) {
    if (broken_)
        throw CommandError(fmt::format("{}: the last advance failed numerically and its state is unusable; rewind to a "
                                       "mark or goto a snapshot first",
                                       word));
    Watch::Rule rule = Watch::Rule::None;
    long long steps_wanted = 0;
    std::optional<Expression> condition;
    RunControl control;
    std::string what;
    if (word == "step") {
        long long n = 0;
        if (args.size() != 1 || !parseCount(args[0], n) || n < 1)
            throw CommandError("step: expected `step N` with a whole number N >= 1 of time steps");
        rule = Watch::Rule::Steps;
        what = fmt::format("{} steps", n);
        steps_wanted = n;
    } else if (word == "run") {
        double T = 0;
        if (args.size() != 1 || !parseNumber(args[0], T) || T <= 0)
            throw CommandError("run: expected `run T` with a simulated time T > 0");
        rule = Watch::Rule::Time;
        control.until = sim_->state().time + T;
        what = fmt::format("t += {}", T);
    } else {
        if (rest.empty())
            throw CommandError("until: expected `until EXPR` (e.g. until f_over_f0 >= 1.7), `until precursor` or "
                               "`until failure`");
        if (rest == "precursor") {
            if (!watch_)
                throw CommandError("until precursor: this run detects no precursors (events.precursors is off, or the "
                                   "scene is not biaxial)");
            if (sim_->state().protocol.failed)
                throw CommandError("until precursor: the packing has failed; no precursor comes after failure");
            rule = Watch::Rule::Precursor;
            what = "the next precursor";
        } else if (rest == "failure") {
            if (scene_.type != SceneType::Biaxial) throw CommandError("until failure: only biaxial scenes fail");
            if (sim_->state().protocol.failed)
                throw CommandError(fmt::format("until failure: the packing failed already at t = {:.6f} (f/f0 = {:.5f})",
                                               sim_->state().protocol.t_failure,
                                               sim_->state().protocol.f_over_f0_failure));
            rule = Watch::Rule::Failure;
            what = "failure";
        } else {
            Expression e = Expression::parse(rest);
            if (!e.isCondition())
                throw CommandError(fmt::format("until {}: a condition needs a comparison (<, <=, >, >=, ==, !=), e.g. "
                                               "until {} >= 1",
                                               rest, rest));
            rule = Watch::Rule::Condition;
            what = rest;
            // Holding already: nothing to advance.
            const Sample m = measure(*sim_, e.needs() | kQState);
            const auto v = sampleValues(m);
            Extremes x = log_.extremes;
            x.include(v);
            const double r0 = e.evaluate(v, x);
            if (!std::isnan(r0) && r0 != 0) {
                CommandResult r;
                r.data = where();
                r.data["steps"] = 0;
                r.data["wall_s"] = 0.0;
                r.data["stopped"] = "condition";
                r.data["condition"] = rest;
                r.text = fmt::format("{} holds already: {}", rest, whereText());
                return r;
            }
            condition = std::move(e);
        }
    }
    if (sim_->done())
        throw CommandError(fmt::format("{}: the run reached its stop condition at t = {:.6f}; rewind to a mark, goto a "
                                       "snapshot, or change load.stop_strain / load.max_time with set",
                                       word, sim_->state().time));
    startBranch();
    Watch watch(*this, rule);
    watch.steps_wanted = steps_wanted;
    watch.condition = condition;
    interrupt_.store(false);
    control.interrupt = &interrupt_;
    const std::int64_t step0 = sim_->state().step;
    const auto t0 = std::chrono::steady_clock::now();
    StopReason why;
    try {
        rec_->beginSegment(*sim_);
        why = gs::run(*sim_, observers({rec_.get(), &watch}), control);
        if (why == StopReason::Done) {
            if (watch_) watch_->close(); // an event still open ends with the run (recording and bookkeeping)
            rec_->drain();
            rec_->writeSnapshot(*sim_);
            rec_->writeCheckpoint(*sim_);
        }
        rec_->finishSegment(*sim_, why == StopReason::Done ? "done" : "until");
    } catch (const NumericalError& e) {
        broken_ = true;
        interrupt_.store(false);
        throw CommandError(fmt::format("{}: numerical failure: {}; the state is unusable: rewind to a mark (with a "
                                       "smaller integrator.dt, say) or goto a snapshot",
                                       word, e.what()));
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool sigint = why == StopReason::Interrupted && watch.stopped.empty();
    interrupt_.store(false);
    std::string stopped = why == StopReason::Done ? "end" : why == StopReason::Until ? "time" : sigint ? "interrupted"
                                                                                                    : watch.stopped;
    if (pic_->movie && pic_->every_steps == 0 && pic_->every_time == 0) addMovieFrame();
    CommandResult r;
    r.interrupted = sigint;
    r.data = where();
    r.data["steps"] = sim_->state().step - step0;
    r.data["stopped"] = stopped;
    r.data["wall_s"] = wall;
    if (rule == Watch::Rule::Condition) r.data["condition"] = what;
    std::string why_text;
    if (stopped == "end") why_text = "the run reached its stop condition";
    else if (stopped == "interrupted") why_text = "interrupted (Ctrl-C)";
    else if (stopped == "condition") why_text = fmt::format("{} holds", what);
    else if (stopped == "precursor") {
        why_text = fmt::format("precursor {} confirmed (onset t = {:.6f}, f/f0 = {:.5f}, M_s {} -> {})", log_.started - 1,
                               log_.open.t_start, log_.open.f_over_f0, log_.open.sliding_before, log_.open.sliding_min);
        r.data["precursor"] = {{"index", log_.started - 1},
                               {"t_start", log_.open.t_start},
                               {"f_over_f0", log_.open.f_over_f0},
                               {"sliding_before", log_.open.sliding_before},
                               {"sliding_min", log_.open.sliding_min}};
    } else if (stopped == "failure") why_text = "the failure strain was crossed";
    else why_text = "done";
    if ((rule == Watch::Rule::Precursor || rule == Watch::Rule::Failure || rule == Watch::Rule::Condition) &&
        stopped == "end")
        why_text = fmt::format("the run reached its stop condition before {}", what);
    r.text = fmt::format("{} steps ({:.2f} s){}{}; {}", sim_->state().step - step0, wall, why_text.empty() ? "" : ": ",
                         why_text, whereText());
    return r;
}

} // namespace gs
