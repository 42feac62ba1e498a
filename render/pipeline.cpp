#include "pipeline.h"

#include "png.h"

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <variant>

namespace gs::render {

namespace {

struct OpenSegment {
    View view;
    std::string path;
};
struct CloseSegment {
    View view;
};
using Item = std::variant<Frame, OpenSegment, CloseSegment>;

struct Output {
    ViewOutput spec;
    long long png_index = 0;
    std::unique_ptr<MovieWriter> movie;
};

} // namespace

struct RenderPipeline::Impl {
    PipelineSettings s;
    std::vector<Output> outputs;
    std::map<View, std::unique_ptr<MovieWriter>> segments; // render thread only

    mutable std::mutex m;
    std::condition_variable not_empty, not_full;
    std::deque<Item> queue;
    bool closing = false, failed = false;
    bool reported = false; // the error was thrown to the caller at least once
    std::string error;
    FrameNeeds needs;
    std::size_t max_queued = 0;
    std::atomic<long long> done{0};
    std::thread thread;

    void fail(const std::string& what) {
        std::lock_guard lock(m);
        if (!failed) error = what;
        failed = true;
        queue.clear();
        not_full.notify_all();
    }

    void push(Item&& it) {
        std::unique_lock lock(m);
        not_full.wait(lock, [&] { return failed || closing || queue.size() < s.queue_capacity; });
        if (failed) {
            reported = true;
            throw std::runtime_error(error);
        }
        if (closing) throw std::logic_error("render pipeline: used after close()");
        queue.push_back(std::move(it));
        max_queued = std::max(max_queued, queue.size());
        not_empty.notify_one();
    }

    void run() {
        try {
            Renderer renderer(s.render);
            for (;;) {
                Item it;
                {
                    std::unique_lock lock(m);
                    not_empty.wait(lock, [&] { return failed || closing || !queue.empty(); });
                    if (failed) return;
                    if (queue.empty()) break; // closing and drained
                    it = std::move(queue.front());
                    queue.pop_front();
                    not_full.notify_one();
                }
                if (auto* f = std::get_if<Frame>(&it)) {
                    if (s.before_frame) s.before_frame(*f);
                    drawFrame(renderer, *f);
                    ++done;
                } else if (auto* o = std::get_if<OpenSegment>(&it)) {
                    segments.erase(o->view); // finishes the previous one
                    segments[o->view] =
                        std::make_unique<MovieWriter>(o->path, s.render.width, s.render.height, s.movie);
                } else if (auto* c = std::get_if<CloseSegment>(&it)) {
                    auto found = segments.find(c->view);
                    if (found != segments.end()) {
                        found->second->finish();
                        segments.erase(found);
                    }
                }
            }
            for (auto& [v, mw] : segments) mw->finish();
            segments.clear();
            for (Output& o : outputs)
                if (o.movie) o.movie->finish();
        } catch (const std::exception& e) {
            fail(std::string("render thread: ") + e.what());
        } catch (...) {
            fail("render thread: unknown exception");
        }
    }

    void drawFrame(Renderer& r, const Frame& f) {
        // Each view is drawn once for all the outputs that want it.
        for (View v : kAllViews) {
            const bool seg = segments.count(v) != 0;
            bool wanted = seg;
            for (const Output& o : outputs) wanted |= o.spec.view == v;
            if (!wanted) continue;
            const Image& img = r.draw(f, v);
            for (Output& o : outputs) {
                if (o.spec.view != v) continue;
                if (!o.spec.png_dir.empty()) {
                    char name[32];
                    std::snprintf(name, sizeof name, "frame_%06lld.png", o.png_index++);
                    writePng((std::filesystem::path(o.spec.png_dir) / name).string(), img);
                }
                if (o.movie) o.movie->add(img);
            }
            if (seg) segments[v]->add(img);
        }
    }
};

RenderPipeline::RenderPipeline(PipelineSettings s) : impl_(std::make_unique<Impl>()) {
    Impl& I = *impl_;
    if (s.queue_capacity < 1) throw std::invalid_argument("render pipeline: queue_capacity must be >= 1");
    I.s = std::move(s);
    for (const ViewOutput& spec : I.s.outputs) {
        Output o;
        o.spec = spec;
        I.needs |= needsOf(spec.view);
        if (!spec.png_dir.empty()) {
            std::error_code ec;
            std::filesystem::create_directories(spec.png_dir, ec);
            if (ec) throw std::runtime_error("cannot create PNG directory " + spec.png_dir + ": " + ec.message());
            if (!std::filesystem::is_directory(spec.png_dir))
                throw std::runtime_error("cannot create PNG directory " + spec.png_dir + ": not a directory");
        }
        if (!spec.movie_path.empty())
            o.movie = std::make_unique<MovieWriter>(spec.movie_path, I.s.render.width, I.s.render.height, I.s.movie);
        I.outputs.push_back(std::move(o));
    }
    if (I.s.lp_threads >= 0) setenv("LP_NUM_THREADS", std::to_string(I.s.lp_threads).c_str(), 0);
    I.thread = std::thread([this] { impl_->run(); });
}

RenderPipeline::~RenderPipeline() {
    bool reported = false;
    try {
        {
            std::lock_guard lock(impl_->m);
            reported = impl_->reported;
        }
        close();
    } catch (const std::exception& e) {
        if (!reported) std::fprintf(stderr, "grainscope: %s\n", e.what());
    }
}

bool RenderPipeline::submit(Frame&& f) {
    {
        std::lock_guard lock(impl_->m);
        if (impl_->failed) {
            impl_->reported = true;
            throw std::runtime_error(impl_->error);
        }
        if (impl_->closing) return false;
    }
    impl_->push(Item(std::move(f)));
    return true;
}

void RenderPipeline::openMovie(View view, const std::string& path) {
    {
        std::lock_guard lock(impl_->m);
        impl_->needs |= needsOf(view);
    }
    impl_->push(OpenSegment{view, path});
}

void RenderPipeline::closeMovie(View view) { impl_->push(CloseSegment{view}); }

void RenderPipeline::close() {
    Impl& I = *impl_;
    {
        std::lock_guard lock(I.m);
        I.closing = true;
        I.not_empty.notify_all();
        I.not_full.notify_all();
    }
    if (I.thread.joinable()) I.thread.join();
    for (Output& o : I.outputs) o.movie.reset(); // finished by the thread, or abandoned after a failure
    std::lock_guard lock(I.m);
    if (I.failed) {
        I.reported = true;
        throw std::runtime_error(I.error);
    }
}

FrameNeeds RenderPipeline::needs() const {
    std::lock_guard lock(impl_->m);
    return impl_->needs;
}

long long RenderPipeline::framesDone() const { return impl_->done.load(); }

std::size_t RenderPipeline::maxQueued() const {
    std::lock_guard lock(impl_->m);
    return impl_->max_queued;
}

} // namespace gs::render
