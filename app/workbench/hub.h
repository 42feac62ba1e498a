// What the workbench's threads share (docs/workbench.md, "Threads and the frame pipeline"):
//   session thread   owns the Session; executes the queued command lines one at a time (and the
//                    chunks of `play`), records them for the session script, publishes a
//                    Published value and the frame data after each;
//   render thread    owns the Renderer (its GL context and the HUD's ImGui context); feeds the
//                    browser's input events into ImGui, builds the panels over the latest frame
//                    data, encodes JPEG, publishes the image;
//   HTTP threads     (cpp-httplib's pool) check the token, queue input events and command lines,
//                    and hand out the latest image and state, waiting for newer ones (long poll).
// Everything here is guarded by `m`; the condition variables wake each side.
#pragma once

#include "render/frame.h"
#include "render/ui.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace gs::workbench {

struct LogEntry {
    std::uint64_t seq = 0;
    std::string line; // as given (a play chunk: "step N" with `play` before it)
    bool ok = true;
    std::string text; // the result's text, or its error
};

// What the session thread publishes after each command: a value, shared read-only.
struct Published {
    std::uint64_t version = 0;
    std::deque<LogEntry> log;       // the last commands and their results, oldest first
    std::string where;              // t, step, phase ... of the session now
    double t = 0;
    long long step = 0;
    std::string busy;               // the command running, "" when idle
    std::string inspector;          // the text of the last pick / grain
    bool inspected = false;         // that disk, for a ring on the frame
    nlohmann::json inspected_data = nlohmann::json::object(); // `grain`'s data of it, in the state now
    double inspected_xyr[3] = {0, 0, 0};
    nlohmann::json events = nlohmann::json::object();   // `events` data
    std::vector<double> snapshot_t; // `snapshots`
    std::vector<long long> snapshot_step;
    std::string last_stop;          // how the recording's last segment stopped ("done": the run's end)
    bool finished = false;          // the state is the end of a run that reached its stop condition
    bool replaying = false;         // play walks the recorded snapshots (`next`, one a frame)
    std::string note;               // what Play does here, for the transport panel and the page
    std::string series_name = "sliding";
    std::vector<double> series_t, series_v; // `series t NAME`
    nlohmann::json params = nlohmann::json::object();   // `set` alone: values
    std::string view;               // the session's view
    bool has_zoom = false;
    double zoom[4] = {0, 0, 1, 1};
    std::shared_ptr<const render::Frame> frame; // the session's state as a frame of its view
    std::uint64_t frame_version = 0;
    std::string script_path;        // the last session script saved
    std::size_t script_lines = 0;   // lines recorded so far
};

struct EncodedFrame {
    std::uint64_t seq = 0;
    std::string jpeg;
    std::uint64_t input_seq = 0;  // the last input batch this frame's ImGui saw
    std::uint64_t effect_seq = 0; // every input batch <= this has all its effects (commands included) in this frame
    std::uint64_t version = 0;    // the Published version drawn
    double draw_ms = 0, encode_ms = 0;
    double scene_ms = 0, overlay_ms = 0, readback_ms = 0; // of draw_ms: the scene (or its copy), ImGui, readback
};

class Hub {
public:
    std::mutex m;
    std::condition_variable session_cv; // the session thread waits for commands (or play)
    std::condition_variable render_cv;  // the render thread waits for input or a new state
    std::condition_variable image_cv;   // HTTP threads wait for a newer image or state
    std::atomic<bool> stop{false};
    std::atomic<bool>* interrupt = nullptr; // the session's interrupt flag (an advance stops)

    // --- command lines, from the panels (render thread) or the page's command box
    struct Pending {
        std::string line;
        std::uint64_t tag = 0; // the input batch whose handling posted it (0: none)
    };
    std::deque<Pending> queue;
    std::multiset<std::uint64_t> outstanding; // tags of queued or running commands not yet published
    bool playing = false;
    long long speed = 200; // steps per play chunk
    bool busy = false;
    bool play_chunk = false; // a frame of play is under way (after Pause, play shows until it is published)

    // Queues a line; `:play`, `:pause` and `:speed N` also act at once (pause interrupts the
    // advance in progress). Caller holds no lock.
    void post(const std::string& line, std::uint64_t tag = 0);

    // --- published by the session thread
    std::shared_ptr<const Published> published = std::make_shared<Published>();
    // `idle`: the command or play frame under way has ended (busy and play_chunk clear with it).
    // stop_play: play ends with this state, in the same critical section (a request never sees
    // "not playing" beside the state before the one that says why).
    void publish(std::shared_ptr<const Published> p, const std::vector<std::uint64_t>& done_tags, bool idle = false,
                 bool stop_play = false);

    // --- input, from the page
    std::vector<render::UiEvent> input;
    std::uint64_t input_seq = 0; // batches received

    // --- images and what the render thread tells the page
    std::shared_ptr<const EncodedFrame> image;
    nlohmann::json widgets = nlohmann::json::object(); // name -> [x0, y0, x1, y1] in frame pixels (for tests)
    nlohmann::json mapping = nlohmann::json::object(); // world -> pixel of the last frame
    std::uint64_t mapping_seq = 0;                     // the frame at which `mapping` last changed
    nlohmann::json box = nullptr; // the box (walls, or the frame's region) in the last frame's pixels: x0, y0 (top), x1, y1
    int width = 0, height = 0;
    bool quit = false; // `quit` from the command box
};

} // namespace gs::workbench
