// Films a running simulation: an observer like the recorder. Every render.interval of
// simulated time (or render.every steps) it copies a light frame (only what the chosen views
// need) into the render pipeline's bounded queue; the render thread draws and writes the
// PNG frames and MP4 movies. When the queue is full the engine waits: no frame is dropped.
// With render.on = "precursor" it keeps the last render.pretrigger_frames frames in a ring
// and films one movie per precursor: those of the run's PrecursorWatch, the recorder's events.
#pragma once

#include "frames.h"
#include "render/pipeline.h"
#include "engine/precursors.h"
#include "engine/runner.h"
#include "engine/precursor_watch.h"

#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace gs {

class RenderObserver : public Observer, private PrecursorSubscriber {
public:
    // base: the run file without .h5; outputs go to base-<view>.mp4 and base-<view>/.
    // The scene's [render] section says what to film; with render.on = "precursor" the
    // events of `watch` (the run's; null: none), which must outlive the observer. Throws
    // std::runtime_error when an output cannot be created.
    RenderObserver(const SceneParams& scene, const std::string& base, double dt, PrecursorWatch* watch = nullptr);
    // The films a run's observer writes at `base` (a run file's path less its .h5): one MP4 a
    // view and the PNG directories, "/" after a directory; none in precursor mode (named as
    // events come). The one place that names them.
    static std::vector<std::string> outputs(const SceneParams& scene, const std::string& base);
    // A run file's path less its ".h5": the base its films are named from.
    static std::string filmBase(const std::string& run_path);
    ~RenderObserver() override;

    // A resumed run: the reference of the loading (its first snapshot) and the history so far.
    void setContext(FrameContext ctx) { ctx_ = std::move(ctx); }

    Needs needs() const override { return kQState | kQContacts | kQEkin; }
    void onSample(const Simulation& sim, const Sample& s) override;
    void onPhase(const Simulation& sim, Phase phase) override;
    std::int64_t stepEvery(const Simulation&) const override { return every_; }
    void onEvery(const Simulation& sim) override;

    // Drains the queue and closes the movies; prints what was written (unless quiet).
    void finish(bool quiet);
    long long framesSubmitted() const { return submitted_; }
    const std::vector<std::string>& written() const { return written_; }

private:
    void submit(render::Frame&& f);
    void fail(const std::exception& e);
    void onPrecursorStart(const Precursor& so_far) override;
    void onPrecursorEnd(const Precursor& record, PrecursorClose how) override;

    SceneParams scene_;
    std::string base_;
    std::int64_t every_ = 0;
    std::vector<render::View> views_;
    render::FrameNeeds needs_;
    std::unique_ptr<render::RenderPipeline> pipeline_;
    FrameContext ctx_;
    bool precursor_mode_ = false;
    PrecursorWatch* watch_ = nullptr; // subscribed to in precursor mode
    std::deque<render::Frame> ring_;
    bool filming_event_ = false;
    double event_end_ = 0; // film until this time after an event ended
    int events_ = 0;
    long long submitted_ = 0;
    bool failed_ = false;
    bool finished_ = false;
    std::vector<std::string> written_;
};

} // namespace gs
