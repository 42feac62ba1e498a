// The parts of Session that its source files share (session.cpp: opening, recording, the
// bookkeeping and advancing; session_look.cpp, session_pictures.cpp, session_travel.cpp: the
// other commands). Not part of the command layer's API.
#pragma once

#include "session.h"

#include "runfile/recorder.h"

#include "render/movie.h"
#include "render/renderer.h"
#include "render/views.h"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

namespace gs::session_detail {

// A user's mistake in a command: reported, the session goes on.
class CommandError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A JSON number, or null for NaN and infinities (JSON has neither).
inline nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

inline const char* phaseName(Phase p) {
    switch (p) {
    case Phase::GlobalDamping: return "global damping";
    case Phase::ParticleDamping: return "grain damping";
    case Phase::Loading: return "loading";
    case Phase::Free: return "free";
    case Phase::Fire: return "FIRE";
    }
    return "?";
}

inline bool parseNumber(const std::string& s, double& out) {
    char* end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return !s.empty() && *end == '\0' && std::isfinite(out);
}

inline bool parseCount(const std::string& s, long long& out) {
    char* end = nullptr;
    errno = 0;
    out = std::strtoll(s.c_str(), &end, 10);
    return !s.empty() && *end == '\0' && errno == 0;
}

// An output path: the extension, and a directory that exists.
inline void checkOutputPath(const std::string& word, const std::string& out, const char* ext) {
    namespace fs = std::filesystem;
    if (fs::path(out).extension() != ext) throw CommandError(fmt::format("{} {}: the file must end in {}", word, out, ext));
    const fs::path parent = fs::path(out).parent_path();
    if (!parent.empty() && !fs::is_directory(parent))
        throw CommandError(fmt::format("{} {}: the directory {} does not exist", word, out, parent.string()));
}

} // namespace gs::session_detail

namespace gs {

struct Session::Mark {
    Simulation sim;
    SessionLog log;
    RecorderMark rec;
    int branch = 0;
};

struct Session::Picture {
    render::View view = render::View::Ke;
    bool has_zoom = false;
    double zoom[4] = {0, 0, 1, 1};
    std::unique_ptr<render::Renderer> renderer;
    render::RenderSettings made_with;
    // recording
    std::unique_ptr<render::MovieWriter> movie;
    render::View movie_view = render::View::Ke;
    std::string movie_path;
    std::int64_t every_steps = 0; // 0: one frame per advancing command
    double every_time = 0;        // > 0: every this much simulated time
    double next_frame_t = 0;
    FrameContext movie_ctx;       // status changes between frames
};

} // namespace gs
