#include "step_command.h"

#include "commands/commands.h"
#include "session.h"

#include <editline/readline.h>
#include <fmt/format.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

namespace gs {

const char* const kStepHelp =
    "The console: advance a run, look at it, draw it, go back, change it.\n"
    "On a terminal a prompt with line editing and history (~/.grainscope_history); otherwise the commands come\n"
    "from --script FILE or standard input, one a line (# starts a comment). A failed command is reported and the\n"
    "session goes on at the prompt; in a script it stops the script with exit 2 naming the line, unless\n"
    "--keep-going. Ctrl-C stops an advance (nothing is lost) and returns to the prompt.\n"
    "Commands (`help` inside lists them with their arguments):\n"
    "  step N, run T, until EXPR | precursor | failure       advance\n"
    "  show, get EXPR, events, contacts near X Y R, grain I, pick X Y, series NAME..., snapshots  look\n"
    "  view V, zoom x0 y0 x1 y1 | off, snap FILE.png, record FILE.mp4 [every N | every t=T] | record stop\n"
    "  mark NAME, rewind NAME, save FILE.h5 [--force], next, prev, goto t=T | step=S\n"
    "  set section.key value, help [COMMAND], quit\n"
    "Details: docs/console.md.";

namespace {

std::atomic<bool>* g_interrupt = nullptr;

extern "C" void onConsoleSignal(int) {
    if (g_interrupt) g_interrupt->store(true);
}

void installHandler(std::atomic<bool>& flag) {
    g_interrupt = &flag;
    struct sigaction sa {};
    sa.sa_handler = onConsoleSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, nullptr);
}

void print(const CommandResult& r, bool json) {
    if (json) {
        std::cout << r.toJson().dump() << '\n' << std::flush;
        return;
    }
    if (r.ok) {
        if (!r.text.empty()) std::cout << r.text << '\n' << std::flush;
    } else {
        std::cerr << "error: " << r.error << '\n' << std::flush;
    }
}

std::string historyPath() {
    const char* home = std::getenv("HOME");
    return home && *home ? std::string(home) + "/.grainscope_history" : std::string();
}

int interactive(Session& s, const StepOptions& o) {
    const std::string hist = historyPath();
    using_history();
    if (!hist.empty()) read_history(hist.c_str());
    std::cout << fmt::format("grainscope step: {}; recording into {} (save FILE.h5 keeps it). help lists the "
                             "commands, quit ends.\n",
                             o.target, s.recordingPath())
              << std::flush;
    for (;;) {
        s.interruptFlag().store(false);
        char* raw = readline("grainscope> ");
        if (!raw) {
            if (s.interruptFlag().exchange(false)) continue; // Ctrl-C at the prompt
            std::cout << '\n';
            break;
        }
        std::string line(raw);
        std::free(raw);
        if (line.find_first_not_of(" \t") == std::string::npos) continue;
        add_history(line.c_str());
        const CommandResult r = s.execute(line);
        print(r, o.json);
        if (r.quit) break;
    }
    if (!hist.empty()) write_history(hist.c_str());
    return kExitOk;
}

int batch(Session& s, std::istream& in, const std::string& origin, const StepOptions& o) {
    std::string line;
    int number = 0;
    bool failed = false;
    while (std::getline(in, line)) {
        ++number;
        std::string body = line;
        if (const auto hash = body.find('#'); hash != std::string::npos) body.resize(hash);
        if (body.find_first_not_of(" \t\r") == std::string::npos) continue;
        if (o.echo && !o.json) std::cout << "grainscope> " << line << '\n' << std::flush;
        CommandResult r = s.execute(line);
        if (!r.ok) r.data["line"] = number;
        if (r.ok || o.json) print(r, o.json); // a failure's message names the line below
        if (r.interrupted) {
            std::cerr << fmt::format("grainscope: {}:{}: interrupted; the script stops here\n", origin, number);
            return kExitInterrupted;
        }
        if (!r.ok) {
            failed = true;
            if (!o.keep_going) {
                std::cerr << fmt::format("grainscope: {}:{}: {}\n", origin, number, r.error);
                return kExitUsage;
            }
            std::cerr << fmt::format("grainscope: {}:{}: {} (going on: --keep-going)\n", origin, number, r.error);
        }
        if (r.quit) break;
    }
    return failed ? kExitUsage : kExitOk;
}

} // namespace

int stepCommand(const StepOptions& o) {
    std::unique_ptr<Session> s;
    try {
        s = Session::open(o.target, o.sets);
    } catch (const SessionError& e) {
        std::fprintf(stderr, "grainscope: %s\n", e.what());
        return kExitUsage;
    }
    installHandler(s->interruptFlag());
    int code;
    if (!o.script.empty()) {
        std::ifstream in(o.script);
        if (!in) {
            std::fprintf(stderr, "grainscope: --script %s: cannot read the file\n", o.script.c_str());
            return kExitUsage;
        }
        code = batch(*s, in, o.script, o);
    } else if (isatty(fileno(stdin))) {
        code = interactive(*s, o);
    } else {
        code = batch(*s, std::cin, "stdin", o);
    }
    std::signal(SIGINT, SIG_DFL);
    g_interrupt = nullptr;
    return code;
}

} // namespace gs
