#include "commands.h"

#include "runfile/checkpoint.h"
#include "runfile/layout.h"
#include "runfile/file_lock.h"
#include "runfile/h5.h"
#include "runfile/h5_journal.h"
#include "scene/param_changes.h"
#include "film/frames.h"
#include "output_rule.h"
#include "progress.h"
#include "film/render_observer.h"
#include "render/movie.h"
#include "runfile/recorder.h"
#include "runfile/run_file.h"
#include "runfile/run_reader.h"
#include "engine/runner.h"
#include "scene/scene_file.h"
#include "engine/setup.h"
#include "engine/simulation.h"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

namespace gs {

namespace {

std::atomic<bool> g_interrupt{false};
std::atomic<long> g_first_signal_s{0}; // CLOCK_MONOTONIC seconds of the first signal

long monotonicSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts); // async-signal-safe
    return static_cast<long>(ts.tv_sec);
}

// The first SIGINT/SIGTERM asks for a clean stop (checkpoint, close). A signal repeated
// within 2 s is the same request delivered twice (timeout(1), a terminal's process group,
// a batch system forwarding it) and is ignored; a later one ends the process at once.
extern "C" void onSignal(int sig) {
    if (g_interrupt.load()) {
        if (monotonicSeconds() - g_first_signal_s.load() < 2) return;
        std::signal(sig, SIG_DFL);
        std::raise(sig);
    }
    g_first_signal_s.store(monotonicSeconds());
    g_interrupt.store(true);
}

void installSignalHandlers() {
    g_interrupt.store(false);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
}

void printError(const std::string& msg) { std::fprintf(stderr, "grainscope: %s\n", msg.c_str()); }

// Set-up phases that take seconds for a few hundred thousand disks (minutes for tens of
// millions) say what they do and how long it took, so that a large run never seems to hang.
constexpr long long kTellStagesFrom = 100000; // disks
class Stage {
public:
    Stage(bool tell, const char* what) : tell_(tell) {
        if (tell_) std::fprintf(stderr, "grainscope: %s ...\n", what);
    }
    ~Stage() {
        if (tell_)
            std::fprintf(stderr, "grainscope:   ... done in %.1f s\n",
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
    }

private:
    bool tell_;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// "file: message", unless the message names the file first already.
std::string aboutFile(const std::string& file, const std::string& msg) {
    return msg.rfind(file, 0) == 0 ? msg : file + ": " + msg;
}

// Runs sim to its end (or until/interrupt), recording into rec.
void printProfile(const Simulation& sim, double wall) {
    const StepProfile& p = sim.profile();
    const double total = p.predict + p.neighbors + p.forces + p.integrate + p.checks;
    auto pct = [&](double v) { return total > 0 ? 100.0 * v / total : 0.0; };
    std::fprintf(stderr,
                 "profile: %lld steps in %.2f s (%.0f steps/s, %.3g particle-steps/s, %.1f ns per particle-step, "
                 "%d thread%s)\n"
                 "  predict %5.1f %%  neighbours %5.1f %% (%lld rebuilds)  forces %5.1f %% (pairs %.1f %%, per disk %.1f %%)  "
                 "integrate %5.1f %%  checks %5.1f %%  outside the step %.1f %%\n",
                 static_cast<long long>(p.steps), wall, p.steps / wall, p.steps * sim.state().particles.size() / wall,
                 1e9 * wall / (static_cast<double>(p.steps) * sim.state().particles.size()), sim.threads(),
                 sim.threads() == 1 ? "" : "s", pct(p.predict), pct(p.neighbors),
                 static_cast<long long>(sim.state().pairs.rebuilds), pct(p.forces), pct(p.pairs), pct(p.forces - p.pairs),
                 pct(p.integrate), pct(p.checks), wall > 0 ? 100.0 * (wall - total) / wall : 0.0);
}

// The films of a resumed run go beside the earlier ones, never over them: BASE-resumeN, with
// N the first from 1 for which nothing named BASE-resumeN-* exists yet in BASE's directory.
std::string resumedFilmBase(const std::string& base) {
    namespace fs = std::filesystem;
    const fs::path b(base);
    const fs::path dir = b.has_parent_path() ? b.parent_path() : fs::path(".");
    const std::string stem = b.filename().string();
    for (int n = 1;; ++n) {
        const std::string prefix = fmt::format("{}-resume{}-", stem, n);
        bool taken = false;
        std::error_code ec;
        for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
            if (it->path().filename().string().rfind(prefix, 0) == 0) {
                taken = true;
                break;
            }
        if (!taken) return fmt::format("{}-resume{}", base, n);
    }
}

// The films of earlier segments of a run that was killed end in a partial fragment: cut them
// back to their last whole frame, so that they play cleanly (render/movie.h).
void mendKilledFilms(const std::string& run_path, bool quiet) {
    namespace fs = std::filesystem;
    const std::string stem = RenderObserver::filmBase(fs::path(run_path).filename().string());
    const fs::path dir = fs::path(run_path).has_parent_path() ? fs::path(run_path).parent_path() : fs::path(".");
    std::error_code ec;
    const bool here = !fs::path(run_path).has_parent_path();
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        const std::string shown = here ? name : it->path().string();
        if (name.rfind(stem + "-", 0) != 0 || it->path().extension() != ".mp4") continue;
        long long frames = 0;
        const long long cut = render::repairFragmentedMovie(it->path().string(), &frames);
        if (cut >= 0 && frames == 0) { // killed before its first frame: nothing to keep
            fs::remove(it->path(), ec);
            if (!quiet)
                std::fprintf(stderr, "grainscope: %s: removed, the run stopped before its first frame\n", shown.c_str());
        } else if (cut > 0 && !quiet) {
            std::fprintf(stderr, "grainscope: %s was cut short when the run stopped: mended to its last whole frame "
                                 "(%lld bytes of a partial one removed)\n",
                         shown.c_str(), cut);
        }
    }
}

// scene: the scene sim runs (its model and the app's settings); watch: the run's precursor
// watch (null when it watches for none), which the recorder follows already; it hears of
// every row first.
int execute(Simulation& sim, const SceneParams& scene, Recorder& rec, PrecursorWatch* watch, RunControl control,
            bool quiet, bool fresh, bool profile) {
    installSignalHandlers();
    control.interrupt = &g_interrupt;
    Progress progress(stderr, isatty(fileno(stderr)) != 0);
    std::vector<Observer*> observers;
    if (watch) observers.push_back(watch);
    observers.push_back(&rec);
    if (!quiet) observers.push_back(&progress);
    // The renderer films beside the engine ([render]); a failure to start it is bad input.
    std::unique_ptr<RenderObserver> film;
    if (!scene.render.views.empty()) {
        std::string base = RenderObserver::filmBase(rec.path());
        if (!fresh) base = resumedFilmBase(base); // the earlier segments' films stay as they are
        try {
            film = std::make_unique<RenderObserver>(scene, base, sim.dt(), watch);
            if (!fresh) film->setContext(contextFromFile(RunFileReader(rec.file(), rec.path()), scene, sim.state().time));
        } catch (const std::exception& e) {
            printError(fmt::format("render: {} (turn filming off with --set render.views=[])", e.what()));
            return kExitUsage;
        }
        observers.push_back(film.get());
    }
    if (!quiet) {
        std::fprintf(stderr, "grainscope: %s, N = %d, dt = %.4g (t_c/%.3g), writing %s\n", sim.params().name.c_str(),
                     sim.state().particles.size(), sim.dt(), lightestPairContactTime(sim.params()) / sim.dt(),
                     rec.path().c_str());
        for (const auto& w : sceneWarnings(scene)) std::fprintf(stderr, "grainscope: %s\n", w.c_str());
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    StopReason why;
    try {
        rec.beginSegment(sim, control.until);
        if (fresh) {
            const Stage stage(!quiet && sim.state().particles.size() >= kTellStagesFrom,
                              "recording the first row and checkpoint");
            std::vector<Observer*> first{&rec};
            if (watch) first.insert(first.begin(), watch);
            sampleNow(sim, first);
            rec.writeCheckpoint(sim);
        }
        why = run(sim, observers, control);
        if (why == StopReason::Done) {
            if (watch) watch->close(); // an event still open ends with the run
            rec.drain();
        }
        progress.finish();
        if (film) film->finish(quiet);
        if (profile) printProfile(sim, wall());
        rec.writeStopSnapshot(sim);
        rec.writeCheckpoint(sim);
        if (why != StopReason::Done) rec.drain();
        rec.finishSegment(sim, why == StopReason::Done ? "done" : why == StopReason::Until ? "until" : "interrupted");
        rec.writeCatalogue(); // each event measured on what the file now holds (event_catalogue.h)
    } catch (const NumericalError& e) {
        progress.finish();
        if (film) film->finish(quiet); // the film up to the failure
        printError(e.what());
        try {
            rec.drain();
            rec.finishSegment(sim, "numerical failure");
            rec.writeCatalogue();
            printError(fmt::format("{} keeps every row written so far and the last good checkpoint", rec.path()));
        } catch (const h5::H5Error& w) {
            h5::stopCommits();
            printError(fmt::format("{}: cannot write the run file: {}; it keeps everything up to its last checkpoint",
                                   rec.path(), w.what()));
        }
        return kExitNumerical;
    } catch (const h5::H5Error& e) {
        // A full disk or another write error: write nothing more. The file stays as of its
        // last whole commit (h5_journal.h), and resume cuts it back to its checkpoint.
        h5::stopCommits();
        progress.finish();
        if (film) film->finish(quiet);
        if (!e.ioError()) { // HDF5 found the file inconsistent: damaged under our feet
            printError(fmt::format("{} is damaged: {}; nothing more was written to it", rec.path(), e.what()));
            return kExitUsage;
        }
        printError(fmt::format("{}: cannot write the run file at t = {:.6g}: {}", rec.path(), sim.state().time,
                               e.what()));
        printError(rec.hasCheckpoint()
                       ? fmt::format("{} keeps everything up to its last checkpoint (t = {:.6g}); once the cause is "
                                     "mended (for a full disk, free some space), continue with `grainscope resume {}`",
                                     rec.path(), rec.lastCheckpointTime(), rec.path())
                       : fmt::format("{} holds no checkpoint yet; start the run again once the cause is mended",
                                     rec.path()));
        return kExitNumerical;
    }
    if (why == StopReason::Interrupted) {
        printError(fmt::format("interrupted at t = {:.6g} (step {}): checkpoint written to {}; continue with "
                               "`grainscope resume {}`",
                               sim.state().time, sim.state().step, rec.path(), rec.path()));
        return kExitInterrupted;
    }
    return kExitOk;
}

} // namespace

int runCommand(const RunOptions& o) {
    if (!(o.until > 0)) {
        printError(fmt::format("--until {}: a run starts at t = 0; give a later time (or leave --until out to run to "
                               "the scene's end)",
                               o.until));
        return kExitUsage;
    }
    SceneParams scene;
    State initial;
    std::string out = o.output;
    namespace fs = std::filesystem;
    try {
        std::vector<Override> overrides;
        for (const auto& s : o.sets) overrides.push_back(parseOverride(s));
        // A run file given where a scene goes: say what it is, not a TOML error about its bytes.
        if (looksLikeHdf5(o.scene))
            throw SceneError(fmt::format("{} is a run file (HDF5), not a scene (TOML): `grainscope resume {}` continues "
                                         "it, `grainscope info {}` summarises it; `run` starts a scene such as "
                                         "scenes/biaxial_tiny.toml",
                                         o.scene, o.scene, o.scene));
        scene = loadScene(o.scene, overrides);
        // The outputs before the set-up, which takes minutes for millions of disks.
        if (out.empty()) {
            out = "runs/" + scene.name + ".h5";
            std::error_code ec;
            fs::create_directories("runs", ec);
        }
        checkOutputFile(out, o.force, "-o");
        for (std::string film : RenderObserver::outputs(scene, RenderObserver::filmBase(out))) {
            if (film.back() != '/') {
                checkOutputFile(film, o.force, "-o (a film of the run)");
            } else if (film.pop_back(); fs::exists(film) && !o.force) { // the frames' directory
                throw OutputRefused(fmt::format("-o (the frames of the run) {}: the directory exists; pass --force to "
                                                "write over its frames, or choose another name",
                                                film));
            }
        }
        const long long disks = scene.type == SceneType::Biaxial ? static_cast<long long>(scene.packing.n)
                                                                 : static_cast<long long>(scene.particles.x.size());
        const Stage stage(!o.quiet && disks >= kTellStagesFrom,
                          fmt::format("setting up {}: placing {} disks", scene.name, disks).c_str());
        initial = makeInitialState(scene);
    } catch (const SceneError& e) {
        printError(e.what());
        return kExitUsage;
    } catch (const SetupError& e) {
        printError(fmt::format("{}: {}", o.scene, e.what()));
        return kExitUsage;
    } catch (const OutputRefused& e) {
        printError(e.what());
        return kExitUsage;
    }
    h5::silenceErrors();
    h5::setDurableCommits(o.durable);
    const std::unique_ptr<PrecursorWatch> watch = makePrecursorWatch(scene); // outlives the recorder
    std::unique_ptr<Recorder> rec;
    try {
        rec = Recorder::create(out, scene);
        if (watch) rec->setWatch(*watch);
    } catch (const LockError& e) {
        printError(fmt::format("-o {}", e.what()));
        return kExitUsage;
    } catch (const h5::H5Error& e) {
        printError(fmt::format("-o {}: cannot write the run file ({})", out, e.what()));
        return kExitUsage;
    }
    rec->checkpoint_every = o.checkpoint_every;
    int code;
    {
        // While filming, the render thread keeps render.threads cores busy (docs/performance.md).
        std::optional<Stage> stage;
        stage.emplace(!o.quiet && initial.particles.size() >= kTellStagesFrom,
                      "starting the engine: neighbour lists and the first forces");
        Simulation sim(scene, std::move(initial), /*forces_valid=*/false,
                       scene.render.views.empty() ? 0 : scene.render.threads);
        stage.reset();
        RunControl control;
        control.until = o.until;
        code = execute(sim, scene, *rec, watch.get(), control, o.quiet, /*fresh=*/true, o.profile);
    }
    rec.reset();
    if (code == kExitOk && !o.quiet) std::fputs(runSummary(out, false).c_str(), stdout);
    return code;
}

int resumeCommand(const ResumeOptions& o) {
    h5::silenceErrors();
    h5::setDurableCommits(o.durable);
    std::unique_ptr<PrecursorWatch> watch; // outlives the recorder
    std::unique_ptr<Recorder> rec;
    SceneParams scene, changed;
    State st;
    CheckpointInfo info;
    double until = o.until;
    try {
        // Everything that can refuse the resume is read with the file locked but open read-only:
        // a refusal leaves it as it was, to the byte and its modification time.
        checkRunFilePath(o.file);
        FileLock lock = FileLock::acquire(o.file, /*create=*/false);
        {
            const RunFileReader f(o.file);
            scene = parseStoredScene(readSceneText(f.file(), o.file), o.file + ":/scene");
            // --set: what may change mid-run, from the checkpoint on (the recorder and /scene
            // take the new values; the simulation derives them from the old, see setParams).
            changed = scene;
            if (!o.sets.empty()) {
                std::vector<Override> overrides;
                for (const auto& s : o.sets) overrides.push_back(parseOverride(s));
                changed = changedScene(scene, overrides, "--set");
            }
            st = readCheckpoint(f.file(), &info);
            checkCheckpointFitsScene(st, scene, o.file);
            checkAppendable(f.file(), o.file);
            // A segment killed or interrupted on its way to --until U goes on to U, not to the end.
            const auto target = f.rootDouble(layout::kSegmentUntil);
            if (!std::isfinite(until) && target && *target > st.time) {
                until = *target;
                if (!o.quiet)
                    std::fprintf(stderr, "grainscope: %s: the interrupted segment was going to --until %.10g: "
                                         "resuming to it (give --until to go elsewhere)\n",
                                 o.file.c_str(), until);
            }
            if (until <= st.time) {
                printError(fmt::format("--until {}: the checkpoint is already at t = {}; give a later time", until, st.time));
                return kExitUsage;
            }
            // A run killed after its last checkpoint but before it closed the file (final
            // snapshot, last_stop) is finished by resume; one that closed cleanly has nothing left.
            bool done = st.protocol.done;
            if (done && !o.sets.empty()) { // a larger stop_strain, max_time or duration lets it go on
                Simulation probe(scene, st, /*forces_valid=*/true);
                probe.setParams(changed);
                done = probe.done();
            }
            if (done && f.hasRootAttr(layout::kLastStop)) {
                printError(fmt::format("{}: the run already reached its stop condition at t = {}; nothing to resume "
                                       "(--set load.stop_strain, load.max_time or run.duration further to go on)",
                                       o.file, st.time));
                return kExitUsage;
            }
        }
        rec = Recorder::open(o.file, std::move(lock));
        // Only once the file is known to be whole: HDF5 itself can crash on some damaged links.
        rec->setScene(changed);
        watch = makePrecursorWatch(changed); // the precursor rule is the same for the whole run
        if (watch) rec->setWatch(*watch);
        rec->restoreTriggerFromCheckpoint();
    } catch (const LockError& e) {
        printError(fmt::format("cannot resume: {}", e.what()));
        return kExitUsage;
    } catch (const h5::H5Error& e) {
        printError(fmt::format("cannot resume: {}", aboutFile(o.file, e.what())));
        return kExitUsage;
    } catch (const SceneError& e) {
        printError(fmt::format("cannot resume: {}", e.what()));
        return kExitUsage;
    }
    rec->checkpoint_every = o.checkpoint_every;
    try {
        rec->rollBack(info, st.step, st.time);
        if (!o.sets.empty()) rec->updateScene(changed);
    } catch (const h5::H5Error& e) {
        h5::stopCommits();
        printError(fmt::format("{}: cannot cut the file back to its checkpoint at t = {:.6g}: {}", o.file, st.time,
                               e.what()));
        return e.ioError() ? kExitNumerical : kExitUsage;
    }
    mendKilledFilms(o.file, o.quiet);
    int code;
    {
        Simulation sim(scene, std::move(st), /*forces_valid=*/true,
                       scene.render.views.empty() ? 0 : scene.render.threads);
        if (!o.sets.empty()) {
            const Real dt0 = sim.dt();
            sim.setParams(changed);
            if (!o.quiet)
                std::fprintf(stderr, "grainscope: --set %s from t = %.6g on%s\n", fmt::format("{}", fmt::join(o.sets, ", ")).c_str(),
                             sim.state().time,
                             sim.dt() != dt0 ? fmt::format(" (dt {:.6g} -> {:.6g})", dt0, sim.dt()).c_str() : "");
        }
        RunControl control;
        control.until = until;
        code = execute(sim, changed, *rec, watch.get(), control, o.quiet, /*fresh=*/false, o.profile);
    }
    rec.reset();
    if (code == kExitOk && !o.quiet) std::fputs(runSummary(o.file, false).c_str(), stdout);
    return code;
}

int infoCommand(const InfoOptions& o) {
    h5::silenceErrors();
    try {
        if (!o.verify) {
            std::fputs(runSummary(o.file, o.json).c_str(), stdout);
            return kExitOk;
        }
        // The verdict first, then the summary (when it can still be read), and a damaged
        // file's error last, for scripts: exit 2.
        std::optional<FileDamage> damage;
        {
            const RunFileReader f(o.file);
            damage = findDamage(f.file(), /*with_snapshots=*/true);
        }
        if (!o.json) {
            if (damage)
                std::printf("damaged: %s: %s\n", damage->object.c_str(), damage->what.c_str());
            else
                std::printf("verified: every dataset and checksum read back\n");
            std::fflush(stdout); // before any error on stderr
        }
        std::fputs(runSummary(o.file, o.json, &damage).c_str(), stdout);
        if (damage) {
            std::fflush(stdout);
            printError(fmt::format("{} is damaged: {}: {}", o.file, damage->object, damage->what));
            return kExitUsage;
        }
    } catch (const h5::H5Error& e) {
        printError(aboutFile(o.file, e.what()));
        return kExitUsage;
    } catch (const SceneError& e) {
        printError(e.what());
        return kExitUsage;
    } catch (const std::exception& e) { // e.g. std::bad_alloc on a size field gone wild
        printError(fmt::format("{}: the file is damaged ({})", o.file, e.what()));
        return kExitUsage;
    }
    return kExitOk;
}

} // namespace gs
