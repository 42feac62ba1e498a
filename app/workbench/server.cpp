#include "server.h"

#include "token.h"

#include <httplib.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace gs::workbench {

extern const char* const kPageHtml; // page.html, embedded by CMake (page_html.cpp)

using json = nlohmann::json;

namespace {

render::UiEvent parseEvent(const json& e) {
    render::UiEvent u;
    const std::string type = e.value("type", "");
    using K = render::UiEvent::Kind;
    if (type == "move") u.kind = K::Move;
    else if (type == "leave") u.kind = K::Leave;
    else if (type == "down") u.kind = K::Down;
    else if (type == "up") u.kind = K::Up;
    else if (type == "wheel") u.kind = K::Wheel;
    else if (type == "key") u.kind = K::Key;
    else if (type == "char") u.kind = K::Char;
    else throw std::invalid_argument("unknown input event type '" + type + "'");
    u.x = e.value("x", 0.0f);
    u.y = e.value("y", 0.0f);
    u.button = e.value("button", 0);
    u.wheel = e.value("wheel", 0.0f);
    u.key = e.value("key", 0);
    u.down = e.value("down", false);
    u.ch = e.value("ch", 0u);
    u.ctrl = e.value("ctrl", false);
    u.shift = e.value("shift", false);
    u.alt = e.value("alt", false);
    return u;
}

json stateJson(Hub& h, const Published& p) {
    json log = json::array();
    for (const LogEntry& e : p.log) log.push_back({{"seq", e.seq}, {"line", e.line}, {"ok", e.ok}, {"text", e.text}});
    json j = {{"version", p.version},
              {"log", log},
              {"where", p.where},
              {"t", p.t},
              {"step", p.step},
              {"busy", p.busy},
              {"inspector", p.inspector},
              {"view", p.view},
              {"script", p.script_path},
              {"script_lines", p.script_lines}};
    j["zoom"] = p.has_zoom ? json{p.zoom[0], p.zoom[1], p.zoom[2], p.zoom[3]} : json(nullptr);
    // Playing until the frame of play under way when Pause came is published (its t is the last).
    j["playing"] = h.playing || h.play_chunk;
    j["note"] = p.note;
    j["finished"] = p.finished;
    j["replaying"] = p.replaying;
    j["snapshots"] = p.snapshot_t.size();
    j["widgets"] = h.widgets;
    j["mapping"] = h.mapping;
    j["mapping_seq"] = h.mapping_seq;
    j["box"] = h.box;
    j["width"] = h.width;
    j["height"] = h.height;
    j["frame_seq"] = h.image ? h.image->seq : 0;
    return j;
}

} // namespace

struct HttpServer::Impl {
    Hub& hub;
    std::string token;
    httplib::Server svr;
    Impl(Hub& h, std::string t) : hub(h), token(std::move(t)) {}
};

HttpServer::HttpServer(Hub& hub, std::string token) : impl_(std::make_unique<Impl>(hub, std::move(token))) {
    Impl& I = *impl_;
    // cpp-httplib's default also sets SO_REUSEPORT, which lets a second process listen on the same
    // port beside this one and take part of its connections: only SO_REUSEADDR (restarts).
    I.svr.set_socket_options([](socket_t sock) {
        int yes = 1;
        setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    I.svr.set_pre_routing_handler([&I](const httplib::Request& req, httplib::Response& res) {
        const std::string given = req.has_param("token") ? req.get_param_value("token") : std::string();
        if (sameToken(given, I.token)) return httplib::Server::HandlerResponse::Unhandled;
        res.status = 403;
        res.set_content("403 forbidden: this grainscope workbench needs its token: open the URL it printed at start "
                        "(http://HOST:PORT/?token=...)\n",
                        "text/plain");
        return httplib::Server::HandlerResponse::Handled;
    });
    I.svr.Get("/", [](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-store");
        res.set_content(kPageHtml, "text/html; charset=utf-8");
    });
    I.svr.Get("/frame", [&I](const httplib::Request& req, httplib::Response& res) {
        std::uint64_t after = 0;
        if (req.has_param("after")) after = std::stoull(req.get_param_value("after"));
        std::shared_ptr<const EncodedFrame> img;
        {
            std::unique_lock lock(I.hub.m);
            I.hub.image_cv.wait_for(lock, std::chrono::seconds(10), [&] {
                return I.hub.stop.load() || (I.hub.image && I.hub.image->seq > after);
            });
            img = I.hub.image;
        }
        if (!img) {
            res.status = 503;
            res.set_content("no frame yet\n", "text/plain");
            return;
        }
        res.set_header("Cache-Control", "no-store");
        res.set_header("X-Frame-Seq", std::to_string(img->seq));
        res.set_header("X-Input-Seq", std::to_string(img->input_seq));
        res.set_header("X-Effect-Seq", std::to_string(img->effect_seq));
        res.set_header("X-Draw-Ms", std::to_string(img->draw_ms));
        res.set_header("X-Encode-Ms", std::to_string(img->encode_ms));
        res.set_header("X-Scene-Ms", std::to_string(img->scene_ms));
        res.set_header("X-Overlay-Ms", std::to_string(img->overlay_ms));
        res.set_header("X-Readback-Ms", std::to_string(img->readback_ms));
        res.set_content(img->jpeg, "image/jpeg");
    });
    I.svr.Get("/state", [&I](const httplib::Request& req, httplib::Response& res) {
        std::uint64_t after = 0, mapping = 0;
        if (req.has_param("after")) after = std::stoull(req.get_param_value("after"));
        if (req.has_param("mapping")) mapping = std::stoull(req.get_param_value("mapping"));
        json j;
        {
            std::unique_lock lock(I.hub.m);
            I.hub.image_cv.wait_for(lock, std::chrono::seconds(2), [&] {
                return I.hub.stop.load() || I.hub.published->version > after || I.hub.mapping_seq > mapping;
            });
            j = stateJson(I.hub, *I.hub.published);
        }
        res.set_header("Cache-Control", "no-store");
        res.set_content(j.dump(), "application/json");
    });
    I.svr.Post("/input", [&I](const httplib::Request& req, httplib::Response& res) {
        std::vector<render::UiEvent> events;
        try {
            const json body = json::parse(req.body);
            if (!body.is_array()) throw std::invalid_argument("expected a JSON array of events");
            for (const json& e : body) events.push_back(parseEvent(e));
        } catch (const std::exception& e) {
            res.status = 400;
            res.set_content(std::string("400 bad input events: ") + e.what() + "\n", "text/plain");
            return;
        }
        std::uint64_t seq;
        {
            std::lock_guard lock(I.hub.m);
            I.hub.input.insert(I.hub.input.end(), events.begin(), events.end());
            seq = ++I.hub.input_seq;
        }
        static const bool trace = std::getenv("GRAINSCOPE_WORKBENCH_TRACE") != nullptr;
        if (trace) std::fprintf(stderr, "workbench input %llu: %s\n", static_cast<unsigned long long>(seq), req.body.c_str());
        I.hub.render_cv.notify_all();
        res.set_content(json{{"input_seq", seq}}.dump(), "application/json");
    });
    I.svr.Post("/command", [&I](const httplib::Request& req, httplib::Response& res) {
        std::string line = req.body;
        while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
        if (line.empty() || line.find('\n') != std::string::npos) {
            res.status = 400;
            res.set_content("400 expected one command line\n", "text/plain");
            return;
        }
        I.hub.post(line);
        res.set_content(json{{"queued", true}}.dump(), "application/json");
    });
}

HttpServer::~HttpServer() = default;

int HttpServer::bind(const std::string& host, int port) {
    if (port == 0) return impl_->svr.bind_to_any_port(host);
    return impl_->svr.bind_to_port(host, port) ? port : -1;
}

void HttpServer::serve() { impl_->svr.listen_after_bind(); }

void HttpServer::stop() {
    impl_->hub.image_cv.notify_all();
    impl_->svr.stop();
}

} // namespace gs::workbench
