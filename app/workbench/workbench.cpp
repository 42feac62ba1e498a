// `grainscope workbench`: opening, the session thread, the render thread, shutdown.
#include "workbench.h"

#include "commands/commands.h"
#include "hub.h"
#include "jpeg.h"
#include "panels.h"
#include "render/renderer.h"
#include "server.h"
#include "console/session.h"
#include "token.h"

#include <fmt/format.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

namespace gs {

const char* const kWorkbenchHelp =
    "The workbench: the console's session with Dear ImGui panels, drawn off screen and shown in a browser.\n"
    "It prints http://127.0.0.1:PORT/?token=... : open that URL (from another machine through an SSH tunnel,\n"
    "ssh -L 8765:127.0.0.1:8765 HOST). Every request needs the token (403 without it or with a wrong one).\n"
    "Panels: transport (play, pause, step N, until ..., steps per frame), view and zoom, timeline of the\n"
    "snapshots and events (goto), a plot of a series with a cursor, the inspector (click a disk), the\n"
    "parameters that may change (set), snap, record, save run, save script, a console command box.\n"
    "Mouse on the packing: click inspects, right-drag zooms to a rectangle, drag pans, wheel zooms; Space plays.\n"
    "Every action is a console command (docs/console.md); `save script` writes them for\n"
    "grainscope step TARGET --script FILE. Ctrl-C or SIGTERM closes (exit 130). Details: docs/workbench.md.";

namespace workbench {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

void Hub::post(const std::string& line, std::uint64_t tag) {
    {
        std::lock_guard lock(m);
        if (line == ":pause") {
            playing = false;
            if (busy && interrupt) interrupt->store(true); // the advance in progress stops (recorded as its steps)
        } else if (line == ":play") {
            playing = true;
        } else if (line.rfind(":speed ", 0) == 0) {
            speed = std::clamp(std::atoll(line.c_str() + 7), 1LL, 1000000LL);
        }
        queue.push_back({line, tag});
        if (tag) outstanding.insert(tag);
    }
    session_cv.notify_all();
}

void Hub::publish(std::shared_ptr<const Published> p, const std::vector<std::uint64_t>& done_tags, bool idle,
                  bool stop_play) {
    {
        std::lock_guard lock(m);
        published = std::move(p);
        if (stop_play) playing = false;
        if (idle) busy = play_chunk = false;
        for (std::uint64_t t : done_tags)
            if (const auto it = outstanding.find(t); it != outstanding.end()) outstanding.erase(it);
    }
    render_cv.notify_all();
    image_cv.notify_all();
}

namespace {

constexpr std::size_t kLogSize = 40;

// Commands that leave the state and the picture as they are: no new frame after them.
const std::set<std::string> kLookOnly = {"show", "get", "events", "contacts", "grain", "pick", "series",
                                         "snapshots", "help", "snap", "save", "record", ""};
const std::set<std::string> kAdvancing = {"step", "run", "until", "next", "prev", "goto", "rewind"};

class SessionLoop {
public:
    SessionLoop(Hub& h, Session& s, const WorkbenchOptions& o) : hub_(h), s_(s), o_(o) {}

    void run() {
        refreshAll();
        log("open", true, openText());
        publish({});
        auto last_series = Clock::now();
        const auto replay_gap = std::chrono::microseconds(1000000 / std::max(1, o_.fps));
        auto next_replay = Clock::now();
        while (!hub_.stop) {
            Hub::Pending p;
            bool auto_step = false;
            {
                std::unique_lock lock(hub_.m);
                hub_.session_cv.wait(lock, [&] { return hub_.stop || !hub_.queue.empty() || hub_.playing; });
                if (hub_.stop) break;
                if (!hub_.queue.empty()) {
                    p = hub_.queue.front();
                    hub_.queue.pop_front();
                } else {
                    speed_ = hub_.speed;
                    p.line = playChunk();
                    if (p.line.empty()) { // play stops here (playChunk said why), with the state that says so
                        lock.unlock();
                        publish({}, /*idle=*/false, /*stop_play=*/true);
                        continue;
                    }
                    // A replay shows each snapshot: at most --fps of them a second.
                    if (p.line == "next" && Clock::now() < next_replay) {
                        hub_.session_cv.wait_until(lock, next_replay,
                                                   [&] { return hub_.stop || !hub_.queue.empty() || !hub_.playing; });
                        continue;
                    }
                    next_replay = Clock::now() + replay_gap;
                    auto_step = true;
                    hub_.play_chunk = true;
                }
                hub_.busy = true;
            }
            std::vector<std::uint64_t> done;
            if (p.tag) done.push_back(p.tag);
            if (!p.line.empty() && p.line[0] == ':') {
                meta(p.line);
            } else {
                if (!auto_step) setBusy(p.line); // (play's frames come often enough)
                execute(p.line, auto_step);
                const bool refresh_series = !auto_step || Clock::now() - last_series > std::chrono::milliseconds(500);
                if (refresh_series && rowsMayHaveChanged(p.line)) {
                    refreshSeries();
                    last_series = Clock::now();
                }
            }
            pub_.busy.clear();
            publish(done, /*idle=*/true);
        }
    }

private:
    // What the open found, for the log: a finished run says what Play does.
    std::string openText() {
        std::string text = fmt::format("{}: {}", o_.target, s_.whereText());
        if (pub_.finished)
            text += fmt::format("; the run is finished ({} snapshots recorded): Play replays them from the loading's "
                                "start, the file itself is not changed; Step, until and set simulate on",
                                pub_.snapshot_t.size());
        return text;
    }

    // 1 + the index of the snapshot at `step` in the timeline (0: none there).
    std::size_t snapshotNumber(long long step) const {
        const auto it = std::find(pub_.snapshot_step.begin(), pub_.snapshot_step.end(), step);
        return it == pub_.snapshot_step.end() ? 0 : static_cast<std::size_t>(it - pub_.snapshot_step.begin()) + 1;
    }

    bool snapshotAhead() const {
        return !pub_.snapshot_step.empty() && pub_.snapshot_step.back() > s_.simulation().state().step;
    }

    // At the end of a run that reached its stop condition: the state there (not where `set` or
    // `--set` moved the stop condition on), or the recording's last snapshot rebuilt by a walk or
    // a replay when the recording ended at the run's stop (a rebuilt state does not carry it).
    bool atFinishedEnd() const {
        if (snapshotAhead()) return false;
        if (s_.simulation().state().protocol.done) return true;
        return s_.atSnapshot() && pub_.last_stop == "done" && !pub_.snapshot_step.empty() &&
               pub_.snapshot_step.back() == s_.simulation().state().step;
    }

    // The next frame of play (docs/workbench.md, "Play on a recorded run"): where the recording
    // has a snapshot after now, the next one (`next`: a replay of the recorded run, the file
    // untouched); where it ends, the run simulated on (`step N`). A replay that reaches the end of
    // the recording stops there (Play again simulates on, or on a finished run replays again).
    // "" when play stops now, with the reason logged.
    std::string playChunk() {
        if (snapshotAhead()) {
            replaying_ = true;
            return "next";
        }
        if (replaying_ || atFinishedEnd()) {
            const bool end = atFinishedEnd();
            replaying_ = false;
            log(":play", true,
                end ? fmt::format("the end of the recorded run ({}): Play replays it again from the loading's start",
                                  s_.whereText())
                    : fmt::format("the end of the recording ({}): Play again simulates on from here (a new branch)",
                                  s_.whereText()));
            return "";
        }
        return fmt::format("step {}", speed_);
    }

    // Where play on a finished run begins: the loading's start (its snapshot), else the first snapshot.
    std::string replayStart() const {
        std::size_t k = 0;
        if (pub_.events.contains("loading_start")) {
            const double t = pub_.events["loading_start"]["t"].get<double>();
            for (std::size_t j = 0; j < pub_.snapshot_t.size(); ++j)
                if (std::abs(pub_.snapshot_t[j] - t) < std::abs(pub_.snapshot_t[k] - t)) k = j;
        }
        return fmt::format("goto step={}", pub_.snapshot_step[k]);
    }

    // The rows the plot shows change with the state's time or the recording (not with a look,
    // a view or a zoom).
    static bool rowsMayHaveChanged(const std::string& line) {
        const std::string word = line.substr(0, line.find(' '));
        return kAdvancing.count(word) || word == "set" || word == "rewind" || word == "save" || word == "mark";
    }

    std::string playNote() const {
        bool playing;
        {
            std::lock_guard lock(hub_.m);
            playing = hub_.playing;
        }
        const long long now = s_.simulation().state().step;
        std::size_t k = 0;
        while (k < pub_.snapshot_step.size() && pub_.snapshot_step[k] < now) ++k;
        const bool on = k < pub_.snapshot_step.size() && pub_.snapshot_step[k] == now;
        const std::size_t n = pub_.snapshot_step.size();
        if (playing && replaying_)
            return fmt::format("replaying the recorded snapshots: {} of {} (the file is not changed)", k + on, n);
        if (pub_.finished)
            return "finished run: Play replays its recorded snapshots from the loading's start (the file is not changed)";
        if (snapshotAhead())
            return on ? fmt::format("on recorded snapshot {} of {}: Play replays the recording from here; Step and until "
                                    "simulate (a new branch)",
                                    k + 1, n)
                      : fmt::format("{} recorded snapshots ahead: Play replays them; Step and until simulate", n - k);
        return "";
    }

    void setBusy(const std::string& line) {
        pub_.busy = line;
        publish({});
    }

    void log(const std::string& line, bool ok, const std::string& text, bool merge_play = false) {
        if (merge_play && !pub_.log.empty() && pub_.log.back().line.rfind(line.substr(0, line.find(' ') + 1), 0) == 0) {
            pub_.log.back().line = line;
            pub_.log.back().text = text;
            pub_.log.back().seq = ++log_seq_;
            return;
        }
        pub_.log.push_back({++log_seq_, line, ok, text});
        while (pub_.log.size() > kLogSize) pub_.log.pop_front();
    }

    // A console command: executed by the session, recorded for the script, published.
    void execute(const std::string& line, bool auto_step) {
        const CommandResult r = s_.execute(line);
        if (r.quit) {
            std::lock_guard lock(hub_.m);
            hub_.quit = true;
            hub_.stop = true;
        }
        if (r.ok && !r.quit && r.command != "help" && !r.command.empty()) record(line, r, auto_step);
        if (auto_step && r.command == "next") {
            log(fmt::format("replay: snapshot {} of {}", snapshotNumber(r.data.value("step", -1LL)),
                            pub_.snapshot_step.size()),
                r.ok, r.ok ? r.text : r.error, true);
        } else if (auto_step) {
            play_steps_ += r.data.value("steps", 0LL);
            log(fmt::format("play: {} steps so far (step {} at a time)", play_steps_, speed_), r.ok,
                r.ok ? r.text : r.error, true);
        } else {
            play_steps_ = 0;
            log(line, r.ok, r.ok ? r.text : r.error);
        }
        // A play that cannot go on stops (the run's end, a numerical failure, an interrupt).
        const bool stop_play = !r.ok || r.interrupted || r.data.value("stopped", std::string()) == "end";
        if (stop_play) {
            std::lock_guard lock(hub_.m);
            hub_.playing = false;
        }
        if (r.ok && (r.command == "pick" || r.command == "grain")) {
            inspect(r, r.text);
            picked_t_ = s_.simulation().state().time;
        } else if (r.ok && pub_.inspected && kAdvancing.count(r.command)) {
            followInspected(); // the inspector shows the disk in the state now, not as it was picked
        }
        if (kAdvancing.count(r.command) || r.command == "set") {
            refreshQuery("events", [&](const CommandResult& q) { pub_.events = q.data; });
            if (!auto_step || ++chunks_ % 10 == 0) refreshSnapshots();
        }
        if (r.command == "set") refreshQuery("set", [&](const CommandResult& q) { pub_.params = q.data["values"]; });
        if (!kLookOnly.count(r.command) || !r.ok) refreshFrame();
    }

    // What the script keeps: the commands that worked, an interrupted advance as the steps it
    // took (the same state again), consecutive play chunks as one `step`.
    void record(const std::string& line, const CommandResult& r, bool auto_step) {
        if (auto_step && r.command == "next") { // consecutive replay frames: one walk to where they ended
            const std::string walk = fmt::format("goto step={}  # replay", r.data.value("step", 0LL));
            if (last_was_replay_ && !script_.empty()) script_.back() = walk;
            else script_.push_back(walk);
            last_was_replay_ = true;
            last_was_play_ = false;
            return;
        }
        last_was_replay_ = false;
        if (r.interrupted || auto_step) {
            const long long n = r.data.value("steps", 0LL);
            if (n == 0) return;
            if (auto_step && last_was_play_ && !script_.empty()) {
                play_total_ += n;
                script_.back() = fmt::format("step {}  # play", play_total_);
            } else {
                play_total_ = n;
                script_.push_back(auto_step ? fmt::format("step {}  # play", n)
                                            : fmt::format("step {}  # {} (interrupted)", n, line));
            }
            last_was_play_ = auto_step;
            return;
        }
        last_was_play_ = false;
        script_.push_back(line);
    }

    void meta(const std::string& line) {
        if (line == ":play" && atFinishedEnd() && !pub_.snapshot_step.empty()) {
            // A finished run: its recorded snapshots again, from the loading's start.
            log(line, true, "the run is finished: replaying its recorded snapshots from the loading's start (the file "
                            "is not changed)");
            execute(replayStart(), false);
            replaying_ = true;
        } else if (line == ":play" || line == ":pause" || line.rfind(":speed ", 0) == 0) {
            long long speed;
            {
                std::lock_guard lock(hub_.m);
                speed = hub_.speed;
            }
            if (line == ":play") replaying_ = false; // playChunk decides
            log(line, true, line == ":play" ? "playing" : line == ":pause" ? "paused" : fmt::format("{} steps a frame", speed));
        } else if (line.rfind(":plot ", 0) == 0) {
            pub_.series_name = line.substr(6);
            refreshSeries();
            log(line, true, "plot of " + pub_.series_name);
        } else if (line.rfind(":save-script ", 0) == 0) {
            const std::string path = line.substr(13);
            std::ofstream out(path);
            std::string sets;
            for (const auto& set : o_.sets) sets += " --set " + set;
            out << fmt::format("# grainscope workbench session of {}{}\n# replay: grainscope step {}{} --script {}\n",
                               o_.target, sets, o_.target, sets, path);
            for (const std::string& l : script_) out << l << '\n';
            out.close();
            if (!out) {
                log(line, false, fmt::format("save-script {}: cannot write the file", path));
            } else {
                pub_.script_path = path;
                log(line, true, fmt::format("{}: {} commands; replay with grainscope step {}{} --script {}", path,
                                            script_.size(), o_.target, sets, path));
            }
        } else {
            log(line, false, fmt::format("unknown workbench action {}", line));
        }
    }

    void inspect(const CommandResult& r, const std::string& text) {
        pub_.inspector = text;
        pub_.inspected = true;
        pub_.inspected_data = r.data;
        pub_.inspected_xyr[0] = r.data["x"].get<double>();
        pub_.inspected_xyr[1] = r.data["y"].get<double>();
        pub_.inspected_xyr[2] = r.data["r"].get<double>();
    }

    // The inspected disk again, from the state now (a look: not in the script).
    void followInspected() {
        const long long id = pub_.inspected_data.value("id", -1LL);
        const CommandResult q = s_.execute(fmt::format("grain {}", id));
        if (!q.ok) {
            pub_.inspected = false;
            pub_.inspected_data = json::object();
            pub_.inspector = fmt::format("(disk {} no longer inspected: {})", id, q.error);
            return;
        }
        inspect(q, fmt::format("disk {} at t = {:.6f} (picked at t = {:.6f}, followed)\n{}", id,
                               s_.simulation().state().time, picked_t_, q.text));
    }

    template <class F>
    void refreshQuery(const std::string& line, F use) {
        const CommandResult q = s_.execute(line);
        if (q.ok) use(q);
    }

    void refreshSeries() {
        refreshQuery("series t " + pub_.series_name, [&](const CommandResult& q) {
            pub_.series_t = q.data["columns"]["t"].get<std::vector<double>>();
            pub_.series_v.clear();
            for (const auto& v : q.data["columns"][pub_.series_name])
                pub_.series_v.push_back(v.is_null() ? NAN : v.get<double>());
        });
    }

    void refreshFrame() {
        pub_.frame = std::make_shared<const render::Frame>(s_.currentFrame());
        pub_.frame_version++;
        pub_.view = std::string(render::viewName(s_.currentView()));
        pub_.has_zoom = s_.currentZoom(pub_.zoom);
    }

    void refreshSnapshots() {
        refreshQuery("snapshots", [&](const CommandResult& q) {
            pub_.snapshot_t.clear();
            pub_.snapshot_step.clear();
            for (const auto& e : q.data["snapshots"]) {
                pub_.snapshot_t.push_back(e["t"].get<double>());
                pub_.snapshot_step.push_back(e["step"].get<long long>());
            }
            pub_.last_stop = q.data.value("last_stop", std::string());
        });
    }

    void refreshAll() {
        refreshFrame();
        refreshQuery("events", [&](const CommandResult& q) { pub_.events = q.data; });
        refreshSnapshots();
        refreshQuery("set", [&](const CommandResult& q) { pub_.params = q.data["values"]; });
        refreshSeries();
        pub_.finished = atFinishedEnd();
    }

    void publish(const std::vector<std::uint64_t>& done, bool idle = false, bool stop_play = false) {
        pub_.version++;
        pub_.where = s_.whereText();
        pub_.t = s_.simulation().state().time;
        pub_.step = s_.simulation().state().step;
        pub_.script_lines = script_.size();
        pub_.finished = atFinishedEnd();
        pub_.note = playNote();
        {
            std::lock_guard lock(hub_.m);
            pub_.replaying = replaying_ && hub_.playing;
        }
        hub_.publish(std::make_shared<const Published>(pub_), done, idle, stop_play);
    }

    Hub& hub_;
    Session& s_;
    const WorkbenchOptions& o_;
    Published pub_;
    std::uint64_t log_seq_ = 0;
    std::vector<std::string> script_;
    bool last_was_play_ = false, last_was_replay_ = false;
    bool replaying_ = false; // play is walking the recorded snapshots
    double picked_t_ = 0;    // when the inspected disk was picked
    long long play_total_ = 0, play_steps_ = 0, chunks_ = 0, speed_ = 0;
};

void renderLoop(Hub& h, const WorkbenchOptions& o, int width, int height) {
    render::RenderSettings rs;
    rs.width = width;
    rs.height = height;
    rs.inset_left = rs.inset_right = panelInset(width); // the packing between the panels' columns
    render::Renderer rr(rs);
    Panels panels(h, o.out);
    std::uint64_t drawn_version = 0, drawn_frame = 0, seq = 0;
    std::string drawn_view;
    const auto min_gap = std::chrono::microseconds(1000000 / std::max(1, o.fps));
    auto last = Clock::now() - std::chrono::seconds(1);
    const render::Frame empty;
    bool relayout = false; // a panel's height changed with its text: drawn again at once
    while (!h.stop) {
        {
            std::unique_lock lock(h.m);
            const bool woken = relayout || h.render_cv.wait_for(lock, std::chrono::seconds(1), [&] {
                return h.stop.load() || !h.input.empty() || h.published->version != drawn_version;
            });
            if (h.stop) break;
            if (!woken && seq > 0) continue; // nothing new: no frame
        }
        // At most --fps frames a second for new states (play); input is drawn at once (its latency).
        bool input_waiting;
        {
            std::lock_guard lock(h.m);
            input_waiting = !h.input.empty();
        }
        const auto wake = Clock::now();
        if (!input_waiting && wake - last < min_gap) std::this_thread::sleep_for(min_gap - (wake - last));
        std::vector<render::UiEvent> events;
        std::uint64_t input_seq;
        std::shared_ptr<const Published> pub;
        std::multiset<std::uint64_t> pending_before;
        {
            std::lock_guard lock(h.m);
            events.swap(h.input);
            input_seq = h.input_seq;
            pub = h.published;
            pending_before = h.outstanding;
        }
        const render::Frame& f = pub->frame ? *pub->frame : empty;
        const render::RenderSettings& cur = rr.settings();
        const bool zoom_changed = cur.has_zoom != pub->has_zoom ||
                                  (pub->has_zoom && (cur.zx0 != pub->zoom[0] || cur.zy0 != pub->zoom[1] ||
                                                     cur.zx1 != pub->zoom[2] || cur.zy1 != pub->zoom[3]));
        if (zoom_changed) rr.setZoom(pub->has_zoom, pub->zoom[0], pub->zoom[1], pub->zoom[2], pub->zoom[3]);
        const render::View view = render::parseView(pub->view.empty() ? "ke" : pub->view);
        const bool reuse = pub->frame_version == drawn_frame && pub->view == drawn_view && !zoom_changed;
        const render::Mapping m = render::worldToPixel(f, rr.settings());
        render::RenderSettings unzoomed = rr.settings();
        unzoomed.has_zoom = false;
        const render::Mapping full = render::worldToPixel(f, unzoomed);
        render::UiLayer ui;
        ui.events = std::move(events);
        ui.build = [&] { panels.build(*pub, m, full, width, height, input_seq); };
        ui.dt = static_cast<float>(std::chrono::duration<double>(Clock::now() - last).count());
        last = Clock::now();
        const auto t0 = Clock::now();
        auto img = std::make_shared<EncodedFrame>();
        const render::Image& image = rr.draw(f, view, &ui, reuse);
        relayout = panels.takeRelayout();
        const auto t1 = Clock::now();
        img->jpeg = encodeJpeg(image, o.quality);
        const auto t2 = Clock::now();
        img->draw_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
        const render::Renderer::Timing timing = rr.lastTiming();
        img->scene_ms = timing.scene_ms;
        img->overlay_ms = timing.overlay_ms;
        img->readback_ms = timing.readback_ms;
        img->encode_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
        img->input_seq = input_seq;
        img->version = pub->version;
        drawn_version = pub->version;
        drawn_frame = pub->frame_version;
        drawn_view = pub->view;
        {
            std::lock_guard lock(h.m);
            std::uint64_t effect = input_seq;
            pending_before.insert(h.outstanding.begin(), h.outstanding.end());
            if (!pending_before.empty()) effect = std::min(effect, *pending_before.begin() - 1);
            img->effect_seq = effect;
            img->seq = ++seq;
            h.image = img;
            const json mapping = {{"scale", m.scale}, {"wx0", m.wx0}, {"wy1", m.wy1}, {"ox", m.ox}, {"oy", m.oy},
                                  {"area_x0", rs.inset_left}, {"area_x1", width - rs.inset_right}};
            h.box = {m.px(f.x_left), m.py(f.y_top), m.px(f.x_right), m.py(f.y_bottom)};
            if (mapping != h.mapping) {
                h.mapping = mapping;
                h.mapping_seq = img->seq;
            }
            h.width = width;
            h.height = height;
        }
        h.image_cv.notify_all();
    }
}


} // namespace
} // namespace workbench

int workbenchCommand(const WorkbenchOptions& o) {
    using namespace workbench;
    namespace fs = std::filesystem;
    int width = 0, height = 0;
    char tail = 0;
    if (std::sscanf(o.size.c_str(), "%dx%d%c", &width, &height, &tail) != 2 || width < 640 || height < 480 ||
        width > 4096 || height > 4096) {
        std::fprintf(stderr, "grainscope: workbench --size %s: expected WIDTHxHEIGHT between 640x480 and 4096x4096\n",
                     o.size.c_str());
        return kExitUsage;
    }
    if (o.port < 0 || o.port > 65535) {
        std::fprintf(stderr, "grainscope: workbench --port %d: expected 0 (any free port) .. 65535\n", o.port);
        return kExitUsage;
    }
    if (o.quality < 1 || o.quality > 100) {
        std::fprintf(stderr, "grainscope: workbench --quality %d: expected 1 .. 100\n", o.quality);
        return kExitUsage;
    }
    if (o.fps < 1 || o.fps > 120) {
        std::fprintf(stderr, "grainscope: workbench --fps %d: expected 1 .. 120\n", o.fps);
        return kExitUsage;
    }
    if (!fs::is_directory(o.out)) {
        std::fprintf(stderr, "grainscope: workbench --out %s: no such directory\n", o.out.c_str());
        return kExitUsage;
    }
    std::unique_ptr<Session> session;
    try {
        session = Session::open(o.target, o.sets);
    } catch (const SessionError& e) {
        std::fprintf(stderr, "grainscope: %s\n", e.what());
        return kExitUsage;
    }
    // SIGINT and SIGTERM are taken by sigtimedwait below; every thread started after this blocks them.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    Hub hub;
    hub.interrupt = &session->interruptFlag();
    const std::string token = makeToken();
    HttpServer server(hub, token);
    const int port = server.bind(o.bind, o.port);
    if (port < 0) {
        std::fprintf(stderr, "grainscope: workbench: cannot listen on %s:%d (taken, or not an address of this machine)\n",
                     o.bind.c_str(), o.port);
        return kExitUsage;
    }
    const bool loopback = o.bind == "127.0.0.1" || o.bind == "localhost" || o.bind == "::1" ||
                          o.bind.rfind("127.", 0) == 0;
    if (!loopback)
        std::fprintf(stderr, "grainscope: warning: workbench listening on %s, reachable from other machines; anyone "
                             "with the token can drive this session (plain HTTP, unencrypted). Prefer the default "
                             "127.0.0.1 and an SSH tunnel.\n",
                     o.bind.c_str());
    const std::string host = loopback ? "127.0.0.1" : o.bind == "0.0.0.0" ? "HOST" : o.bind;
    std::printf("grainscope workbench: %s (recording into %s)\n", o.target.c_str(), session->recordingPath().c_str());
    std::printf("open http://%s:%d/?token=%s\n", host.c_str(), port, token.c_str());
    if (loopback)
        std::printf("from another machine: ssh -L %d:127.0.0.1:%d THIS_HOST, then the same URL there\n", port, port);
    std::fflush(stdout);

    int code = kExitOk;
    std::thread session_thread([&] {
        SessionLoop(hub, *session, o).run();
    });
    std::thread render_thread([&] {
        try {
            renderLoop(hub, o, width, height);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "grainscope: workbench: the render thread stopped: %s\n", e.what());
            hub.stop = true;
            server.stop();
        }
    });
    std::thread http_thread([&] { server.serve(); });
    for (;;) {
        timespec wait{0, 200 * 1000 * 1000};
        const int sig = sigtimedwait(&signals, nullptr, &wait);
        if (sig == SIGINT || sig == SIGTERM) {
            std::fprintf(stderr, "grainscope: workbench: %s, closing\n", sig == SIGINT ? "interrupted" : "terminated");
            code = kExitInterrupted;
            break;
        }
        if (hub.stop) break; // quit, or the render thread failed
    }
    hub.stop = true;
    session->interruptFlag().store(true);
    hub.session_cv.notify_all();
    hub.render_cv.notify_all();
    server.stop();
    http_thread.join();
    session_thread.join();
    render_thread.join();
    session.reset(); // finishes a movie in progress, closes the recording, removes the scratch directory
    std::fprintf(stderr, "grainscope: workbench closed\n");
    return code;
}

} // namespace gs
