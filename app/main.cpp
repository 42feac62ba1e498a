// grainscope: soft-sphere DEM of 2D granular assemblies (Welker & McNamara's biaxial test).
#include "commands.h"

#include <CLI/CLI.hpp>

#include <cstdio>

int main(int argc, char** argv) {
    CLI::App app{"grainscope: 2D soft-sphere DEM of granular assemblies under a biaxial load.\n"
                 "Runs are recorded in HDF5 (layout: docs/run-file.md).\n"
                 "Exit codes: 0 done, 1 numerical failure or write error, 2 bad input or usage, 130 interrupted."};
    app.require_subcommand(1);

    gs::RunOptions run;
    auto* r = app.add_subcommand("run", "Run a scene (TOML) from its start and record it");
    r->add_option("scene", run.scene, "Scene file, e.g. scenes/biaxial_small.toml")->required();
    r->add_option("-o,--output", run.output, "Run file to write (default runs/<scene name>.h5)");
    r->add_option("--set", run.sets, "Override a scene value: section.key=value (repeatable)");
    r->add_option("--until", run.until, "Stop (with a checkpoint) at this run time t; continue with `resume`");
    r->add_flag("-q,--quiet", run.quiet, "No progress line and no summary");
    r->add_flag("-f,--force", run.force, "Overwrite the run file if it exists");
    r->add_flag("--profile", run.profile, "Print the time spent in each stage of the step at the end");
    r->add_option("--checkpoint-every", run.checkpoint_every, "Wall-clock seconds between checkpoints")
        ->capture_default_str()->check(CLI::PositiveNumber);
    r->add_flag("--durable", run.durable,
                "fdatasync every commit of the run file, so that it also survives a power cut (slower)");

    gs::ResumeOptions resume;
    auto* s = app.add_subcommand("resume", "Continue a run from its checkpoint, appending to the same file");
    s->add_option("file", resume.file, "Run file (.h5)")->required();
    s->add_option("--until", resume.until, "Stop at this run time t (as in /series/t); default: the scene's own stop");
    s->add_flag("-q,--quiet", resume.quiet, "No progress line and no summary");
    s->add_flag("--profile", resume.profile, "Print the time spent in each stage of the step at the end");
    s->add_option("--checkpoint-every", resume.checkpoint_every, "Wall-clock seconds between checkpoints")
        ->capture_default_str()->check(CLI::PositiveNumber);
    s->add_flag("--durable", resume.durable,
                "fdatasync every commit of the run file, so that it also survives a power cut (slower)");

    gs::InfoOptions info;
    auto* i = app.add_subcommand("info", "Summarise a run file");
    i->add_option("file", info.file, "Run file (.h5)")->required();
    i->add_flag("--json", info.json, "Print JSON");
    i->add_flag("--verify", info.verify,
                "Also read every dataset and attribute (snapshots included) and check every checksum; "
                "exit 2 naming the first damaged object");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return gs::kExitUsage;
    }
    if (r->parsed()) return gs::runCommand(run);
    if (s->parsed()) return gs::resumeCommand(resume);
    if (i->parsed()) return gs::infoCommand(info);
    return gs::kExitUsage;
}
