// A Simulation rebuilt from a snapshot (app/runfile/snapshot_state.cpp) must carry the contact history
// of the run: tangential springs, tangential forces, statuses, and so the same stiffness
// matrix K. Regression test for the lost springs: the snapshot lists its contacts in the
// engine's pair order (by storage slot) with the ids of the disks, which is not sorted by
// (id_i, id_j), and rebuildPairs re-attaches the history only from a list sorted by (i, j).
#include "helpers.h"
#include "runfile/recorder.h"
#include "scene/scene_file.h"
#include "engine/setup.h"
#include "runfile/snapshot_state.h"
#include "engine/stiffness.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <map>

namespace gs {
namespace {

TEST(SnapshotState, RestoresSpringsForcesStatusesAndK) {
    // biaxial_tiny with a short preparation, then 1 time unit of loading (friction on, some
    // contacts sliding).
    SceneParams p = loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml",
                              {parseOverride("prepare.global_damping_time=1.0"),
                               parseOverride("prepare.particle_damping_time=1.0")});
    Simulation sim(p, makeInitialState(p));
    while (!(sim.state().protocol.phase == Phase::Loading && sim.state().time > sim.state().protocol.t_load_start + 1.0))
        sim.step();

    const SnapshotData d = collectSnapshot(sim);
    int out_of_order = 0, sliding = 0;
    for (std::size_t q = 1; q < d.contact_fn.size(); ++q) out_of_order += d.contact_ij[2 * q] < d.contact_ij[2 * q - 2];
    for (auto s : d.contact_status) sliding += s == 1;
    ASSERT_GT(out_of_order, 0) << "the snapshot's contacts happen to be sorted by id: the test does not test";
    ASSERT_GT(sliding, 0);

    const std::string dir = test::scratchDir("snapshot_state");
    h5::Handle f = h5::createFile(dir + "/empty.h5"); // no /events: lx0, ly0 stay 0 (K does not use them)
    Simulation back = simulationFromSnapshot(d, p, f);

    // Contact by contact, matched by the pair of ids.
    std::map<std::pair<Id, Id>, Index> orig;
    {
        const auto& c = sim.state().pairs;
        const auto& q = sim.state().particles;
        for (Index k = 0; k < c.size(); ++k) {
            if (c.status[k] == ContactStatus::Open) continue;
            Id a = q.id[c.i[k]], b = q.id[c.j[k]];
            if (a > b) std::swap(a, b);
            orig[{a, b}] = k;
        }
    }
    const auto& c = back.state().pairs;
    const auto& q = back.state().particles;
    int matched = 0;
    for (Index k = 0; k < c.size(); ++k) {
        if (c.status[k] == ContactStatus::Open) continue;
        Id a = q.id[c.i[k]], b = q.id[c.j[k]];
        if (a > b) std::swap(a, b);
        const auto it = orig.find({a, b});
        ASSERT_NE(it, orig.end());
        const Index o = it->second;
        ++matched;
        EXPECT_EQ(c.status[k], sim.state().pairs.status[o]) << "pair " << a << "-" << b;
        // Forces to ~1e-9 (the dashpots see end-of-step velocities; ft of a contact is ~1e-3).
        EXPECT_NEAR(c.ft[k], sim.state().pairs.ft[o], 1e-7 + 1e-5 * std::abs(sim.state().pairs.ft[o]))
            << "pair " << a << "-" << b;
        // The spring is recovered from Ft = -kt D - gamma_t D' with the recorded (end of step)
        // velocities where the engine used the half-step ones: equal to ~1e-4 relative (springs
        // are ~1e-6; without the history they come back as 0).
        EXPECT_NEAR(c.spring[k], sim.state().pairs.spring[o], 1e-3 * std::abs(sim.state().pairs.spring[o]) + 1e-10)
            << "pair " << a << "-" << b;
    }
    EXPECT_EQ(matched, static_cast<int>(orig.size()));

    // Hence the same lowest eigenvalues of K_sym (slot orders differ; the spectrum does not).
    auto spectrum = [](const Simulation& s) {
        const Eigen::MatrixXd K = Eigen::MatrixXd(assembleStiffness(s));
        return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (K + K.transpose())).eigenvalues().eval();
    };
    const Eigen::VectorXd e0 = spectrum(sim), e1 = spectrum(back);
    ASSERT_EQ(e0.size(), e1.size());
    std::printf("lowest eigenvalues of K_sym, run: %g %g %g, rebuilt: %g %g %g; max difference %g\n", e0[0], e0[1], e0[2],
                e1[0], e1[1], e1[2], (e1 - e0).cwiseAbs().maxCoeff());
    for (int k = 0; k < e0.size(); ++k) EXPECT_NEAR(e1[k], e0[k], 1e-6 * e0.cwiseAbs().maxCoeff()) << "eigenvalue " << k;
}

} // namespace
} // namespace gs
