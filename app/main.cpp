// grainscope: soft-sphere DEM of 2D granular assemblies (Welker & McNamara's biaxial test).
#include "commands/analysis_commands.h"
#include "commands/commands.h"
#include "console/step_command.h"
#include "commands/events_command.h"
#include "commands/event_stats_command.h"
#include "commands/export_csv.h"
#include "commands/export_files.h"
#include "runfile/h5_journal.h"
#include "commands/plot.h"
#include "commands/report.h"
#include "commands/render_commands.h"
#include "workbench/workbench.h"
#include "studies/case_runner.h"
#include "studies/study.h"
#include "studies/tradeoff.h"
#include "runfile/study_file.h"
#include "render/movie.h"
#include "render/views.h"
#include "runfile/version.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>
#include <csignal>
#include <sys/prctl.h>
#include <unistd.h>
#include <vector>

namespace {

// Levenshtein distance, for "did you mean" (a few dozen names: no need to be clever).
std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1] ? 1 : 0)});
            diag = up;
        }
    }
    return row[b.size()];
}

// The closest of names to word, when it is close enough to be a slip (else "").
std::string closest(const std::string& word, const std::vector<std::string>& names) {
    std::string best;
    std::size_t best_d = std::string::npos;
    for (const std::string& n : names) {
        const std::size_t d = editDistance(word, n);
        if (d < best_d) best_d = d, best = n;
    }
    return best_d <= std::max<std::size_t>(2, word.size() / 3) ? best : std::string();
}

// Every long option of a subcommand, as typed ("--until").
std::vector<std::string> longOptions(const CLI::App& sub) {
    std::vector<std::string> out;
    for (const CLI::Option* opt : sub.get_options())
        for (const std::string& l : opt->get_lnames()) out.push_back("--" + l);
    return out;
}

// CLI11's own check message of a number prints the whole double range; this one says it.
CLI::Validator positiveSeconds() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            if (text.empty() || *end != '\0' || !(v > 0) || v == HUGE_VAL)
                return "expected a number of seconds > 0, e.g. 600 (got " + text + ")";
            return {};
        },
        "SECONDS>0");
}

constexpr const char* kStartHere =
    "Start here (from the repository root, after the build of the README):\n"
    "  grainscope run scenes/biaxial_tiny.toml -o tiny.h5     256 disks to failure, about 2 s\n"
    "  grainscope info tiny.h5                                the summary: failure load, precursors, ...\n"
    "  grainscope plot tiny.h5 --figure stress-strain -o ss.png\n"
    "  grainscope render tiny.h5 --view sliding --load 1.8 -o sliding.png\n"
    "  grainscope run scenes/biaxial_small.toml               the default scene: 1024 disks and a film, ~5 min\n"
    "`grainscope COMMAND --help` says more of each; docs/ and README.md say the rest.";

} // namespace

// A study's case (studies/case_runner.h) dies with the process that started it: when that one
// is killed, the case gets a SIGINT, checkpoints and stops, and nothing writes on unwatched.
void dieWithStudyParent() {
    const char* parent = std::getenv(gs::studies::kParentEnv);
    if (!parent) return;
    const long pid = std::strtol(parent, nullptr, 10);
    unsetenv(gs::studies::kParentEnv);
    prctl(PR_SET_PDEATHSIG, SIGINT);
    if (getppid() != pid) std::exit(gs::kExitInterrupted); // it died before the line above
}

int main(int argc, char** argv) {
    dieWithStudyParent();
    CLI::App app{"grainscope: 2D soft-sphere DEM of granular assemblies under a biaxial load.\n"
                 "Runs are recorded in HDF5 (layout: docs/run-file.md).\n"
                 "Exit codes: 0 done, 1 numerical failure or write error, 2 bad input or usage, 130 interrupted."};
    app.require_subcommand(1);
    app.footer(kStartHere);
    app.set_version_flag("--version", std::string("grainscope ") + gs::grainscopeVersion() + " (commit " + gs::gitCommit() + ")",
                         "Print the version and the commit it was built from");

    gs::RunOptions run;
    auto* r = app.add_subcommand("run", "Run a scene (TOML) from its start and record it");
    r->add_option("scene", run.scene, "Scene file, e.g. scenes/biaxial_small.toml")->required();
    r->add_option("-o,--output", run.output, "Run file to write (default runs/<scene name>.h5)");
    r->add_option("--set", run.sets, "Override a scene value: section.key=value (repeatable)");
    r->add_option("--until", run.until, "Stop (with a checkpoint) at this run time t; continue with `resume`");
    r->add_flag("-q,--quiet", run.quiet, "No progress line and no summary");
    r->add_flag("-f,--force", run.force, "Overwrite the run file (and the films beside it) if they exist");
    r->add_flag("--profile", run.profile, "Print the time spent in each stage of the step at the end");
    r->add_option("--checkpoint-every", run.checkpoint_every, "Wall-clock seconds between checkpoints")
        ->capture_default_str()->check(positiveSeconds());
    r->add_flag("--durable", run.durable,
                "fdatasync every commit of the run file, so that it also survives a power cut (slower)");

    gs::ResumeOptions resume;
    auto* s = app.add_subcommand("resume", "Continue a run from its checkpoint, appending to the same file");
    s->add_option("file", resume.file, "Run file (.h5)")->required();
    s->add_option("--until", resume.until, "Stop at this run time t (as in /series/t); default: the scene's own stop");
    s->add_option("--set", resume.sets,
                  "Change a parameter from the checkpoint on: section.key=value (repeatable; what may change mid-run: "
                  "load.alpha, integrator.dt, scheme and precision, damping, checks, output and render settings; docs/console.md)");
    s->add_flag("-q,--quiet", resume.quiet, "No progress line and no summary");
    s->add_flag("--profile", resume.profile, "Print the time spent in each stage of the step at the end");
    s->add_option("--checkpoint-every", resume.checkpoint_every, "Wall-clock seconds between checkpoints")
        ->capture_default_str()->check(positiveSeconds());
    s->add_flag("--durable", resume.durable,
                "fdatasync every commit of the run file, so that it also survives a power cut (slower)");

    gs::InfoOptions info;
    auto* i = app.add_subcommand("info", "Summarise a run file");
    i->add_option("file", info.file, "Run file (.h5)")->required();
    i->add_flag("--json", info.json, "Print JSON");
    i->add_flag("--verify", info.verify,
                "Also read every dataset and attribute (snapshots included) and check every checksum; the "
                "first line is the verdict (verified, or damaged: OBJECT: what), then the summary; exit 2 when "
                "damaged");

    gs::RenderOptions ren;
    auto* rd = app.add_subcommand("render", "Draw one snapshot of a run file as a view into a PNG (give exactly one of "
                                            "--step, --time and --load), or batches of stills");
    rd->add_option("file", ren.file, "Run file (.h5)")->required();
    rd->add_option("--view", ren.view, "View: " + gs::render::viewNames() +
                                           ", mode (the lowest eigenvector of K stored by `modes`), or all (every view "
                                           "of the moment: -o is a directory, VIEW.png each)")->capture_default_str();
    std::string ren_step;
    rd->add_option("--step", ren_step, "The snapshot nearest to this step (decimal; leading zeros as in the "
                                       "snapshot names are fine)");
    rd->add_option("--time", ren.time, "The snapshot nearest to this run time t");
    rd->add_option("--load", ren.load, "The loading snapshot nearest to this f/f0");
    rd->add_option("-o,--output", ren.output, "PNG file to write (a directory with --view all or --each-snapshot)")
        ->required();
    rd->add_flag("--each-snapshot", ren.each_snapshot, "One view of every snapshot with --from <= t <= --to: "
                                                       "-o DIR gets VIEW-<step>.png each");
    rd->add_option("--from", ren.from, "--each-snapshot: the first run time t (default: the first snapshot)");
    rd->add_option("--to", ren.to, "--each-snapshot: the last run time t (default: the last snapshot)");
    rd->add_flag("-f,--force", ren.force, "Overwrite the PNG if it exists");
    rd->add_option("--size", ren.size, "WIDTHxHEIGHT (default 1280x720)");
    rd->add_option("--zoom", ren.zoom, "x0,y0,x1,y1: exactly this rectangle of the packing (y up) fills the image");
    rd->add_flag("--no-hud", ren.no_hud, "No HUD panel (the legend stays)");
    rd->add_flag("--no-legend", ren.no_legend, "No legend box (the HUD stays); with --no-hud the bare packing");
    rd->add_option("--range", ren.range, "LO,HI: a fixed colour scale (ke: kinetic energies > 0, log scale; rotation: "
                                         "radians; displacement: a length), e.g. to match a film's");

    gs::MovieOptions mov;
    auto* mv = app.add_subcommand("movie", "Film a run file's snapshots (one frame each), or one precursor event, as an "
                                           "H.264 MP4");
    mv->footer(gs::kMovieHelp);
    mv->add_option("file", mov.file, "Run file (.h5)")->required();
    mv->add_option("--view", mov.view, "View (as for render)")->capture_default_str();
    mv->add_option("--from", mov.from, "First run time t (default: the first snapshot)");
    mv->add_option("--to", mov.to, "Last run time t (default: the last snapshot)");
    mv->add_option("--event", mov.event, "Film precursor event K (row K of /events/precursors, from 0): the snapshots "
                                         "from --before its start to --after its end, its numbers in the HUD");
    mv->add_option("--before", mov.before, "--event: run time filmed before the event's start (default: the scene's "
                                           "output.pretrigger)");
    mv->add_option("--after", mov.after, "--event: run time filmed after the event's end (default: the scene's "
                                         "output.dense_window)");
    mv->add_option("--every", mov.every, "Frames on a uniform grid of run time DT apart (each the nearest snapshot; "
                                         "--rebuild: stepped from the snapshot before) instead of one a snapshot");
    mv->add_flag("--rebuild", mov.rebuild, "--every: each frame the state rebuilt from the latest snapshot at or before "
                                           "it and stepped to its time exactly (costs the steps between)");
    mv->add_option("--fps", mov.fps, "Frames per second")->capture_default_str();
    mv->add_option("--crf", mov.crf, "x264 constant rate factor, 0 (lossless) .. 51")->capture_default_str();
    mv->add_option("--preset", mov.preset, "x264 preset: the faster, the larger the file")
        ->capture_default_str()
        ->check(CLI::IsMember(gs::render::x264Presets()));
    mv->add_option("-o,--output", mov.output, "MP4 file to write")->required();
    mv->add_flag("-f,--force", mov.force, "Overwrite the MP4 if it exists");
    mv->add_option("--size", mov.size, "WIDTHxHEIGHT (default 1280x720)");
    mv->add_option("--zoom", mov.zoom, "x0,y0,x1,y1: exactly this rectangle of the packing (y up) fills the image; "
                                       "with --event, `event`: the square about the event's epicentre");
    mv->add_flag("--no-hud", mov.no_hud, "No HUD panel (the legend stays)");
    mv->add_flag("--no-legend", mov.no_legend, "No legend box (the HUD stays); with --no-hud the bare packing");
    mv->add_option("--range", mov.range, "The colour scale of every frame: LO,HI (ke: kinetic energies > 0, log scale; "
                                         "rotation: radians; displacement: a length), or `run`: the largest scale of "
                                         "the film's snapshots (a first pass); default: each frame's own");
    mv->add_flag("-q,--quiet", mov.quiet, "No progress");

    gs::PlotOptions plo;
    std::string plot_size;
    std::string figure_help = "Figure:";
    for (const auto& fi : gs::plotFigures()) figure_help += std::string(" ") + fi.name;
    figure_help += "; of a study file (DIR/study.h5 of `grainscope study`):";
    for (const auto& fi : gs::ensembleFigures()) figure_help += " " + fi.name;
    figure_help += ", and the event figures over its cases";
    auto* pl = app.add_subcommand("plot", "Draw one of the paper's figures from a run file, or the statistics of "
                                          "the precursor events of one or several (gnuplot: PNG, SVG or PDF)");
    std::vector<std::string> plot_files;
    pl->add_option("files", plot_files, "Run file (.h5); several for event-sizes, waiting-times and event-rate "
                                        "(their events pooled)")->required();
    pl->add_option("--figure", plo.figure, figure_help)->required();
    pl->add_option("-o,--output", plo.output, "Image to write: .png, .svg or .pdf")->required();
    pl->add_option("--data", plo.data, "Also write the plotted columns to this text file");
    pl->add_option("--event", plo.event, "--figure precursor: the row of /events/precursors, from 0");
    pl->add_option("--size", plot_size, "WIDTHxHEIGHT in pixels (default 800x600; PDF at 100 dpi)");
    pl->add_flag("-f,--force", plo.force, "Overwrite the image (and the --data file) if they exist");
    pl->add_option("--xrange", plo.xrange, "The figures against the load (f/f0) and stress-strain (strain): LO:HI, or "
                                           "`all` for the whole loading (default: up to failure and 5 % of the load's "
                                           "range beyond, failure marked)");
    pl->add_option("--title", plo.title, "The figure's title (default: what it shows; the event figures: none)");
    pl->add_flag("--no-title", plo.no_title, "No title");
    std::string plot_x;
    pl->add_option("--x", plot_x, "ensemble-* figures: the study's axis on x (default packing.n when it varies, else "
                                  "the first axis but the seed)");

    gs::ExportOptions exo;
    auto* ex = app.add_subcommand("export", "Write a run file for other tools: CSV tables, ParaView (VTK) files with the "
                                            "contact network, LAMMPS dumps (OVITO) and data files (docs/export.md)");
    ex->footer("What it writes: --csv DIR: series.csv (every /series column, a row each) and <table>.csv for every "
               "table under /events (precursors, cells, failure, ...); --vtk DIR: per snapshot disks_<step>.vtp "
               "(positions, radii, velocities, rotation, kinetic energy, non-affine displacement), contacts_<step>.vtp "
               "(the contact network: segments with Fn, Ft and status) and walls_<step>.vtp, with the collections "
               "run.pvd, disks.pvd, contacts.pvd and walls.pvd; --lammps-dump FILE: one frame a snapshot, and "
               "FILE.contacts as a dump local; --lammps-data FILE: one snapshot as atom_style sphere. Every file is "
               "checked first: if one exists, nothing is written unless --force. docs/export.md has the columns.");
    ex->add_option("file", exo.file, "Run file (.h5)")->required();
    ex->add_option("--csv", exo.csv_dir, "Directory to write series.csv and the event tables into");
    ex->add_option("--vtk", exo.vtk_dir, "Directory to write per snapshot disks_/contacts_/walls_<step>.vtp and the "
                                         "collections run.pvd (open it in ParaView), disks.pvd, contacts.pvd, walls.pvd into");
    ex->add_option("--lammps-dump", exo.lammps_dump, "LAMMPS text dump of the disks, one frame a snapshot (OVITO, read_dump); "
                                                     "FILE.contacts gets the contacts as a dump local");
    ex->add_option("--lammps-data", exo.lammps_data, "LAMMPS data file (atom_style sphere, 2D) of one snapshot (--step, "
                                                     "default the last)");
    ex->add_option("--from", exo.from, "--vtk, --lammps-dump: the first time exported (default: the first snapshot)");
    ex->add_option("--to", exo.to, "--vtk, --lammps-dump: the last time exported (default: the last snapshot)");
    ex->add_option("--every", exo.every, "--vtk, --lammps-dump: every K-th snapshot of the range")->capture_default_str();
    ex->add_option("--step", exo.step, "--lammps-data: the snapshot's step");
    ex->add_flag("-q,--quiet", exo.quiet, "No progress");
    ex->add_flag("-f,--force", exo.force, "Overwrite files that exist (without it, nothing is written when one would be)");

    gs::ReportOptions rpo;
    bool report_no_films = false;
    auto* rp = app.add_subcommand("report", "The paper's figures, pictures and films of a biaxial run beside the "
                                            "paper's numbers: DIR/index.html and DIR/report.json (docs/report.md)");
    rp->footer(gs::kReportHelp);
    rp->add_option("file", rpo.file, "Run file (.h5) of a biaxial run that reached its loading")->required();
    rp->add_option("-o,--output", rpo.out, "Folder to write the report into (created if absent)")->required();
    rp->add_flag("--no-films", report_no_films, "Leave the two films out (the rest as usual)");
    rp->add_flag("-q,--quiet", rpo.quiet, "No progress lines");
    rp->add_flag("-f,--force", rpo.force, "Replace a report already in the folder");

    gs::ModesOptions mod;
    bool modes_no_write = false;
    auto* md = app.add_subcommand("modes", "Lowest eigenvalues of the stiffness matrix K at a snapshot (Spectra)");
    md->add_option("file", mod.file, "Run file (.h5)")->required();
    std::string mod_step;
    md->add_option("--step", mod_step, "Step of the snapshot (decimal; leading zeros as in the snapshot names are fine)")
        ->required();
    md->add_option("-k", mod.k, "How many of the lowest eigenvalues")->capture_default_str();
    md->add_flag("--no-write", modes_no_write, "Do not store the lowest eigenvector under the snapshot");
    md->add_flag("--json", mod.json, "Print JSON");

    gs::EventsOptions evo;
    bool events_dry = false, events_stats = false;
    std::vector<std::string> events_files;
    auto* evc = app.add_subcommand("events", "Rebuild the precursor table offline from the series (the rule and rows "
                                             "of the online detector); --stats: statistics of the events of one or "
                                             "several run files");
    evc->footer(gs::kEventsHelp);
    evc->add_option("files", events_files, "Run file (.h5); several with --stats (their events pooled; a study's "
                                           "DIR/study.h5 stands for its finished cases)")->required();
    evc->add_option("--set", evo.sets, "Override an [events] parameter for the rebuild, e.g. events.threshold=0.05");
    evc->add_flag("--dry-run", events_dry, "Print the rebuilt events and the comparison; leave the file as it is");
    evc->add_flag("--stats", events_stats, "Only read the files' precursor tables and print the statistics of their "
                                           "events, pooled: sizes, E_kin peaks, waiting times (power-law fits), rate "
                                           "against f/f0");
    evc->add_flag("--json", evo.json, "Print JSON");

    gs::StepOptions step;
    auto* st = app.add_subcommand("step", "The console: advance a run step by step, look, draw, mark and rewind, "
                                          "change parameters (a prompt, a script or JSON)");
    st->footer(gs::kStepHelp);
    st->add_option("target", step.target, "Scene file (.toml) to start, or run file (.h5) to continue from its "
                                          "checkpoint (the file itself is not changed)")->required();
    st->add_option("--script", step.script, "Read the commands from this file instead of standard input");
    st->add_option("--set", step.sets, "Override a scene value when the session opens: section.key=value (repeatable)");
    st->add_flag("--json", step.json, "Print one JSON object per command result, one a line");
    st->add_flag("--keep-going", step.keep_going, "In a script, go on after a failed command (exit 2 at the end)");
    st->add_flag("--echo", step.echo, "Print each command of a script after the prompt before its result (transcripts)");

    gs::WorkbenchOptions wb;
    auto* wbc = app.add_subcommand("workbench", "The console in a browser: Dear ImGui panels drawn off screen, served "
                                                "over HTTP with a token (play, pause, scrub, zoom, inspect)");
    wbc->footer(gs::kWorkbenchHelp);
    wbc->add_option("target", wb.target, "Scene file (.toml) to start, or run file (.h5) to continue from its "
                                         "checkpoint (the file itself is not changed)")->required();
    wbc->add_option("--port", wb.port, "Port to listen on (0: any free port, printed)")->capture_default_str();
    wbc->add_option("--bind", wb.bind, "Address to listen on; anything but loopback warns (prefer an SSH tunnel)")
        ->capture_default_str();
    wbc->add_option("--set", wb.sets, "Override a scene value when the session opens: section.key=value (repeatable)");
    wbc->add_option("--size", wb.size, "Frame size WIDTHxHEIGHT")->capture_default_str();
    wbc->add_option("--out", wb.out, "Directory for snap, record, save run and save script")->capture_default_str();
    wbc->add_option("--fps", wb.fps, "Most frames a second drawn for new states while playing (input is drawn at once)")->capture_default_str();
    wbc->add_option("--quality", wb.quality, "JPEG quality 1 .. 100")->capture_default_str();

    gs::TradeoffOptions tro;
    auto* to = app.add_subcommand("tradeoff", "Measure speed against accuracy over a fixed matrix of settings and "
                                              "recommend (docs/tradeoff.md)");
    to->footer(gs::kTradeoffHelp);
    to->add_option("-o,--output", tro.dir, "Directory of the study (cases, runs, logs, the report)");
    to->add_flag("--quick", tro.quick, "The small matrix (biaxial_tiny, N 256 and 1024, a tenth of the LAMMPS steps): "
                                       "a few minutes");
    to->add_option("--jobs", tro.jobs, "Cases run at a time, each a child process")->capture_default_str();
    to->add_option("--seeds", tro.seeds, "Seeds of each biaxial setting at the base N (at least 5 for the spread)")
        ->capture_default_str();
    to->add_option("--scenes", tro.scenes, "Directory of the scenes it uses")->capture_default_str();
    to->add_option("--settings", tro.only, "Only these settings (and the reference), e.g. --settings spc_10 --settings gear; "
                                           "--list names them")->delimiter(',');
    to->add_flag("--list", tro.list, "Print the cases and exit");
    to->add_flag("--report", tro.report_only, "Write the report from the cases finished so far; run nothing");
    to->add_option("--case", tro.case_id, "Internal: run one case (what the child processes do)")->group("");

    gs::StudyOptions sto;
    auto* sy = app.add_subcommand("study", "Run an ensemble of runs (seeds, sizes, rates, any scene key) on this "
                                           "machine's cores or across MPI ranks, and gather it (docs/studies.md)");
    sy->footer(gs::kStudyHelp);
    sy->add_option("study", sto.file, "Study file (TOML), e.g. scenes/study_tiny.toml")->required();
    sy->add_option("-o,--output", sto.dir, "Directory of the study: the cases' run files, logs, records and "
                                           "study.h5 (an existing one goes on where it stopped)")->required();
    sy->add_option("--jobs", sto.jobs, "Cases at once on each rank (default: this machine's cores / the study's "
                                       "threads; 1 a rank under MPI)");
    sy->add_option("--only", sto.only, "Run only the cases with these values of an axis, e.g. --only packing.n=256,1024 "
                                       "(repeatable; the others wait)");
    sy->add_flag("--list", sto.list, "Print every case and where it stands; run nothing");
    sy->add_flag("--report-only", sto.report_only, "Gather the finished cases into study.h5 and the tables; run nothing");
    sy->add_flag("--retry-failed", sto.retry_failed, "Run the failed cases again from their start");
    sy->add_flag("-q,--quiet", sto.quiet, "No line per case");

    // A first word that is no command is a slip (or a file given without its command).
    std::vector<std::string> commands;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) commands.push_back(sub->get_name());
    if (argc > 1 && argv[1][0] != '-') {
        const std::string first = argv[1];
        bool known = false;
        for (const std::string& c : commands) known = known || c == first;
        if (!known) {
            std::string list;
            for (const std::string& c : commands) list += (list.empty() ? "" : ", ") + c;
            const std::string near = closest(first, commands);
            const bool looks_file = first.find('.') != std::string::npos || first.find('/') != std::string::npos;
            std::fprintf(stderr, "grainscope: %s is not a command%s; the commands are: %s%s\n", first.c_str(),
                         !near.empty() ? (" (did you mean `" + near + "`?)").c_str() : "", list.c_str(),
                         looks_file ? (" (a scene runs with `grainscope run " + first + "`, a run file is read by `grainscope info " +
                                       first + "`)").c_str()
                                    : "");
            std::fprintf(stderr, "Run `grainscope --help` for what each does.\n");
            return gs::kExitUsage;
        }
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ExtrasError& e) {
        // An option the command does not know: name it and the one probably meant.
        const CLI::App* sub = nullptr;
        for (const CLI::App* c : app.get_subcommands()) sub = c;
        std::string said;
        if (sub) {
            for (const std::string& extra : sub->remaining()) {
                if (extra.rfind("--", 0) != 0) continue;
                const std::string name = extra.substr(0, extra.find('='));
                const std::string near = closest(name, longOptions(*sub));
                said = fmt::format("grainscope {}: {} is not an option of `{}`{}", sub->get_name(), name, sub->get_name(),
                                   near.empty() ? "" : fmt::format(" (did you mean {}?)", near));
                break;
            }
            if (said.empty())
                said = fmt::format("grainscope {}: unexpected argument{} {}", sub->get_name(),
                                   sub->remaining().size() == 1 ? "" : "s", fmt::format("{}", fmt::join(sub->remaining(), " ")));
        }
        std::fprintf(stderr, "%s\nRun `grainscope %s --help` for its options.\n", said.empty() ? e.what() : said.c_str(),
                     sub ? sub->get_name().c_str() : "");
        return gs::kExitUsage;
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return gs::kExitUsage;
    }
    // Steps are decimal whatever their leading zeros (snapshot names are zero-padded).
    auto decimal = [](const std::string& text, long long& out) {
        char* end = nullptr;
        errno = 0;
        out = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || *end != '\0' || errno != 0) {
            std::fprintf(stderr, "grainscope: --step %s: expected a whole number\n", text.c_str());
            return false;
        }
        return true;
    };
    int code = gs::kExitUsage;
    if (r->parsed()) code = gs::runCommand(run);
    else if (s->parsed()) code = gs::resumeCommand(resume);
    else if (st->parsed()) code = gs::stepCommand(step);
    else if (wbc->parsed()) code = gs::workbenchCommand(wb);
    else if (to->parsed()) code = gs::tradeoffCommand(tro);
    else if (sy->parsed()) {
        if (sto.jobs < 0 || (sy->count("--jobs") && sto.jobs < 1)) {
            std::fprintf(stderr, "grainscope study: --jobs %d: must be at least 1\n", sto.jobs);
            return gs::kExitUsage;
        }
        code = gs::studyCommand(sto);
    }
    else if (i->parsed()) code = gs::infoCommand(info);
    else if (rd->parsed()) {
        ren.has_step = rd->count("--step") > 0;
        ren.has_time = rd->count("--time") > 0;
        ren.has_load = rd->count("--load") > 0;
        if (ren.has_step && !decimal(ren_step, ren.step)) return gs::kExitUsage;
        code = gs::renderCommand(ren);
    }
    else if (mv->parsed()) {
        mov.has_event = mv->count("--event") > 0;
        mov.has_every = mv->count("--every") > 0;
        code = gs::movieCommand(mov);
    }
    else if (pl->parsed()) {
        if (!plot_size.empty()) {
            char x = 0, rest = 0;
            if (std::sscanf(plot_size.c_str(), "%d%c%d%c", &plo.width, &x, &plo.height, &rest) != 3 || x != 'x') {
                std::fprintf(stderr, "grainscope: --size %s: expected WIDTHxHEIGHT, e.g. 800x600\n", plot_size.c_str());
                return gs::kExitUsage;
            }
        }
        plo.has_event = pl->count("--event") > 0;
        plo.file = plot_files.front();
        plo.pooled.assign(plot_files.begin() + 1, plot_files.end());
        if (gs::isStudyFile(plo.file)) {
            // A study's figures, or the event figures over its finished cases' run files.
            if (plo.figure.rfind("ensemble-", 0) == 0) {
                if (!plo.pooled.empty()) {
                    std::fprintf(stderr, "grainscope plot: --figure %s draws one study file (%zu files given)\n",
                                 plo.figure.c_str(), plot_files.size());
                    return gs::kExitUsage;
                }
                return gs::ensemblePlot(plo.file, plo.figure, plo.output, plo.width, plo.height, plo.force, plot_x);
            }
            if (plo.figure != "event-sizes" && plo.figure != "waiting-times" && plo.figure != "event-rate") {
                std::fprintf(stderr, "grainscope plot: %s is a study file: its figures are the ensemble-* ones "
                                     "(ensemble-failure, ensemble-spread, ...) and event-sizes, waiting-times and "
                                     "event-rate over its cases' events; --figure %s draws one run: give a case's "
                                     "run file (beside study.h5)\n",
                             plo.file.c_str(), plo.figure.c_str());
                return gs::kExitUsage;
            }
            std::vector<std::string> files = gs::studyRunFiles(plo.file);
            if (files.empty()) {
                std::fprintf(stderr, "grainscope plot: %s: no finished case to draw %s from\n", plo.file.c_str(),
                             plo.figure.c_str());
                return gs::kExitUsage;
            }
            plo.file = files.front();
            plo.pooled.assign(files.begin() + 1, files.end());
        }
        code = gs::plotCommand(plo);
    } else if (ex->parsed()) code = gs::exportCommand(exo);
    else if (evc->parsed()) {
        // A study file stands for its finished cases' run files (their events pooled).
        if (events_stats) {
            std::vector<std::string> expanded;
            for (const auto& f : events_files) {
                if (!gs::isStudyFile(f)) {
                    expanded.push_back(f);
                    continue;
                }
                const std::vector<std::string> cases = gs::studyRunFiles(f);
                expanded.insert(expanded.end(), cases.begin(), cases.end());
            }
            events_files = expanded;
        }
        if (events_stats) {
            if (!evo.sets.empty()) {
                std::fprintf(stderr, "grainscope: events --stats reads the recorded tables as they are: --set is for "
                                     "the rebuild (without --stats)\n");
                return gs::kExitUsage;
            }
            code = gs::eventStatsCommand({events_files, evo.json});
        } else if (events_files.size() != 1) {
            std::fprintf(stderr, "grainscope: events rebuilds the table of one run file (%zu given); several files "
                                 "are for --stats\n", events_files.size());
            return gs::kExitUsage;
        } else {
            evo.file = events_files.front();
            evo.write = !events_dry;
            code = gs::eventsCommand(evo);
        }
    } else if (rp->parsed()) {
        rpo.films = !report_no_films;
        code = gs::reportCommand(rpo);
    } else if (md->parsed()) {
        if (!decimal(mod_step, mod.step)) return gs::kExitUsage;
        mod.write = !modes_no_write;
        code = gs::modesCommand(mod);
    }
    // After a write error or a damaged file nothing more may reach the file, and HDF5's own
    // clean-up at exit could touch it (or crash on what it holds): leave without it.
    if (gs::h5::commitsStopped()) {
        std::fflush(nullptr);
        std::_Exit(code);
    }
    return code;
}
