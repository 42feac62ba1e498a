// The render thread: frames go in through a bounded queue (back-pressure: submit blocks while
// it is full, nothing is dropped), a Renderer on its own thread draws each frame as the views
// asked for and writes numbered PNGs and/or MP4s. Segment movies (event films) open and close
// in order with the frames: the caller opens one, feeds the pre-trigger frames it kept in its
// ring buffer and the live ones after, then closes it.
#pragma once

#include "frame.h"
#include "movie.h"
#include "renderer.h"
#include "views.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace gs::render {

struct ViewOutput {
    View view = View::Ke;
    std::string png_dir;    // non-empty: png_dir/frame_000000.png, frame_000001.png, ... (created)
    std::string movie_path; // non-empty: one MP4 of every frame
};

struct PipelineSettings {
    RenderSettings render;
    MovieSettings movie;            // for every movie, segments included
    std::vector<ViewOutput> outputs;
    std::size_t queue_capacity = 4; // frames (and open/close commands) waiting; >= 1
    // LP_NUM_THREADS (llvmpipe's rasteriser threads) set to this if the environment has none,
    // before the render thread creates its context; < 0 leaves the environment alone.
    // Mesa reads it when the process creates its first GL context.
    int lp_threads = 1;
    // Test hook: called on the render thread before each frame is drawn.
    std::function<void(const Frame&)> before_frame;
};

class RenderPipeline {
public:
    // Creates the PNG directories and opens the movies (throws std::runtime_error naming the
    // path), then starts the render thread.
    explicit RenderPipeline(PipelineSettings s);
    // close(); an error it would throw goes to stderr.
    ~RenderPipeline();
    RenderPipeline(const RenderPipeline&) = delete;
    RenderPipeline& operator=(const RenderPipeline&) = delete;

    // Queues a frame, blocking while the queue is full. False once closed. Throws
    // std::runtime_error when the render thread has failed (its message).
    bool submit(Frame&& f);

    // From the next submitted frame on, frames are also drawn as `view` into the MP4 `path`,
    // until closeMovie(view); opening a second segment for the same view closes the first.
    // Queued like frames (same back-pressure, same error reporting); the file is opened on
    // the render thread, so an unwritable path surfaces at a later submit or close.
    void openMovie(View view, const std::string& path);
    void closeMovie(View view);

    // Drains the queue, finishes every movie and joins the thread. Idempotent. Throws
    // std::runtime_error if the render thread failed.
    void close();

    // What frames must hold: the union over the outputs and the segments opened so far
    // (read it after openMovie for a view no output has).
    FrameNeeds needs() const;

    // Frames the render thread has finished, and the most frames ever waiting in the queue.
    long long framesDone() const;
    std::size_t maxQueued() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace gs::render
