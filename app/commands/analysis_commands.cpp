#include "analysis_commands.h"

#include "commands.h"
#include "runfile/file_lock.h"
#include "modes.h"
#include "runfile/run_edits.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"
#include "runfile/snapshot_state.h"
#include "engine/stiffness.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>

namespace gs {

int modesCommand(const ModesOptions& o) {
    h5::silenceErrors();
    auto err = [](const std::string& m) {
        std::fprintf(stderr, "grainscope: %s\n", m.c_str());
        return static_cast<int>(kExitUsage);
    };
    if (o.step < 0) return err("modes needs --step S: the step of a snapshot (grainscope info lists the run)");
    if (o.k < 1 || o.k > 200) return err(fmt::format("-k {}: must be in 1 .. 200", o.k));
    try {
        SceneParams scene;
        SnapshotData d;
        std::vector<double> vec;
        Modes modes;
        double seconds = 0;
        std::size_t dofs = 0;
        Real rbar = 0;
        std::vector<Id> ids;
        {
            const RunFileReader f(o.file);
            scene = parseStoredScene(f.sceneText(), o.file + ":/scene");
            if (!f.hasSnapshot(o.step)) {
                std::string list;
                int count = 0;
                for (const std::string& name : f.snapshotNames()) {
                    if (count < 40) list += " " + std::to_string(std::stoll(name));
                    ++count;
                }
                return err(fmt::format("{}: no snapshot at step {}; the snapshots are at steps{}{}", o.file, o.step,
                                       list.empty() ? " (none)" : list, count > 40 ? " ..." : ""));
            }
            d = f.snapshot(o.step);
            Simulation sim = simulationFromSnapshot(d, scene, f.file());
            const auto t0 = std::chrono::steady_clock::now();
            modes = stiffnessModes(sim, o.k);
            seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            dofs = stiffnessDofs(sim);
            rbar = stiffnessRotationScale(sim);
            ids = sim.state().particles.id;
        }
        const std::size_t n = d.r.size();
        if (o.json) {
            std::printf("{\"file\": \"%s\", \"step\": %lld, \"t\": %.17g, \"dofs\": %zu, \"eigenvalues\": [", o.file.c_str(),
                        o.step, d.t, dofs);
            for (std::size_t k = 0; k < modes.eigenvalues.size(); ++k)
                std::printf("%s%.10g", k ? ", " : "", modes.eigenvalues[k]);
            std::printf("], \"zero_modes\": %d, \"nonzero\": [", modes.zero_modes);
            for (std::size_t k = 0; k < modes.nonzero.size(); ++k) std::printf("%s%.10g", k ? ", " : "", modes.nonzero[k]);
            std::printf("], \"seconds\": %.3f}\n", seconds);
        } else {
            std::printf("%s, snapshot step %lld (t = %.6g, f/f0 = %.5g): %zu degrees of freedom, %zu lowest eigenvalues "
                        "of the symmetric part of K (%.2f s):\n",
                        o.file.c_str(), o.step, d.t, scene.type == SceneType::Biaxial ? d.f_y / scene.walls.f0 : 0.0,
                        dofs, modes.eigenvalues.size(), seconds);
            for (std::size_t k = 0; k < modes.eigenvalues.size(); ++k)
                std::printf("  lambda_%zu = %.8g%s\n", k, modes.eigenvalues[k],
                            modes.eigenvalues[k] < 0 ? "  (negative: v.K.v < 0 along it; K is not symmetric where contacts "
                                                                "slide, so this alone does not make it unstable)"
                                                              : "");
            if (modes.zero_modes > 0) {
                std::printf("  %d exact zero modes (disks without contacts, spins without friction); the lowest of "
                            "the rest:", modes.zero_modes);
                for (double v : modes.nonzero) std::printf(" %.8g", v);
                std::printf("\n");
            }
        }
        if (o.write && modes.lowest_vector.size() >= 3 * n) {
            // Per disk in id order: (ux, uy, rbar * omega) of the lowest mode.
            std::vector<double> v(3 * n);
            for (std::size_t slot = 0; slot < n; ++slot)
                for (int c = 0; c < 3; ++c) v[3 * ids[slot] + c] = modes.lowest_vector[3 * slot + c];
            FileLock lock = FileLock::acquire(o.file, /*create=*/false);
            ModeRecord m;
            m.vector = std::move(v);
            m.eigenvalues = modes.eigenvalues;
            m.rotation_scale = rbar;
            if (modes.lowest_vector.size() == 3 * n + 2) {
                m.has_walls = true;
                m.wall_right = modes.lowest_vector[3 * n];
                m.wall_top = modes.lowest_vector[3 * n + 1];
            }
            writeSnapshotMode(o.file, o.step, m);
            if (!o.json)
                std::printf("  lowest eigenvector stored as /snapshots/%s/mode_vector (N x 3: ux, uy, rbar omega; rbar = %.4g)\n",
                            snapshotName(o.step).c_str(), rbar);
        }
    } catch (const LockError& e) {
        return err(fmt::format("cannot store the mode: {} (use --no-write while a run writes the file)", e.what()));
    } catch (const h5::H5Error& e) {
        return err(fmt::format("{}: {}", o.file, e.what()));
    } catch (const SceneError& e) {
        return err(e.what());
    } catch (const std::exception& e) {
        return err(fmt::format("{}: {}", o.file, e.what()));
    }
    return kExitOk;
}

} // namespace gs
