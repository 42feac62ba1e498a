// HDF5 round trips: series, snapshots, checkpoint.
#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "engine/observables.h"
#include "runfile/recorder.h"
#include "runfile/run_reader.h"
#include "runfile/snapshot.h"
#include "scene/scene_file.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>

namespace gs {
namespace {

TEST(H5, SeriesAppendsAndReopens) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("series") + "/s.h5";
    {
        h5::Handle f = h5::createFile(path);
        h5::Handle g = h5::openOrCreateGroup(f, "series");
        h5::Series s(g, {"a", "b"});
        for (int k = 0; k < 3000; ++k) s.append({double(k), 0.5 * k});
        EXPECT_EQ(s.rows(), 3000u);
    }
    {
        h5::Handle f = h5::openFile(path, true);
        h5::Handle g = h5::openGroup(f, "series");
        h5::Series s(g, {"a", "b"});
        EXPECT_EQ(s.rows(), 3000u);
        s.append({-1.0, -2.0});
    }
    h5::Handle f = h5::openFile(path, false);
    const auto a = h5::readDoubles(f, "series/a"), b = h5::readDoubles(f, "series/b");
    ASSERT_EQ(a.size(), 3001u);
    ASSERT_EQ(b.size(), 3001u);
    EXPECT_EQ(a[1234], 1234.0);
    EXPECT_EQ(b[1234], 617.0);
    EXPECT_EQ(a.back(), -1.0);
    EXPECT_EQ(b.back(), -2.0);
}

TEST(H5, RecorderWritesSeriesAndSnapshotThatReadBack) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("recorder") + "/r.h5";
    SceneParams p = test::gasScene(60, 0.2, 0.01, 0.5, 2);
    p.duration = 0.02;
    Simulation sim(p, makeInitialState(p));
    for (int k = 0; k < 500; ++k) sim.step();
    std::vector<Sample> rows;
    {
        auto rec = Recorder::create(path, p);
        for (int k = 0; k < 5; ++k) {
            for (int j = 0; j < 50; ++j) sim.step();
            rows.push_back(measure(sim));
            rec->onSample(sim, rows.back());
            sim.mutableState().transitions_sample.fill(0); // as sampleNow does: counts per row
        }
        rec->writeSnapshot(sim);
    }
    h5::Handle f = h5::openFile(path, false);
    EXPECT_EQ(h5::getAttrString(f, "grainscope_version").empty(), false);
    EXPECT_TRUE(h5::hasAttr(f, "git_commit"));
    EXPECT_TRUE(h5::hasAttr(f, "created_utc"));
    EXPECT_EQ(parseScene(h5::readString(f, "scene"), "x").particles.x, p.particles.x);
    const auto& names = sampleNames();
    for (std::size_t c = 0; c < names.size(); ++c) {
        const auto col = h5::readDoubles(f, "series/" + names[c]);
        ASSERT_EQ(col.size(), rows.size()) << names[c];
        for (std::size_t k = 0; k < rows.size(); ++k) {
            const Real want = sampleValues(rows[k])[c];
            if (std::isnan(want)) {
                EXPECT_TRUE(std::isnan(col[k]));
            } else {
                EXPECT_EQ(col[k], want) << names[c];
            }
        }
    }
    const std::string snap = "snapshots/" + snapshotName(sim.state().step);
    ASSERT_TRUE(h5::exists(f, snap));
    h5::Handle g = h5::openGroup(f, snap);
    EXPECT_EQ(h5::getAttrDouble(g, "t"), sim.state().time);
    EXPECT_EQ(h5::getAttrInt(g, "step"), sim.state().step);
    const auto x = h5::readDoubles(g, "x");
    const auto& q = sim.state().particles;
    ASSERT_EQ(x.size(), 2u * q.size());
    for (Index k = 0; k < q.size(); ++k) {
        EXPECT_EQ(x[2 * q.id[k]], q.x[k]);
        EXPECT_EQ(x[2 * q.id[k] + 1], q.y[k]);
    }
    const auto ij = h5::readInts(g, "contact_ij");
    const auto fn = h5::readDoubles(g, "contact_fn");
    const auto normal = h5::readDoubles(g, "contact_normal");
    EXPECT_EQ(ij.size(), 2 * fn.size());
    EXPECT_EQ(static_cast<Real>(fn.size()), rows.back().contacts);
    for (std::size_t k = 0; k < fn.size(); ++k) {
        EXPECT_LT(ij[2 * k], ij[2 * k + 1]);
        EXPECT_NEAR(std::hypot(normal[2 * k], normal[2 * k + 1]), 1.0, 1e-14);
    }
}

TEST(H5, CheckpointRoundTripsEveryField) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("checkpoint") + "/c.h5";
    SceneParams p = test::gasScene(80, 0.25, 0.01, 0.5, 3);
    Simulation sim(p, makeInitialState(p));
    for (int k = 0; k < 1500; ++k) sim.step();
    {
        h5::Handle f = h5::createFile(path);
        writeCheckpoint(f, sim.state());
        writeCheckpoint(f, sim.state()); // overwrite in place
    }
    h5::Handle f = h5::openFile(path, false);
    const State s = readCheckpoint(f);
    const State& o = sim.state();
    EXPECT_EQ(s.particles.x, o.particles.x);
    EXPECT_EQ(s.particles.vy, o.particles.vy);
    EXPECT_EQ(s.particles.torque, o.particles.torque);
    EXPECT_EQ(s.particles.id, o.particles.id);
    EXPECT_EQ(s.pairs.i, o.pairs.i);
    EXPECT_EQ(s.pairs.spring, o.pairs.spring);
    EXPECT_EQ(s.pairs.status, o.pairs.status);
    EXPECT_EQ(s.pairs.x_ref, o.pairs.x_ref);
    EXPECT_EQ(s.time, o.time);
    EXPECT_EQ(s.step, o.step);
    EXPECT_EQ(s.transitions, o.transitions);
    EXPECT_EQ(s.energy0, o.energy0);
}

// A snapshot's datasets are stored shuffled and deflated with the Fletcher-32 checksum last
// (over the stored bytes); a plain one (as in files before compression) reads the same.
TEST(H5, SnapshotsAreStoredCompressedWithTheChecksumLastAndPlainOnesStillRead) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("compressed") + "/z.h5";
    SceneParams p = test::gasScene(300, 0.3, 0.012, 1.0, 7);
    Simulation sim(p, makeInitialState(p));
    SnapshotData d;
    for (int k = 0; k < 20000 && d.contact_fn.size() < 5; ++k) {
        sim.step();
        if (k % 100 == 0) d = collectSnapshot(sim);
    }
    ASSERT_GE(d.contact_fn.size(), 5u) << "the gas should have touching pairs";
    {
        h5::Handle f = h5::createFile(path);
        h5::Handle g = h5::openOrCreateGroup(f, "snapshots");
        writeSnapshotData(g, d);                                   // the recorder's way
        writeSnapshotData(g, d, "plain", h5::Storage::Plain);      // as before compression
    }
    h5::Handle f = h5::openFile(path, false);
    const std::string compressed = "snapshots/" + snapshotName(d.step);
    auto filters = [&](const std::string& set) {
        h5::Handle s(H5Dopen2(f, set.c_str(), H5P_DEFAULT));
        h5::Handle dcpl(H5Dget_create_plist(s));
        std::vector<H5Z_filter_t> out;
        for (int k = 0; k < H5Pget_nfilters(dcpl); ++k) {
            unsigned flags = 0, conf = 0;
            std::size_t n = 0;
            out.push_back(H5Pget_filter2(dcpl, k, &flags, &n, nullptr, 0, nullptr, &conf));
        }
        return out;
    };
    for (const char* set : {"x", "v", "r", "contact_ij", "contact_status", "contact_normal"}) {
        EXPECT_EQ(filters(compressed + "/" + set),
                  (std::vector<H5Z_filter_t>{H5Z_FILTER_SHUFFLE, H5Z_FILTER_DEFLATE, H5Z_FILTER_FLETCHER32}))
            << set;
        EXPECT_EQ(filters(std::string("snapshots/plain/") + set), std::vector<H5Z_filter_t>{H5Z_FILTER_FLETCHER32})
            << set;
    }
    for (const std::string& name : {compressed, std::string("snapshots/plain")}) {
        const SnapshotData r = readSnapshotData(h5::openGroup(f, name));
        EXPECT_EQ(r.x, d.x) << name;
        EXPECT_EQ(r.v, d.v) << name;
        EXPECT_EQ(r.theta, d.theta) << name;
        EXPECT_EQ(r.omega, d.omega) << name;
        EXPECT_EQ(r.r, d.r) << name;
        EXPECT_EQ(r.walls, d.walls) << name;
        EXPECT_EQ(r.contact_ij, d.contact_ij) << name;
        EXPECT_EQ(r.contact_status, d.contact_status) << name;
        EXPECT_EQ(r.contact_fn, d.contact_fn) << name;
        EXPECT_EQ(r.contact_ft, d.contact_ft) << name;
        EXPECT_EQ(r.contact_point, d.contact_point) << name;
        EXPECT_EQ(r.contact_normal, d.contact_normal) << name;
    }
}

// `info` says how big each part of the file is: the parts' stored bytes add up to no more
// than the file, the snapshots' raw bytes are their values' (counted here from what they
// read back), and compression gains at least 1.25 : 1 on them (1.40 measured on this run).
TEST(H5, InfoSaysHowBigEachPartOfTheFileIs) {
    h5::silenceErrors();
    const std::string file = test::sharedRun(test::sourceDir() + "/scenes/biaxial_tiny.toml");
    const auto r = test::runCommand(test::grainscope() + " info " + file + " --json");
    ASSERT_EQ(r.code, 0) << r.output;
    const auto j = nlohmann::json::parse(r.output);
    ASSERT_TRUE(j.contains("sizes")) << r.output;
    const auto& z = j["sizes"];
    for (const char* part : {"series", "snapshots", "event_states", "events", "checkpoint"}) {
        ASSERT_TRUE(z.contains(part)) << part;
        EXPECT_TRUE(z[part].contains("stored_bytes") && z[part].contains("raw_bytes")) << part;
        EXPECT_GT(z[part]["stored_bytes"].get<std::uint64_t>(), 0u) << part;
    }
    const auto file_bytes = z["file_bytes"].get<std::uint64_t>();
    EXPECT_EQ(file_bytes, std::filesystem::file_size(file));
    std::uint64_t parts = 0;
    for (const char* part : {"series", "snapshots", "event_states", "events", "checkpoint"})
        parts += z[part]["stored_bytes"].get<std::uint64_t>();
    EXPECT_LE(parts, file_bytes);
    EXPECT_EQ(parts + z["rest_bytes"].get<std::uint64_t>(), file_bytes);

    // The snapshots, counted and measured from what they read back.
    const RunFileReader f(file);
    std::uint64_t raw = 0;
    std::size_t dense = 0;
    for (const SnapshotInfo& s : f.snapshots()) {
        const SnapshotData d = f.snapshot(s);
        raw += 8 * (d.x.size() + d.v.size() + d.theta.size() + d.omega.size() + d.r.size() + d.walls.size() +
                    d.contact_ij.size() + d.contact_status.size() + d.contact_fn.size() + d.contact_ft.size() +
                    d.contact_point.size() + d.contact_normal.size() + (d.periodic ? 4 : 0));
        dense += s.dense;
    }
    const auto& sn = z["snapshots"];
    EXPECT_EQ(sn["count"].get<std::size_t>(), f.snapshots().size());
    EXPECT_EQ(sn["dense"].get<std::size_t>(), dense);
    EXPECT_GT(dense, 0u) << "biaxial_tiny keeps dense snapshots";
    EXPECT_EQ(sn["raw_bytes"].get<std::uint64_t>(), raw);
    const auto stored = sn["stored_bytes"].get<std::uint64_t>();
    EXPECT_GE(double(raw) / double(stored), 1.25) << "snapshots should be stored compressed";
    EXPECT_NEAR(sn["ratio"].get<double>(), double(raw) / double(stored), 1e-12);
    EXPECT_LT(sn["dense_stored_bytes"].get<std::uint64_t>(), stored);
    EXPECT_EQ(z["event_states"]["events"].get<std::size_t>(), f.eventStates().size());
    EXPECT_EQ(z["series"]["rows"].get<std::size_t>(), f.requiredColumn("t").size());

    const auto text = test::runCommand(test::grainscope() + " info " + file);
    ASSERT_EQ(text.code, 0) << text.output;
    for (const char* line : {"\n  sizes (", "\n    series ", "\n    snapshots ", "\n    checkpoint ", "\n    file "})
        EXPECT_NE(text.output.find(line), std::string::npos) << line << "\n" << text.output;
}

} // namespace
} // namespace gs
