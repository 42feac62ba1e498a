#include "session.h"

#include "checkpoint.h"
#include "h5.h"
#include "movie.h"
#include "param_changes.h"
#include "png.h"
#include "renderer.h"
#include "run_file.h"
#include "runner.h"
#include "scene_file.h"
#include "setup.h"
#include "snapshot_state.h"
#include "views.h"

#include <fmt/format.h>
#include <toml++/toml.h>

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

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A JSON number, or null for NaN and infinities (JSON has neither).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

const char* phaseName(Phase p) {
    switch (p) {
    case Phase::GlobalDamping: return "global damping";
    case Phase::ParticleDamping: return "grain damping";
    case Phase::Loading: return "loading";
    case Phase::Free: return "free";
    }
    return "?";
}

std::vector<std::string> splitWords(const std::string& s) {
    std::istringstream in(s);
    std::vector<std::string> out;
    for (std::string w; in >> w;) out.push_back(w);
    return out;
}

bool parseNumber(const std::string& s, double& out) {
    char* end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return !s.empty() && *end == '\0' && std::isfinite(out);
}

bool parseCount(const std::string& s, long long& out) {
    char* end = nullptr;
    errno = 0;
    out = std::strtoll(s.c_str(), &end, 10);
    return !s.empty() && *end == '\0' && errno == 0;
}

// A user's mistake in a command: reported, the session goes on.
class CommandError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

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

struct Session::Mark {
    Simulation sim;
    SessionLog log;
    RecorderMark rec;
    int branch = 0;
};

struct Session::Picture {
    render::View view = render::View::Ke;
    bool has_zoom = false;
    double zoom[4] = {0, 0, 1, 1};
    std::unique_ptr<render::Renderer> renderer;
    render::RenderSettings made_with;
    // recording
    std::unique_ptr<render::MovieWriter> movie;
    render::View movie_view = render::View::Ke;
    std::string movie_path;
    std::int64_t every_steps = 0; // 0: one frame per advancing command
    double every_time = 0;        // > 0: every this much simulated time
    double next_frame_t = 0;
    FrameContext movie_ctx;       // status changes between frames
};

// Watches an advance: keeps the session's bookkeeping, and stops it when its rule holds.
class Session::Watch : public Observer {
public:
    enum class Rule { None, Steps, Time, Condition, Precursor, Failure };
    Watch(Session& s, Rule rule) : s_(s), rule_(rule) {}

    long long steps_wanted = 0;
    std::optional<Expression> condition;
    long long steps = 0;
    std::string stopped; // why it stopped itself ("" = it did not)
    double value = kNaN; // the condition's values when it held (for the result)

    Needs needs() const override { return kQState | kQContacts | kQEkin; }
    void onSample(const Simulation& sim, const Sample& s) override {
        if (!s.regular) return;
        const int before = s_.log_.started;
        s_.onRegularRow(s, sim.state().protocol.phase, sim.state().protocol.failed);
        if (rule_ == Rule::Precursor && s_.log_.started > before) stop("precursor");
    }
    void onPhase(const Simulation& sim, Phase phase) override {
        if (phase == Phase::Loading) s_.log_.ctx.setReference(collectSnapshot(sim));
    }
    void onFailure(const Simulation&) override {
        if (rule_ == Rule::Failure) stop("failure");
    }
    std::int64_t stepEvery(const Simulation&) const override {
        const bool every_step = rule_ == Rule::Steps || rule_ == Rule::Condition ||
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

bool looksLikeHdf5(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    // The HDF5 signature at 0 or after a user block (grainscope's is 512 bytes).
    unsigned char head[520] = {};
    const std::size_t n = std::fread(head, 1, sizeof head, f);
    std::fclose(f);
    auto at = [&](std::size_t o) {
        return n >= o + 4 && head[o] == 0x89 && head[o + 1] == 'H' && head[o + 2] == 'D' && head[o + 3] == 'F';
    };
    return at(0) || at(512);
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
        if (!looksLikeHdf5(target)) {
            // A scene: a fresh run, recorded from its first row like `grainscope run`.
            s->scene_ = loadScene(target, overrides);
            State initial = makeInitialState(s->scene_);
            s->sim_ = std::make_unique<Simulation>(s->scene_, std::move(initial));
            s->startRecording(s->scene_, /*fresh=*/true);
        } else {
            // A run file: its checkpoint, in a copy (the file itself is never changed).
            checkRunFilePath(target);
            s->rec_path_ = s->scratch_dir_ + "/" + fs::path(target).filename().string();
            fs::copy_file(target, s->rec_path_);
            if (fs::exists(target + ".journal")) fs::copy_file(target + ".journal", s->rec_path_ + ".journal");
            s->rec_ = Recorder::open(s->rec_path_);
            const SceneParams scene = parseScene(readSceneText(s->rec_->file(), target), target + ":/scene");
            CheckpointInfo info;
            State st = readCheckpoint(s->rec_->file(), &info);
            checkCheckpointFitsScene(st, scene, target);
            checkAppendable(s->rec_->file(), target);
            s->rec_->setScene(scene);
            s->rec_->restoreTrigger(h5::openGroup(s->rec_->file(), newestCheckpoint(s->rec_->file())));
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
    rec_->beginSegment(*sim_);
    if (fresh) {
        log_ = SessionLog{};
        if (scene.events.precursors && scene.type == SceneType::Biaxial)
            log_.detector.emplace(PrecursorParams{scene.events.threshold, scene.events.recovery, scene.events.window});
        log_.ctx.title = scene.name;
        Watch w(*this, Watch::Rule::None);
        sampleNow(*sim_, {rec_.get(), &w});
    } else {
        sampleNow(*sim_, {rec_.get()}); // the bookkeeping has this row already (the snapshot's)
    }
    rec_->writeCheckpoint(*sim_);
    rec_->finishSegment(*sim_, "until");
}

// A walk put the session on a snapshot; advancing from it records a new branch.
void Session::startBranch() {
    if (!at_snapshot_) return;
    ++branch_;
    startRecording(scene_, /*fresh=*/false);
    at_snapshot_ = false;
}

void Session::onRegularRow(const Sample& s, Phase phase, bool failed) {
    log_.extremes.include(sampleValues(s));
    log_.last = s;
    log_.has_last = true;
    if (phase == Phase::Loading) log_.ctx.history.push_back(
        {static_cast<float>(s.f_over_f0), static_cast<float>(s.sliding), static_cast<float>(s.ekin)});
    if (!log_.detector || phase != Phase::Loading) return;
    if (failed) { // the detector is fed no rows after failure: an open event ends (as the recorder's)
        if (log_.detector->active())
            if (auto open = log_.detector->finish()) {
                log_.precursors.push_back(*open);
                log_.precursor_open = false;
            }
        return;
    }
    PrecursorRow row{s.t, s.f_over_f0, s.sliding, s.ekin, s.stiffness, s.ttest};
    const PrecursorEvent e = log_.detector->feed(row);
    if (e.kind == PrecursorEvent::Kind::Started) {
        ++log_.started;
        log_.precursor_open = true;
        log_.open = e.record;
    } else if (e.kind == PrecursorEvent::Kind::Ended) {
        log_.precursors.push_back(e.record);
        log_.precursor_open = false;
    } else if (log_.precursor_open) {
        log_.open = log_.detector->current();
    }
}

// The bookkeeping of the run up to time t, from the recording's rows (those written and
// those its trigger still holds).
void Session::rebuildLog(double t) {
    log_ = SessionLog{};
    if (scene_.events.precursors && scene_.type == SceneType::Biaxial)
        log_.detector.emplace(PrecursorParams{scene_.events.threshold, scene_.events.recovery, scene_.events.window});
    hid_t f = rec_->file();
    log_.ctx = contextFromFile(f, scene_, t);
    log_.ctx.history.clear();
    log_.ctx.history_t.clear();
    const auto& names = sampleNames();
    std::vector<std::vector<double>> cols(names.size());
    std::size_t rows = 0;
    for (std::size_t k = 0; k < names.size(); ++k) {
        const std::string p = "series/" + names[k];
        if (h5::exists(f, p)) {
            cols[k] = h5::readDoubles(f, p);
            rows = std::max(rows, cols[k].size());
        }
    }
    double t_failure = std::numeric_limits<double>::infinity();
    if (h5::exists(f, "events/failure")) t_failure = h5::getAttrDouble(h5::openGroup(f, "events/failure"), "t");
    std::vector<Sample> all;
    for (std::size_t r = 0; r < rows; ++r) {
        std::vector<double> v(names.size(), kNaN);
        for (std::size_t k = 0; k < names.size(); ++k)
            if (r < cols[k].size()) v[k] = cols[k][r];
        Sample s;
        setSampleValues(s, v);
        s.regular = s.dense == 0;
        all.push_back(s);
    }
    for (const Sample& h : rec_->mark(*sim_).held_rows)
        if (all.empty() || h.t > all.back().t) all.push_back(h);
    for (const Sample& s : all) {
        if (!s.regular || s.t > t + 1e-12) continue;
        onRegularRow(s, static_cast<Phase>(static_cast<int>(s.phase)), s.t >= t_failure);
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
    auto need = [&](std::size_t n, const char* usage) {
        if (args.size() != n) throw CommandError(fmt::format("{}: expected `{}`", word, usage));
    };
    if (word == "step" || word == "run" || word == "until") return advance(word, args, rest);
    if (word == "show") return need(0, "show"), show();
    if (word == "get") return get(rest);
    if (word == "events") return need(0, "events"), events();
    if (word == "contacts") return contactsNear(args);
    if (word == "grain") return grain(args);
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
            if (!log_.detector)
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
        why = gs::run(*sim_, {rec_.get(), &watch}, control);
        if (why == StopReason::Done) {
            rec_->drain(/*close_event=*/true);
            if (log_.detector && log_.detector->active())
                if (auto open = log_.detector->finish()) {
                    log_.precursors.push_back(*open);
                    log_.precursor_open = false;
                }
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
    if (!log_.detector) text += "(precursor detection is off for this run)\n";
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

// ---------------------------------------------------------------------------
// Pictures
// ---------------------------------------------------------------------------

namespace {
void checkViewData(render::View v, const FrameContext& ctx) {
    if ((v == render::View::Rotation || v == render::View::Displacement) && !ctx.has_reference)
        throw CommandError(fmt::format("view {}: it needs the start of the loading as its reference, and this run has "
                                       "not reached the loading yet (advance to it, e.g. until phase >= 2)",
                                       render::viewName(v)));
}
} // namespace

CommandResult Session::view(const std::vector<std::string>& args) {
    if (args.size() != 1)
        throw CommandError(fmt::format("view: expected `view V` with V one of {}", render::viewNames()));
    if (args[0] == "mode")
        throw CommandError("view mode: the modes of K come from `grainscope modes` on a run file; draw them with "
                           "`grainscope render FILE --view mode`");
    const render::View v = render::parseView(args[0]);
    checkViewData(v, log_.ctx);
    pic_->view = v;
    CommandResult r;
    r.data["view"] = std::string(render::viewName(v));
    r.text = fmt::format("view {}", render::viewName(v));
    return r;
}

CommandResult Session::zoom(const std::vector<std::string>& args) {
    CommandResult r;
    if (args.size() == 1 && args[0] == "off") {
        pic_->has_zoom = false;
        r.data["zoom"] = nullptr;
        r.text = "zoom off: the whole packing";
        return r;
    }
    double z[4];
    if (args.size() != 4 || !parseNumber(args[0], z[0]) || !parseNumber(args[1], z[1]) || !parseNumber(args[2], z[2]) ||
        !parseNumber(args[3], z[3]) || !(z[2] > z[0]) || !(z[3] > z[1]))
        throw CommandError("zoom: expected `zoom x0 y0 x1 y1` (the packing's coordinates, y up) with x1 > x0 and y1 > y0, "
                           "or `zoom off`");
    pic_->has_zoom = true;
    std::copy(z, z + 4, pic_->zoom);
    r.data["zoom"] = {z[0], z[1], z[2], z[3]};
    r.text = fmt::format("zoom [{}, {}] x [{}, {}]", z[0], z[2], z[1], z[3]);
    return r;
}

void Session::ensureRenderer() {
    render::RenderSettings rs;
    const RenderParams& q = scene_.render;
    rs.width = q.width;
    rs.height = q.height;
    rs.hud = q.hud;
    if (pic_->has_zoom) {
        rs.has_zoom = true;
        rs.zx0 = pic_->zoom[0];
        rs.zy0 = pic_->zoom[1];
        rs.zx1 = pic_->zoom[2];
        rs.zy1 = pic_->zoom[3];
    } else if (q.zoom.size() == 4) {
        rs.has_zoom = true;
        rs.zx0 = q.zoom[0];
        rs.zy0 = q.zoom[1];
        rs.zx1 = q.zoom[2];
        rs.zy1 = q.zoom[3];
    }
    if (pic_->movie) { // a movie keeps its size
        rs.width = pic_->made_with.width;
        rs.height = pic_->made_with.height;
    }
    const render::RenderSettings& m = pic_->made_with;
    const bool same = pic_->renderer && m.width == rs.width && m.height == rs.height && m.hud == rs.hud &&
                      m.has_zoom == rs.has_zoom && m.zx0 == rs.zx0 && m.zy0 == rs.zy0 && m.zx1 == rs.zx1 &&
                      m.zy1 == rs.zy1;
    if (same) return;
    pic_->renderer.reset();
    pic_->renderer = std::make_unique<render::Renderer>(rs);
    pic_->made_with = rs;
}

namespace {
void checkOutputPath(const std::string& word, const std::string& out, const char* ext) {
    if (fs::path(out).extension() != ext) throw CommandError(fmt::format("{} {}: the file must end in {}", word, out, ext));
    const fs::path parent = fs::path(out).parent_path();
    if (!parent.empty() && !fs::is_directory(parent))
        throw CommandError(fmt::format("{} {}: the directory {} does not exist", word, out, parent.string()));
}
} // namespace

CommandResult Session::snap(const std::vector<std::string>& args) {
    if (args.size() != 1) throw CommandError("snap: expected `snap FILE.png`");
    checkOutputPath("snap", args[0], ".png");
    checkViewData(pic_->view, log_.ctx);
    ensureRenderer();
    FrameContext ctx = log_.ctx;
    const render::Frame f = buildFrame(collectSnapshot(*sim_), scene_, render::needsOf(pic_->view), ctx);
    render::writePng(args[0], pic_->renderer->draw(f, pic_->view));
    CommandResult r;
    r.data = where();
    r.data["file"] = args[0];
    r.data["view"] = std::string(render::viewName(pic_->view));
    r.data["width"] = pic_->made_with.width;
    r.data["height"] = pic_->made_with.height;
    r.text = fmt::format("{}: view {} at {}", args[0], render::viewName(pic_->view), whereText());
    return r;
}

void Session::addMovieFrame() {
    Picture& p = *pic_;
    ensureRenderer();
    p.movie_ctx.history = log_.ctx.history;
    p.movie_ctx.has_reference = log_.ctx.has_reference;
    p.movie_ctx.x0 = log_.ctx.x0;
    p.movie_ctx.theta0 = log_.ctx.theta0;
    p.movie_ctx.x_left0 = log_.ctx.x_left0;
    p.movie_ctx.y_bottom0 = log_.ctx.y_bottom0;
    p.movie_ctx.lx0 = log_.ctx.lx0;
    p.movie_ctx.ly0 = log_.ctx.ly0;
    p.movie_ctx.t_load_start = log_.ctx.t_load_start;
    p.movie_ctx.loading_started = log_.ctx.loading_started;
    p.movie_ctx.title = log_.ctx.title;
    const render::Frame f = buildFrame(collectSnapshot(*sim_), scene_, render::needsOf(p.movie_view), p.movie_ctx);
    p.movie->add(p.renderer->draw(f, p.movie_view));
    if (p.every_time > 0) p.next_frame_t = sim_->state().time + p.every_time;
}

CommandResult Session::record(const std::vector<std::string>& args) {
    Picture& p = *pic_;
    CommandResult r;
    if (args.size() == 1 && args[0] == "stop") {
        if (!p.movie) throw CommandError("record stop: nothing is being recorded");
        p.movie->finish();
        r.data["file"] = p.movie_path;
        r.data["frames"] = p.movie->frames();
        r.text = fmt::format("{}: {} frames", p.movie_path, p.movie->frames());
        p.movie.reset();
        return r;
    }
    if (args.empty() || (args.size() != 1 && args.size() != 3) || (args.size() == 3 && args[1] != "every"))
        throw CommandError("record: expected `record FILE.mp4`, `record FILE.mp4 every N` (steps), `record FILE.mp4 "
                           "every t=T` (simulated time) or `record stop`");
    if (p.movie)
        throw CommandError(fmt::format("record {}: {} is being recorded; `record stop` first", args[0], p.movie_path));
    checkOutputPath("record", args[0], ".mp4");
    checkViewData(p.view, log_.ctx);
    std::int64_t every_steps = 0;
    double every_time = 0;
    if (args.size() == 3) {
        long long n = 0;
        if (args[2].rfind("t=", 0) == 0) {
            if (!parseNumber(args[2].substr(2), every_time) || every_time <= 0)
                throw CommandError(fmt::format("record: every {}: expected t=T with T > 0", args[2]));
        } else if (!parseCount(args[2], n) || n < 1) {
            throw CommandError(fmt::format("record: every {}: expected a whole number of steps >= 1 or t=T", args[2]));
        }
        every_steps = n;
    }
    p.renderer.reset(); // made again with the current settings; the movie keeps them
    p.made_with = render::RenderSettings{};
    ensureRenderer();
    render::MovieSettings ms;
    ms.fps = scene_.render.fps;
    ms.crf = scene_.render.crf;
    ms.preset = scene_.render.preset;
    ms.threads = scene_.render.threads;
    p.movie = std::make_unique<render::MovieWriter>(args[0], p.made_with.width, p.made_with.height, ms);
    p.movie_path = args[0];
    p.movie_view = p.view;
    p.every_steps = every_steps;
    p.every_time = every_time;
    p.movie_ctx = FrameContext{};
    addMovieFrame();
    r.data["file"] = args[0];
    r.data["view"] = std::string(render::viewName(p.view));
    r.data["every_steps"] = every_steps;
    r.data["every_t"] = every_time;
    r.text = fmt::format("recording view {} into {} ({}), first frame at {}", render::viewName(p.view), args[0],
                         every_steps ? fmt::format("a frame every {} steps", every_steps)
                         : every_time > 0 ? fmt::format("a frame every {} of time", every_time)
                                          : std::string("a frame after every advancing command"),
                         whereText());
    return r;
}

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
    scene_ = sim_->params();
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
    rec_->writeSnapshot(*sim_);
    rec_->writeCheckpoint(*sim_);
    rec_->finishSegment(*sim_, "until");
    std::error_code ec;
    fs::remove(out + ".journal", ec);
    fs::copy_file(rec_path_, out, fs::copy_options::overwrite_existing);
    {
        auto copy = Recorder::open(out);
        CheckpointInfo info;
        const State st = readCheckpoint(copy->file(), &info);
        copy->setScene(scene_);
        copy->restoreTrigger(h5::openGroup(copy->file(), newestCheckpoint(copy->file())));
        copy->rollBack(info, st.step, st.time);
        copy->beginSegment(*sim_);
        copy->drain(/*close_event=*/false);
        copy->finishSegment(*sim_, "until");
    }
    CommandResult r;
    r.data = where();
    r.data["file"] = out;
    r.text = fmt::format("{}: the run up to {}; continue it with `grainscope resume {}`", out, whereText(), out);
    return r;
}

CommandResult Session::walk(const std::string& word, const std::vector<std::string>& args, const std::string& rest) {
    struct Snap {
        std::string name;
        std::int64_t step;
        double t;
    };
    if ((word == "next" || word == "prev") && !args.empty()) throw CommandError(fmt::format("{}: takes no arguments", word));
    std::string a = rest;
    a.erase(std::remove(a.begin(), a.end(), ' '), a.end());
    double want = 0;
    const bool by_t = a.rfind("t=", 0) == 0, by_step = a.rfind("step=", 0) == 0;
    if (word == "goto" && ((!by_t && !by_step) || !parseNumber(a.substr(by_t ? 2 : 5), want)))
        throw CommandError("goto: expected `goto t=T` (run time) or `goto step=S`");
    std::vector<Snap> snaps;
    hid_t f = rec_->file();
    if (h5::exists(f, "snapshots")) {
        h5::Handle g = h5::openGroup(f, "snapshots");
        for (const std::string& name : h5::children(g)) {
            if (name.size() != 10 || name.find_first_not_of("0123456789") != std::string::npos) continue;
            h5::Handle s = h5::openGroup(g, name);
            snaps.push_back({name, h5::getAttrInt(s, "step"), h5::getAttrDouble(s, "t")});
        }
    }
    std::sort(snaps.begin(), snaps.end(), [](const Snap& a, const Snap& b) { return a.step < b.step; });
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
    const SnapshotData d = readSnapshotData(h5::openGroup(f, "snapshots/" + pick->name));
    *sim_ = simulationFromSnapshot(d, scene_, f);
    rebuildLog(d.t);
    at_snapshot_ = true;
    snapshot_step_ = d.step;
    broken_ = false;
    CommandResult r;
    r.data = where();
    r.data["snapshot"] = pick->name;
    r.data["snapshots"] = snaps.size();
    r.text = fmt::format("snapshot step {} ({} of {}): {}; advancing from here records a new branch (the state rebuilt "
                         "from the snapshot: walls at rest, springs from the recorded forces)",
                         pick->step, (pick - snaps.data()) + 1, snaps.size(), whereText());
    return r;
}

CommandResult Session::set(const std::vector<std::string>& args) {
    CommandResult r;
    if (args.empty()) {
        r.data["changeable"] = changeableKeys();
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
        toml::table t = toml::parse(sceneToToml(p));
        const toml::node* sec = t.get(o.section);
        const toml::node* v = sec && sec->is_table() ? sec->as_table()->get(o.key) : nullptr;
        if (!v) return "(default)";
        std::ostringstream s;
        if (const auto d = v->value<double>(); d && v->is_floating_point()) return fmt::format("{}", *d);
        v->visit([&s](auto&& x) { s << x; });
        return s.str();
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
