// biaxial_tiny end to end through the command: preparation, loading, failure, and
// the invariants of the recorded run.
#include "runfile/h5.h"
#include "helpers.h"
#include "runfile/recorder.h"
#include "scene/scene_file.h"

#include "runfile/version.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

namespace gs {
namespace {

class BiaxialTiny : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        h5::silenceErrors();
        path_ = test::scratchDir("biaxial_tiny") + "/tiny.h5";
        result_ = test::runCommand(test::grainscope() + " run " + test::sourceDir() + "/scenes/biaxial_tiny.toml -o " +
                                   path_ + " --quiet");
    }
    static std::string path_;
    static test::CommandResult result_;

    std::map<std::string, std::vector<double>> series(h5::Handle& f) {
        std::map<std::string, std::vector<double>> s;
        for (const char* n : {"t", "step", "phase", "f_over_f0", "strain", "sliding", "contacts", "ekin", "fw_left",
                              "fw_right", "fw_bottom", "fw_top", "f_x", "f_y", "cs", "sc", "so", "co", "os", "oc"})
            s[n] = h5::readDoubles(f, std::string("series/") + n);
        return s;
    }
};
std::string BiaxialTiny::path_;
test::CommandResult BiaxialTiny::result_;

TEST_F(BiaxialTiny, RunsThroughPreparationAndLoadingToFailure) {
    ASSERT_EQ(result_.code, 0) << result_.output;
    h5::Handle f = h5::openFile(path_, false);
    ASSERT_TRUE(h5::exists(f, "events/failure"));
    h5::Handle ev = h5::openGroup(f, "events/failure");
    const double ff = h5::getAttrDouble(ev, "f_over_f0");
    EXPECT_GT(ff, 1.2);
    EXPECT_LT(ff, 4.0);
    // The wall time to the end of the preparation and to failure, within the run's.
    const double w_prep = h5::getAttrDouble(h5::openGroup(f, "events/loading_start"), "wall_seconds");
    const double w_fail = h5::getAttrDouble(ev, "wall_seconds");
    EXPECT_GT(w_prep, 0);
    EXPECT_GT(w_fail, w_prep);
    EXPECT_LE(w_fail, h5::getAttrDouble(f, "wall_seconds"));
    const auto info = test::runCommand(test::grainscope() + " info " + path_);
    EXPECT_NE(info.output.find("wall time from the start to failure = "), std::string::npos) << info.output;
    auto s = series(f);
    const auto& ph = s["phase"];
    EXPECT_EQ(ph.front(), 0);
    EXPECT_EQ(ph.back(), 2);
    EXPECT_TRUE(std::is_sorted(ph.begin(), ph.end()));
    EXPECT_GE(s["strain"].back(), 0.25 - 1e-3);
    // Failure is the first row whose strain crosses the threshold.
    const double t_fail = h5::getAttrDouble(ev, "t");
    for (std::size_t k = 0; k < ph.size(); ++k)
        if (s["t"][k] < t_fail - 1e-12 && ph[k] == 2) {
            EXPECT_LT(s["strain"][k], 0.05);
        }
    // All series have the same length.
    for (const auto& [name, col] : s) EXPECT_EQ(col.size(), ph.size()) << name;
}

TEST_F(BiaxialTiny, ContactForcesObeyCoulombInEverySnapshot) {
    ASSERT_EQ(result_.code, 0) << result_.output;
    h5::Handle f = h5::openFile(path_, false);
    const SceneParams scene = parseScene(h5::readString(f, "scene"), "scene");
    const double mu = scene.contact.mu;
    h5::Handle snaps = h5::openGroup(f, "snapshots");
    hsize_t count = 0;
    H5Gget_num_objs(snaps, &count);
    ASSERT_GE(count, 5u);
    int sliding_seen = 0;
    for (hsize_t k = 0; k < count; ++k) {
        char name[64];
        H5Gget_objname_by_idx(snaps, k, name, sizeof name);
        h5::Handle g = h5::openGroup(snaps, name);
        if (h5::getAttrInt(g, "phase") != 2) continue;
        const auto fn = h5::readDoubles(g, "contact_fn"), ft = h5::readDoubles(g, "contact_ft");
        const auto st = h5::readInts(g, "contact_status");
        for (std::size_t c = 0; c < fn.size(); ++c) {
            EXPECT_GE(fn[c], 0.0);
            EXPECT_LE(std::abs(ft[c]), mu * fn[c] * (1 + 1e-12) + 1e-300);
            if (st[c] == 1) {
                ++sliding_seen;
                EXPECT_NEAR(std::abs(ft[c]), mu * fn[c], 1e-12 * mu * fn[c]);
            } else {
                EXPECT_LT(std::abs(ft[c]), mu * fn[c] * (1 + 1e-12));
            }
        }
    }
    EXPECT_GT(sliding_seen, 10);
}

TEST_F(BiaxialTiny, SlidingCountInSeriesEqualsSnapshotAtTheSameStep) {
    ASSERT_EQ(result_.code, 0) << result_.output;
    h5::Handle f = h5::openFile(path_, false);
    auto s = series(f);
    int matched = 0;
    for (std::size_t k = 0; k < s["step"].size(); ++k) {
        const std::string name = "snapshots/" + snapshotName(static_cast<std::int64_t>(s["step"][k]));
        if (!h5::exists(f, name)) continue;
        h5::Handle g = h5::openGroup(f, name);
        const auto st = h5::readInts(g, "contact_status");
        EXPECT_EQ(s["sliding"][k], std::count(st.begin(), st.end(), 1)) << name;
        EXPECT_EQ(s["contacts"][k], static_cast<double>(st.size())) << name;
        ++matched;
    }
    EXPECT_GE(matched, 5);
}

TEST_F(BiaxialTiny, OppositeWallForcesBalanceAtRestAndStrainRisesWithLoad) {
    ASSERT_EQ(result_.code, 0) << result_.output;
    h5::Handle f = h5::openFile(path_, false);
    auto s = series(f);
    const auto& ph = s["phase"];
    // The last row before loading: the packing is at rest.
    std::size_t k0 = 0;
    while (k0 + 1 < ph.size() && ph[k0 + 1] < 2) ++k0;
    EXPECT_LT(s["ekin"][k0], 1e-6);
    EXPECT_NEAR(s["fw_left"][k0], s["fw_right"][k0], 1e-3 * s["f_x"][k0]);
    EXPECT_NEAR(s["fw_bottom"][k0], s["fw_top"][k0], 1e-3 * s["f_y"][k0]);
    EXPECT_NEAR(s["fw_right"][k0], s["f_x"][k0], 1e-3 * s["f_x"][k0]);
    // Strain against load, before failure: rises (allowing small vibrations).
    double last = -1, first_loaded = NAN;
    int rises = 0, drops = 0;
    for (std::size_t k = k0 + 1; k < ph.size(); ++k) {
        if (s["strain"][k] >= 0.05) break;
        if (std::isnan(first_loaded)) first_loaded = s["strain"][k];
        if (s["strain"][k] > last + 1e-6) ++rises;
        if (s["strain"][k] < last - 1e-4) ++drops;
        last = s["strain"][k];
    }
    EXPECT_GT(last, first_loaded + 0.005);
    EXPECT_GT(rises, 20);
    EXPECT_LE(drops, 2);
}

TEST_F(BiaxialTiny, TransitionCountsAddUpToTheChangeInContacts) {
    ASSERT_EQ(result_.code, 0) << result_.output;
    h5::Handle f = h5::openFile(path_, false);
    auto s = series(f);
    // M changes by (O->C + O->S) - (C->O + S->O); M_s by (C->S + O->S) - (S->C + S->O).
    for (std::size_t k = 1; k < s["t"].size(); ++k) {
        EXPECT_EQ(s["contacts"][k] - s["contacts"][k - 1], s["oc"][k] + s["os"][k] - s["co"][k] - s["so"][k]) << k;
        EXPECT_EQ(s["sliding"][k] - s["sliding"][k - 1], s["cs"][k] + s["os"][k] - s["sc"][k] - s["so"][k]) << k;
    }
}

TEST(Biaxial, ZeroLengthStagesStillRecordEveryPhaseEvent) {
    h5::silenceErrors();
    const std::string out = test::scratchDir("zero_stage") + "/z.h5";
    const auto r = test::runCommand(test::grainscope() + " run " + test::sourceDir() +
                                    "/scenes/biaxial_tiny.toml --set prepare.global_damping_time=0 "
                                    "--set prepare.particle_damping_time=0 --until 0.01 --quiet -o " + out);
    ASSERT_EQ(r.code, 0) << r.output;
    h5::Handle f = h5::openFile(out, false);
    EXPECT_TRUE(h5::exists(f, "events/particle_damping_start"));
    EXPECT_TRUE(h5::exists(f, "events/loading_start"));
}

TEST_F(BiaxialTiny, InfoSummarisesTheRun) {
    ASSERT_EQ(result_.code, 0) << result_.output;
    const auto r = test::runCommand(test::grainscope() + " info " + path_ + " --json");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("\"n\": 256"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"failure_f_over_f0\": "), std::string::npos);
    EXPECT_EQ(r.output.find("\"failure_f_over_f0\": null"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"mean_overlap_ratio_prepared\""), std::string::npos);
    // Who made it: this build's commit, as the file's root attribute has it.
    EXPECT_NE(r.output.find(std::string("\"git_commit\": \"") + gitCommit() + "\""), std::string::npos) << r.output;
    const auto text = test::runCommand(test::grainscope() + " info " + path_);
    ASSERT_EQ(text.code, 0) << text.output;
    EXPECT_NE(text.output.find(std::string("(commit ") + gitCommit() + ") at "), std::string::npos) << text.output;
}

} // namespace
} // namespace gs
