// `grainscope workbench SCENE.toml | FILE.h5`: the interactive workbench, Dear ImGui panels drawn
// into the offscreen frames and served to a browser by a small HTTP server inside the program
// (docs/workbench.md). Every action of the panels is a command line of the console's command
// layer (console/session.h), so the two never disagree and a session saves as a console script.
#pragma once

#include <string>
#include <vector>

namespace gs {

struct WorkbenchOptions {
    std::string target;             // scene (.toml) or run file (.h5)
    std::vector<std::string> sets;  // section.key=value, applied when the session opens
    int port = 8765;                // 0: any free port (printed)
    std::string bind = "127.0.0.1"; // the listening address; anything but loopback warns
    std::string size = "1600x900";  // the frames, WIDTHxHEIGHT
    std::string out = ".";          // where snap, record, save and the session script write
    int fps = 30;                   // the most frames a second that are drawn
    int quality = 80;               // JPEG quality, 1 .. 100
};

// Exit codes: 0 closed by `quit` in the command box, 2 bad target or options (or the port is
// taken), 130 closed by SIGINT or SIGTERM (the movie in progress finished, the session closed).
int workbenchCommand(const WorkbenchOptions& o);

extern const char* const kWorkbenchHelp;

} // namespace gs
