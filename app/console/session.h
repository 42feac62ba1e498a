// The console's command layer: one Session holds a simulation, its recording and the
// console's own bookkeeping, and executes command lines, returning structured results. The
// prompt, the script runner and --json (console/step_command.cpp) are thin layers over
// execute(); the workbench (app/workbench/) calls the same API.
//
// The session records like `grainscope run`: into a scratch run file (a copy of FILE.h5
// when started from one) with the same recorder, so the rows, snapshots, events and the
// trigger are those of a straight run, and `save FILE.h5` writes a file that `grainscope
// resume` continues. `mark` keeps the simulation (a value type), the console's bookkeeping
// and the recorder's state in memory; `rewind` returns to them bit-identically and cuts the
// scratch file back.
#pragma once

#include "expression.h"
#include "render/frame.h"
#include "film/frames.h"
#include "engine/params.h"
#include "engine/precursors.h"
#include "runfile/snapshot.h"
#include "engine/simulation.h"
#include "render/views.h"
#include "engine/precursor_watch.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace gs::render {
class Renderer;
class MovieWriter;
} // namespace gs::render

namespace gs {

class Recorder;

// What a command did. `data` holds the documented fields of each command (docs/console.md);
// --json prints {"command", "ok", "text", ...data} or {"command", "ok": false, "error"}.
struct CommandResult {
    std::string command; // the command word ("" for an empty line)
    bool ok = true;
    std::string text;    // for people: what the prompt prints
    std::string error;   // the message when !ok
    nlohmann::json data = nlohmann::json::object();
    bool quit = false;   // `quit`: the session ends
    bool interrupted = false; // an advance stopped by SIGINT (Ctrl-C)
    nlohmann::json toJson() const;
};

class SessionError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// The console's bookkeeping along the run: a value, copied by `mark`.
struct SessionLog {
    Extremes extremes;                      // of the regular rows (and of the steps an `until` evaluated)
    Sample last;                            // the last regular row
    bool has_last = false;
    std::vector<Precursor> precursors;      // ended (and closed at failure), as the run's PrecursorWatch told
    bool precursor_open = false;
    Precursor open;                         // the open one, when precursor_open
    int started = 0;                        // precursors confirmed so far
    FrameContext ctx;                       // the loading's reference and the HUD history
};

class Session : private PrecursorSubscriber {
public:
    // From a scene file (with --set style overrides) or a run file (its checkpoint; the
    // file itself is never changed). Throws SessionError with a message for the user.
    static std::unique_ptr<Session> open(const std::string& target, const std::vector<std::string>& sets = {});
    ~Session() override;
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;

    // Executes one command line; never throws for a bad command (ok = false, error).
    CommandResult execute(const std::string& line);

    // Set to stop the advance in progress at the next step (the SIGINT handler does).
    std::atomic<bool>& interruptFlag() { return interrupt_; }

    const Simulation& simulation() const { return *sim_; }
    const SceneParams& scene() const { return scene_; }
    const std::string& recordingPath() const { return rec_path_; }

    // What `view` and `zoom` chose (for a picture drawn elsewhere, e.g. the workbench's).
    render::View currentView() const;
    // The zoom rectangle x0, y0, x1, y1 of `zoom` (else the scene's render.zoom), or false.
    bool currentZoom(double out[4]) const;
    // The current state as a frame of the current view, as `snap` draws it (HUD history and
    // the loading's reference included).
    render::Frame currentFrame() const;
    // Where the session stands: t, step, phase, f/f0 and strain (biaxial), failed, done, dt;
    // and the same as a line of text ("t = 1.234567, step 4000, loading, f/f0 = ...").
    nlohmann::json where() const;
    std::string whereText() const;
    // The state was rebuilt from a snapshot by a walk (next, prev, goto) and not advanced since:
    // advancing records a branch; a rebuilt state does not carry the run's stop (protocol.done).
    bool atSnapshot() const { return at_snapshot_; }
    // The help text: every command, or one.
    static std::string help(const std::string& command = "");
    static std::vector<std::string> commandNames();

private:
    Session() = default;
    struct Mark;
    struct Picture;
    class Watch;

    CommandResult run(const std::string& word, const std::vector<std::string>& args, const std::string& rest);
    CommandResult advance(const std::string& word, const std::vector<std::string>& args, const std::string& rest);
    CommandResult show();
    CommandResult get(const std::string& rest);
    CommandResult events();
    CommandResult contactsNear(const std::vector<std::string>& args);
    CommandResult grain(const std::vector<std::string>& args);
    CommandResult pick(const std::vector<std::string>& args);
    CommandResult series(const std::vector<std::string>& args);
    CommandResult snapshots(const std::vector<std::string>& args);
    CommandResult view(const std::vector<std::string>& args);
    CommandResult zoom(const std::vector<std::string>& args);
    CommandResult snap(const std::vector<std::string>& args);
    CommandResult record(const std::vector<std::string>& args);
    CommandResult mark(const std::vector<std::string>& args);
    CommandResult rewind(const std::vector<std::string>& args);
    CommandResult save(const std::vector<std::string>& args);
    CommandResult walk(const std::string& word, const std::vector<std::string>& args, const std::string& rest);
    CommandResult set(const std::vector<std::string>& args);

    void startRecording(const SceneParams& scene, bool fresh);
    void startBranch();
    void rebuildLog(double t);
    // Every row of this state's past: the lineage's (below), then the recording's, those its
    // trigger holds included.
    std::vector<Sample> recordedRows() const;
    // The regular rows with t <= now of that past, as the columns `cols` (indices into
    // sampleNames()): reads only those columns of the recording (`series`, once a frame of play).
    std::vector<std::vector<double>> regularColumns(const std::vector<std::size_t>& cols, double now) const;
    struct SnapshotEntry {
        std::string name;
        std::int64_t step;
        double t;
        std::string path; // the recording that holds it
        int branch = 0;   // which: 0 the first (the file opened, or the scene's), k the k-th branch
    };
    // The snapshots of this state's past, by step: the lineage's, then the recording's.
    std::vector<SnapshotEntry> listSnapshots() const;
    // What a branch continues (empty for the first recording): the snapshots, rows and events of
    // the recordings it branched from, up to its start, so that `snapshots`, `series`, the walks
    // and the bookkeeping see the whole past and not the branch alone.
    struct Lineage {
        std::vector<SnapshotEntry> snaps; // with step <= the branch's start (its snapshot included)
        std::vector<Sample> rows;         // with t < the branch's start (the branch's first row is there)
        std::vector<PrecursorRow> cells;  // the averaged rule's cells before it
        std::string loading_file;         // the recording whose /events/loading_start came before it ("": none)
        double t_failure = std::numeric_limits<double>::infinity(); // the failure before it
        FrameContext reference;           // the loading's reference then (no HUD history)
    };
    Lineage lineageAt(std::int64_t step, double t) const;
    // The file whose /events/loading_start applies to a state rebuilt from `snapshot_file`'s snapshot.
    std::string loadingStartFile(const std::string& snapshot_file) const;
    // A regular row for the bookkeeping; `watch` heard of it already (the run's, or a replay's).
    void onRegularRow(const Sample& s, Phase phase, const PrecursorWatch* watch);
    void onPrecursorStart(const Precursor& so_far) override;
    void onPrecursorEnd(const Precursor& record, PrecursorClose how) override;
    std::vector<Observer*> observers(std::vector<Observer*> others) const; // the watch first, then others
    void ensureRenderer();
    void addMovieFrame();

    SceneParams scene_;
    std::unique_ptr<Simulation> sim_;
    std::unique_ptr<PrecursorWatch> watch_; // the run's (null: no precursor detection); outlives rec_
    std::unique_ptr<Recorder> rec_;
    std::string scratch_dir_, rec_path_;
    int branch_ = 0;            // which recording (a walk to a snapshot starts a new one)
    Lineage lineage_;           // what the recording continues (a branch's past)
    bool at_snapshot_ = false;  // the state was rebuilt from a snapshot (next/prev/goto)
    std::int64_t snapshot_step_ = -1;
    bool broken_ = false;       // a numerical failure: the state is unusable until rewind/goto
    SessionLog log_;
    std::map<std::string, std::unique_ptr<Mark>> marks_;
    std::unique_ptr<Picture> pic_;
    std::atomic<bool> interrupt_{false};
};

} // namespace gs
