#include "render_observer.h"

#include "render/layout.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

namespace gs {

std::vector<std::string> RenderObserver::outputs(const SceneParams& scene, const std::string& base) {
    const RenderParams& q = scene.render;
    std::vector<std::string> out;
    if (q.on == "precursor") return out; // segments only
    for (const std::string& v : q.views) {
        if (q.frames) out.push_back(base + "-" + v + "/");
        if (q.movie) out.push_back(base + "-" + v + ".mp4");
    }
    return out;
}

std::string RenderObserver::filmBase(const std::string& run_path) {
    std::string base = run_path;
    if (base.size() > 3 && base.compare(base.size() - 3, 3, ".h5") == 0) base.resize(base.size() - 3);
    return base;
}

RenderObserver::RenderObserver(const SceneParams& scene, const std::string& base, double dt, PrecursorWatch* watch)
    : scene_(scene), base_(base) {
    const RenderParams& q = scene.render;
    every_ = q.every > 0 ? q.every : std::max<std::int64_t>(1, std::llround(q.interval / dt));
    for (const std::string& v : q.views) views_.push_back(render::parseView(v));
    ctx_.title = scene.name;
    precursor_mode_ = q.on == "precursor";
    render::PipelineSettings ps;
    ps.render = renderSettings(q);
    ps.render.hold_layout = true; // a film keeps its first frame's layout
    { // an image too small for the overlays: said once, at the start (layout.h)
        render::Frame box;
        box.x_right = scene.packing.box, box.y_top = scene.packing.box;
        const std::string dropped = render::frameLayout(box, ps.render).dropped;
        if (!dropped.empty()) std::fprintf(stderr, "grainscope: render: %s\n", dropped.c_str());
    }
    ps.movie.fps = q.fps;
    ps.movie.crf = q.crf;
    ps.movie.preset = q.preset;
    ps.movie.threads = q.threads;
    ps.movie.fragmented = true; // a killed run leaves films that play up to the kill
    ps.lp_threads = q.threads;
    written_ = outputs(scene, base);
    for (render::View v : views_) {
        render::ViewOutput out;
        out.view = v;
        const std::string stem = base + "-" + std::string(render::viewName(v));
        for (const std::string& w : written_) {
            if (w == stem + "/") out.png_dir = stem;
            if (w == stem + ".mp4") out.movie_path = w;
        }
        needs_ |= render::needsOf(v);
        ps.outputs.push_back(out);
    }
    if (precursor_mode_) ps.outputs.clear(); // segments only
    pipeline_ = std::make_unique<render::RenderPipeline>(std::move(ps));
    if (precursor_mode_ && watch) {
        watch_ = watch;
        watch_->subscribe(*this);
    }
}

RenderObserver::~RenderObserver() {
    if (watch_) watch_->unsubscribe(*this);
}

void RenderObserver::fail(const std::exception& e) {
    // The run matters more than its film: report, stop filming, go on.
    std::fprintf(stderr, "grainscope: render: %s; filming stopped, the run goes on\n", e.what());
    failed_ = true;
}

void RenderObserver::submit(render::Frame&& f) {
    if (failed_) return;
    try {
        if (pipeline_->submit(std::move(f))) ++submitted_;
    } catch (const std::exception& e) {
        fail(e);
    }
}

void RenderObserver::onPhase(const Simulation& sim, Phase phase) {
    if (phase != Phase::Loading) return;
    ctx_.setReference(collectSnapshot(sim));
}

void RenderObserver::onSample(const Simulation& sim, const Sample& s) {
    if (!s.regular) return;
    const State& st = sim.state();
    if (st.protocol.phase != Phase::Loading) return;
    ctx_.history.push_back({static_cast<float>(s.f_over_f0), static_cast<float>(s.sliding), static_cast<float>(s.ekin)});
}

void RenderObserver::onPrecursorStart(const Precursor&) {
    if (failed_) return;
    try {
        for (render::View v : views_) {
            const std::string path = fmt::format("{}-precursor-{:02d}-{}.mp4", base_, events_, render::viewName(v));
            pipeline_->openMovie(v, path);
            written_.push_back(path);
        }
        ++events_;
        filming_event_ = true;
        event_end_ = std::numeric_limits<double>::infinity();
        for (const render::Frame& f : ring_) submit(render::Frame(f)); // before the onset was known
    } catch (const std::exception& ex) {
        fail(ex);
    }
}

void RenderObserver::onPrecursorEnd(const Precursor& record, PrecursorClose) {
    if (failed_) return;
    event_end_ = record.t_end + scene_.output.dense_window; // recovered, or closed at failure or at the end
}

void RenderObserver::onEvery(const Simulation& sim) {
    if (failed_) return;
    const State& st = sim.state();
    if (scene_.render.on == "loading" && st.protocol.phase != Phase::Loading) return;
    render::Frame f = buildFrame(collectSnapshot(sim), scene_, needs_, ctx_);
    if (!precursor_mode_) {
        submit(std::move(f));
        return;
    }
    // The ring always holds the last frames, also while a film runs: an event that starts
    // during the previous one's film opens with its own pre-trigger frames.
    if (scene_.render.pretrigger_frames > 0) {
        ring_.push_back(f);
        while (static_cast<int>(ring_.size()) > scene_.render.pretrigger_frames) ring_.pop_front();
    }
    if (!filming_event_) return;
    submit(std::move(f));
    if (st.time > event_end_) {
        try {
            for (render::View v : views_) pipeline_->closeMovie(v);
        } catch (const std::exception& ex) {
            fail(ex);
        }
        filming_event_ = false;
    }
}

void RenderObserver::finish(bool quiet) {
    if (finished_) return;
    finished_ = true;
    try {
        if (filming_event_)
            for (render::View v : views_) pipeline_->closeMovie(v);
        pipeline_->close();
    } catch (const std::exception& e) {
        fail(e);
    }
    if (submitted_ == 0 && !precursor_mode_) {
        // The run stopped before its first frame (--until inside the preparation with
        // render.on = "loading", say): no header-only movie, no empty frame directory.
        for (const std::string& w : written_) {
            std::error_code ec;
            std::filesystem::remove(w.back() == '/' ? w.substr(0, w.size() - 1) : w, ec); // a directory only if empty
        }
        written_.clear();
        if (!quiet)
            std::fprintf(stderr, "grainscope: no frame to film in this run (render.on = \"%s\"): no movie written\n",
                         scene_.render.on.c_str());
    }
    if (!quiet && !written_.empty()) {
        std::fprintf(stderr, "grainscope: filmed %lld frames:", submitted_);
        for (const std::string& w : written_) std::fprintf(stderr, " %s", w.c_str());
        std::fprintf(stderr, "\n");
    } else if (!quiet && precursor_mode_) {
        std::fprintf(stderr, "grainscope: no precursor to film\n");
    }
}

} // namespace gs
