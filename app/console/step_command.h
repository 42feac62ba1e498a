// `grainscope step SCENE.toml | FILE.h5`: the console. A prompt with line editing and
// history (libedit) on a terminal; the same commands from --script FILE or piped standard
// input; --json prints one JSON object per command result. The commands themselves are
// Session's (console/session.h).
#pragma once

#include <string>
#include <vector>

namespace gs {

struct StepOptions {
    std::string target;             // scene (.toml) or run file (.h5)
    std::string script;             // "" = standard input
    std::vector<std::string> sets;  // section.key=value, applied when the session opens
    bool json = false;
    bool keep_going = false;        // a failed command in a script does not stop it
    bool echo = false;              // print each command (after the prompt) before its result
};

// Exit codes: 0 done (quit or end of input), 2 bad target or, in a script, a failed command
// (the message names the line; with --keep-going at the end, after every line ran),
// 130 an advance of a script stopped by SIGINT.
int stepCommand(const StepOptions& o);

extern const char* const kStepHelp;

} // namespace gs
