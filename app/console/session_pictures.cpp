// The pictures: view, zoom, snap, record.
#include "session_internal.h"

#include "film/frames.h"
#include "render/png.h"
#include "runfile/recorder.h"

#include <algorithm>

namespace gs {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace session_detail;

// ---------------------------------------------------------------------------
// Pictures
// ---------------------------------------------------------------------------

namespace {
void checkViewData(render::View v, const FrameContext& ctx) {
    const render::FrameNeeds n = render::needsOf(v); // rotation and displacement are since the start of loading
    if ((n.rotation || n.displacement) && !ctx.has_reference)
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

render::View Session::currentView() const { return pic_->view; }

bool Session::currentZoom(double out[4]) const {
    if (pic_->has_zoom) {
        std::copy(pic_->zoom, pic_->zoom + 4, out);
        return true;
    }
    if (scene_.render.zoom.size() == 4) {
        std::copy(scene_.render.zoom.begin(), scene_.render.zoom.end(), out);
        return true;
    }
    return false;
}

render::Frame Session::currentFrame() const {
    FrameContext ctx = log_.ctx;
    return buildFrame(collectSnapshot(*sim_), scene_, render::needsOf(pic_->view), ctx);
}

void Session::ensureRenderer() {
    render::RenderSettings rs = renderSettings(scene_.render);
    if (pic_->has_zoom) { // `zoom` overrides render.zoom
        rs.has_zoom = true;
        rs.zx0 = pic_->zoom[0];
        rs.zy0 = pic_->zoom[1];
        rs.zx1 = pic_->zoom[2];
        rs.zy1 = pic_->zoom[3];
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

} // namespace gs
