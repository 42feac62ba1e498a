// The precursor catalogue (runfile/event_catalogue.h) on a small synthetic run file whose rows
// and snapshots are planted, so that every measure is known: one event with all its snapshots
// (finite values, checked against the planted ones) and one with none of them near it (NaN,
// with the documented reason), the run's failure hiding the snapshot after it.
#include "runfile/event_catalogue.h"
#include "runfile/h5.h"
#include "runfile/layout.h"
#include "runfile/recorder.h"
#include "runfile/run_file.h"
#include "runfile/run_reader.h"
#include "runfile/snapshot.h"
#include "scene/scene_file.h"
#include "engine/setup.h"
#include "helpers.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace gs {
namespace {

namespace mc = layout::event::measure;

constexpr int kDisks = 256; // biaxial_tiny's N
constexpr double kSide = 1.0 / 16, kRadius = 0.45 * kSide;
constexpr double kBurstX = 0.53, kBurstY = 0.47; // the planted epicentre
constexpr double kTFailure = 2.8;

// The series: regular rows every 0.01 on [1, 3], dense rows every 0.001 on [1.5, 1.7]. The
// events' times are rows' times, computed as the rows' are.
double regularT(int k) { return 1 + 0.01 * k; }
double denseT(int k, int j) { return regularT(k) + 0.001 * j; }
double stressAt(double t) { return 1 + 0.1 * (t - 1) - (t > 1.5505 && t < 1.5905 ? 0.03 : 0); }
double elasticAt(double t) { return 0.01 + 0.001 * (t - 1) - (t >= 1.5995 ? 0.002 : 0); }
double workAt(double t) { return 0.005 * (t - 1); }
double contactsAt(double t) { return 300 + (t > 1.5595 && t < 1.5805 ? 12 : 0); }
double stiffnessAt(double t) {
    if (t > 2.0) return std::numeric_limits<double>::quiet_NaN(); // not recorded then
    if (std::abs(t - 1.558) < 1e-6) return -3;
    if (std::abs(t - 1.565) < 1e-6) return -1;
    return 5;
}

std::map<std::string, std::vector<double>> series() {
    std::map<std::string, std::vector<double>> s;
    auto add = [&](double t, bool dense) {
        s["t"].push_back(t);
        s["dense"].push_back(dense ? 1 : 0);
        s["stress"].push_back(stressAt(t));
        s["e_elastic"].push_back(elasticAt(t));
        s["work"].push_back(workAt(t));
        s["contacts"].push_back(contactsAt(t));
        s["stiffness"].push_back(stiffnessAt(t));
        s["sliding"].push_back(50);
    };
    // In time order, as the recorder writes them.
    for (int k = 0; k <= 200; ++k) {
        add(regularT(k), false);
        if (k >= 50 && k < 70)
            for (int j = 1; j < 10; ++j) add(denseT(k, j), true);
    }
    return s;
}

// A 16 x 16 grid of disks; the contacts (k, k + 1) for k < 100, less and plus those planted.
SnapshotData snapshotAt(double t, std::int64_t step, const std::vector<std::int64_t>& ij, bool burst) {
    SnapshotData d;
    d.t = t;
    d.step = step;
    d.phase = 2;
    d.dense = step % 1000 != 0;
    Random rng(9);
    for (int k = 0; k < kDisks; ++k) {
        const double x = (k % 16 + 0.5) * kSide, y = (k / 16 + 0.5) * kSide;
        d.x.push_back(x), d.x.push_back(y);
        double vx = 0, vy = -0.5 * y; // the box's affine motion
        const double dist = std::hypot(x - kBurstX, y - kBurstY);
        if (burst && dist < 3 * 2 * kRadius) {
            const double a = rng.uniform(0, 2 * kPi), s = 0.05 * std::exp(-dist * dist / (2 * kSide * kSide));
            vx += s * std::cos(a), vy += s * std::sin(a);
        }
        d.v.push_back(vx), d.v.push_back(vy);
        d.theta.push_back(0), d.omega.push_back(0), d.r.push_back(kRadius);
    }
    d.walls = {0, 1, 0, 1};
    d.contact_ij = ij;
    const std::size_t m = ij.size() / 2;
    d.contact_status.assign(m, 0);
    d.contact_fn.assign(m, 1e-3);
    d.contact_ft.assign(m, 0);
    d.contact_point.assign(2 * m, 0.5);
    d.contact_normal.assign(2 * m, 0);
    for (std::size_t k = 0; k < m; ++k) d.contact_normal[2 * k] = 1;
    return d;
}

// Before: (k, k+1), k < 100. After: the ten (k, k+1) of even k < 20 lost, (k, k+16) for k < 6
// gained. Later: (0,1) and (2,3) back, (0,16) gone again: lost for good 8, gained for good 5.
std::vector<std::int64_t> contactsBefore() {
    std::vector<std::int64_t> ij;
    for (int k = 0; k < 100; ++k) ij.push_back(k), ij.push_back(k + 1);
    return ij;
}
std::vector<std::int64_t> contactsAfter() {
    std::vector<std::int64_t> ij;
    for (int k = 0; k < 100; ++k)
        if (!(k < 20 && k % 2 == 0)) ij.push_back(k), ij.push_back(k + 1);
    for (int k = 0; k < 6; ++k) ij.push_back(k + 16), ij.push_back(k); // either order
    return ij;
}
std::vector<std::int64_t> contactsLater() {
    std::vector<std::int64_t> ij;
    for (int k = 0; k < 100; ++k)
        if (!(k < 20 && k % 2 == 0) || k < 4) ij.push_back(k), ij.push_back(k + 1);
    for (int k = 1; k < 6; ++k) ij.push_back(k), ij.push_back(k + 16);
    return ij;
}

void writeRun(const std::string& path) {
    h5::silenceErrors();
    const SceneParams scene = loadScene(test::sourceDir() + "/scenes/biaxial_tiny.toml");
    ASSERT_EQ(scene.packing.n, kDisks);
    ASSERT_EQ(scene.output.sample_interval, 0.01);
    ASSERT_EQ(scene.output.dense_window, 0.5);
    h5::Handle f = h5::createFile(path);
    const std::string text = sceneToToml(scene);
    h5::writeString(f, layout::kScene, text);
    h5::setAttr(f, layout::kSceneChecksum, static_cast<std::int64_t>(fnv1a(text)));
    h5::setAttr(f, layout::kWallSeconds, 1.0);
    h5::setAttr(f, layout::kStepsRun, std::int64_t(3000));
    h5::setAttr(f, layout::kLastStop, std::string("done"));
    h5::Handle g = h5::openOrCreateGroup(f, layout::kSeries);
    for (const auto& [name, v] : series()) h5::writeDoubles(g, name, v);
    h5::Handle snaps = h5::openOrCreateGroup(f, layout::kSnapshots);
    const auto before = contactsBefore();
    writeSnapshotData(snaps, snapshotAt(regularT(0), 1000, before, false));
    writeSnapshotData(snaps, snapshotAt(regularT(54), 1540, before, false));          // before
    writeSnapshotData(snaps, snapshotAt(regularT(56), 1561, before, true));           // peak
    writeSnapshotData(snaps, snapshotAt(regularT(60), 1601, contactsAfter(), false)); // after
    writeSnapshotData(snaps, snapshotAt(regularT(100), 2000, contactsLater(), false)); // later
    writeSnapshotData(snaps, snapshotAt(regularT(190), 2900, before, false));         // after failure
    h5::Handle ev = h5::openOrCreateGroup(f, layout::kEvents);
    h5::Handle fail = h5::openOrCreateGroup(ev, layout::event::kFailure);
    h5::setAttr(fail, layout::event::kT, kTFailure);
    h5::flush(f);
}

Precursor event(double t_start, double t_min, double t_end, double t_peak) {
    Precursor p;
    p.t_start = t_start, p.t_min = t_min, p.t_end = t_end, p.t_ekin_peak = t_peak;
    p.sliding_before = 50, p.sliding_min = 35, p.sliding_max_before = 50;
    p.complete = true;
    return p;
}

double value(const EventMeasures& m, const std::string& column) {
    const auto& names = eventMeasureNames();
    const auto at = std::find(names.begin(), names.end(), column);
    EXPECT_NE(at, names.end()) << column;
    return at == names.end() ? 0 : eventMeasureValues(m)[static_cast<std::size_t>(at - names.begin())];
}

std::string why(const EventMeasures& m, const char* column) {
    const auto it = m.why_nan.find(column);
    return it == m.why_nan.end() ? "" : it->second;
}

TEST(EventCatalogue, ColumnsAreLayoutsInItsOrder) {
    const std::vector<std::string> want = {
        mc::kTSnapshot,     mc::kTRiseFrom,     mc::kXEpicentre,     mc::kYEpicentre,       mc::kRadius,        mc::kHotFraction,
        mc::kHotShare,      mc::kHotFractionNa,  mc::kHotShareNa,       mc::kHotFractionRise, mc::kHotShareRise,
        mc::kDrop,          mc::kDropPerDisk,
        mc::kEnergyReleased, mc::kStressDrop,    mc::kDuration,         mc::kContactsLost,  mc::kContactsGained,
        mc::kLostPermanently, mc::kGainedPermanently, mc::kContactsChange, mc::kKMin, mc::kTStiffnessMin, mc::kLeadTime};
    EXPECT_EQ(eventMeasureNames(), want);
    EventMeasures m;
    m.radius = 3;
    m.lead_time = 7;
    const auto v = eventMeasureValues(m);
    ASSERT_EQ(v.size(), want.size());
    EXPECT_EQ(v[4], 3);
    EXPECT_EQ(v.back(), 7);
    EXPECT_TRUE(std::isnan(v[0]));
}

TEST(EventCatalogue, MeasuresAnEventWhereTheFileHasItsSnapshotsAndSaysWhyNotElsewhere) {
    const std::string dir = test::scratchDir("event_catalogue");
    const std::string file = dir + "/synthetic.h5";
    writeRun(file);
    const RunFileReader f(file);
    const double ts = regularT(55), te = regularT(60);
    const std::vector<Precursor> events = {event(ts, regularT(57), te, denseT(56, 2)),
                                           event(regularT(150), regularT(152), regularT(155), regularT(151))};
    const std::vector<EventMeasures> all = measureEvents(f, events);
    ASSERT_EQ(all.size(), 2u);

    // The event with its snapshots: every column finite, no reason given.
    const EventMeasures& a = all[0];
    for (std::size_t k = 0; k < eventMeasureNames().size(); ++k)
        EXPECT_TRUE(std::isfinite(eventMeasureValues(a)[k]))
            << eventMeasureNames()[k] << ": " << why(a, eventMeasureNames()[k].c_str());
    EXPECT_TRUE(a.why_nan.empty());
    // Where: at the snapshot of t = 1.56, nearest 1.562; the burst, not the moving top wall.
    EXPECT_EQ(a.t_snapshot, regularT(56));
    EXPECT_LT(std::hypot(a.x_epicentre - kBurstX, a.y_epicentre - kBurstY), 2 * kRadius)
        << a.x_epicentre << ", " << a.y_epicentre;
    EXPECT_GT(a.radius, 0);
    EXPECT_LT(a.radius, 3 * 2 * kRadius);
    EXPECT_GT(a.hot_fraction, 0.3); // the affine motion: the top 42 %
    EXPECT_LT(a.hot_fraction_na, 0.1);
    EXPECT_GT(a.hot_share_na, 0.8);
    // How big.
    EXPECT_EQ(a.drop, 15);
    EXPECT_DOUBLE_EQ(a.drop_per_disk, 15.0 / kDisks);
    EXPECT_EQ(a.duration, te - ts);
    // The trend through [ts - 0.2, ts] is the undisturbed line; the dip below it is 0.03.
    EXPECT_NEAR(a.stress_drop, 0.03, 1e-9);
    // (e(1.55) - e(1.60)) + (w(1.60) - w(1.55)) = (0.00105 - 0.0011 + 0.002) + 0.00025.
    EXPECT_NEAR(a.energy_released, 0.0022, 1e-12);
    // What it changed.
    EXPECT_EQ(a.t_before, regularT(54));
    EXPECT_EQ(a.t_after, te);
    EXPECT_EQ(a.t_later, regularT(100));
    EXPECT_EQ(a.contacts_lost, 10);
    EXPECT_EQ(a.contacts_gained, 6);
    EXPECT_EQ(a.lost_permanently, 8);
    EXPECT_EQ(a.gained_permanently, 5);
    EXPECT_EQ(a.contacts_change, 12); // M(1.57) - M(1.55)
    // Stability: k's minimum at 1.558, 0.004 before the E_kin peak.
    EXPECT_EQ(a.t_stiffness_min, denseT(55, 8));
    EXPECT_EQ(a.k_min, stiffnessAt(denseT(55, 8)));
    EXPECT_NEAR(a.lead_time, 0.004, 1e-12);

    // The event without snapshots near it: the one at t = 2.9 is after the failure (2.8),
    // so there is no peak snapshot and no 'after' one; the rows have no stiffness then.
    const EventMeasures& b = all[1];
    for (const char* c : {mc::kTSnapshot, mc::kXEpicentre, mc::kYEpicentre, mc::kRadius, mc::kHotFraction,
                          mc::kHotShare, mc::kHotFractionNa, mc::kHotShareNa}) {
        EXPECT_TRUE(std::isnan(value(b, c))) << c;
        EXPECT_EQ(why(b, c), "no snapshot in [t_start, t_end + dense_window] before failure") << c;
    }
    EXPECT_TRUE(std::isnan(b.x_epicentre));
    EXPECT_EQ(b.t_before, regularT(100));
    EXPECT_TRUE(std::isnan(b.t_after));
    for (const char* c : {mc::kContactsLost, mc::kContactsGained, mc::kLostPermanently, mc::kGainedPermanently})
        EXPECT_EQ(why(b, c), "no snapshot at or after t_end before failure") << c;
    EXPECT_TRUE(std::isnan(b.contacts_lost) && std::isnan(b.gained_permanently));
    EXPECT_TRUE(std::isnan(b.t_stiffness_min) && std::isnan(b.lead_time));
    EXPECT_EQ(why(b, mc::kTStiffnessMin), "no stiffness in the rows of [t_start, t_end]");
    EXPECT_EQ(why(b, mc::kLeadTime), "no stiffness in the rows of [t_start, t_end]");
    // What the rows give is there.
    EXPECT_EQ(b.drop, 15);
    EXPECT_NEAR(b.energy_released, 0.001 * (2.50 - 2.55) + 0.005 * 0.05, 1e-12);
    EXPECT_EQ(b.contacts_change, 0);
    EXPECT_NEAR(b.stress_drop, 0, 1e-12); // a stress on its straight line: no shortfall
}

// A recorded biaxial_tiny run (the trigger's dense snapshots): every column is finite or says
// why not, and the values keep their ranges.
TEST(EventCatalogue, ARecordedRunsEventsAreMeasuredOrSayWhyNot) {
    const std::string file = test::sharedRun(test::sourceDir() + "/scenes/biaxial_tiny.toml");
    const RunFileReader f(file);
    const auto events = f.precursors();
    ASSERT_TRUE(events.has_value());
    ASSERT_FALSE(events->empty()) << "biaxial_tiny records precursors";
    const std::vector<EventMeasures> all = measureEvents(f, *events);
    ASSERT_EQ(all.size(), events->size());
    int located = 0;
    for (std::size_t k = 0; k < all.size(); ++k) {
        const EventMeasures& m = all[k];
        const auto values = eventMeasureValues(m);
        for (std::size_t c = 0; c < values.size(); ++c) {
            const std::string& name = eventMeasureNames()[c];
            if (std::isnan(values[c])) EXPECT_FALSE(why(m, name.c_str()).empty()) << "event " << k << " " << name;
            else EXPECT_TRUE(why(m, name.c_str()).empty()) << "event " << k << " " << name;
        }
        if (std::isfinite(m.x_epicentre)) {
            ++located;
            // The caught peak state (from the start of the onset cell on) or a snapshot.
            EXPECT_GE(m.t_snapshot, (*events)[k].t_start - 0.5 * PrecursorParams{}.cell);
            EXPECT_GT(m.radius, 0);
            for (double h : {m.hot_fraction, m.hot_share, m.hot_fraction_na, m.hot_share_na}) {
                EXPECT_GE(h, 0);
                EXPECT_LE(h, 1);
            }
        }
        if (std::isfinite(m.lost_permanently)) {
            EXPECT_LE(m.lost_permanently, m.contacts_lost);
            EXPECT_LE(m.gained_permanently, m.contacts_gained);
            EXPECT_LE(m.t_before, (*events)[k].t_start);
            EXPECT_GE(m.t_after, (*events)[k].t_end);
            EXPECT_GT(m.t_later, m.t_after);
        }
        EXPECT_EQ(m.drop, (*events)[k].sliding_before - (*events)[k].sliding_min);
        EXPECT_TRUE(std::isfinite(m.energy_released)) << why(m, mc::kEnergyReleased);
        EXPECT_TRUE(std::isfinite(m.stress_drop)) << why(m, mc::kStressDrop);
        EXPECT_TRUE(std::isfinite(m.contacts_change)) << why(m, mc::kContactsChange);
    }
    EXPECT_GT(located, 0) << "the dense snapshots locate at least one event";
}

// The kinetic energy of a stored state's disks (translation and rotation, mass rho pi r^2).
double diskKineticEnergy(const SnapshotData& d, double density) {
    double e = 0;
    for (std::size_t k = 0; k < d.r.size(); ++k) {
        const double m = density * M_PI * d.r[k] * d.r[k];
        e += 0.5 * m * (d.v[2 * k] * d.v[2 * k] + d.v[2 * k + 1] * d.v[2 * k + 1]) + 0.25 * m * d.r[k] * d.r[k] * d.omega[k] * d.omega[k];
    }
    return e;
}

// A recorded biaxial_tiny run: every event has its caught onset and peak (engine/event_states.h),
// within the event's cells, each the state whose E_kin it records, and the catalogue's 'where'
// columns are measured on them.
TEST(EventCatalogue, EveryEventHasItsCaughtStatesAndTheCatalogueUsesThem) {
    const std::string file = test::sharedRun(test::sourceDir() + "/scenes/biaxial_tiny.toml");
    const RunFileReader f(file);
    const auto events = f.precursors();
    ASSERT_TRUE(events.has_value());
    ASSERT_FALSE(events->empty());
    const std::vector<CaughtStates> caught = f.eventStates();
    ASSERT_EQ(caught.size(), events->size());
    const double cell = PrecursorParams{}.cell, density = 1.0;
    const std::vector<EventMeasures> all = measureEvents(f, *events);
    for (std::size_t k = 0; k < caught.size(); ++k) {
        const Precursor& e = (*events)[k];
        const CaughtStates& c = caught[k];
        EXPECT_EQ(c.row, static_cast<std::int64_t>(k));
        EXPECT_EQ(c.t_start, e.t_start);
        EXPECT_EQ(c.t_end, e.t_end);
        ASSERT_TRUE(c.onset && c.peak) << "event " << k;
        // The onset: in the onset cell; the peak: from it to the cell of t_end.
        EXPECT_GE(c.onset->t, e.t_start - 0.5 * cell);
        EXPECT_LT(c.onset->t, e.t_start + 0.5 * cell);
        EXPECT_GE(c.peak->t, c.onset->t);
        EXPECT_LT(c.peak->t, e.t_end + 0.5 * cell);
        EXPECT_TRUE(c.onset->contact_fn.empty());
        EXPECT_EQ(c.peak->r.size(), static_cast<std::size_t>(kDisks));
        h5::Handle g = h5::openGroup(f.file(), fmt::format("{}/{:06d}/{}", layout::kEventStates, k, layout::event_states::kPeak));
        const double ekin = h5::getAttrDouble(g, layout::event_states::kEkin);
        EXPECT_NEAR(diskKineticEnergy(*c.peak, density), ekin, 1e-9 * ekin) << "event " << k;
        h5::Handle o = h5::openGroup(f.file(), fmt::format("{}/{:06d}/{}", layout::kEventStates, k, layout::event_states::kOnset));
        EXPECT_GE(ekin, h5::getAttrDouble(o, layout::event_states::kEkin)) << "the peak has at least the onset's E_kin";
        EXPECT_EQ(all[k].t_snapshot, c.peak->t);
        EXPECT_EQ(all[k].t_rise_from, c.onset->t);
    }
}

// Stopped in the middle of an event and resumed, the run catches the same states, to the bit.
TEST(EventCatalogue, AResumedRunCatchesTheSameStatesAsAStraightOne) {
    h5::silenceErrors();
    const std::string scene = test::sourceDir() + "/scenes/biaxial_tiny.toml";
    const std::string straight = test::sharedRun(scene);
    const auto events = RunFileReader(straight).precursors();
    ASSERT_TRUE(events && events->size() >= 2);
    const Precursor& e = (*events)[1];
    const double stop = 0.5 * (e.t_start + e.t_end); // after the onset, before the end
    const std::string dir = test::scratchDir("event_states_resume");
    const std::string two = dir + "/two.h5";
    const auto gs = test::grainscope();
    const auto a = test::runCommand(gs + " run " + scene + " -o " + two + " --force --quiet --until " + fmt::format("{:.17g}", stop));
    ASSERT_EQ(a.code, 0) << a.output;
    const auto b = test::runCommand(gs + " resume " + two + " --quiet");
    ASSERT_EQ(b.code, 0) << b.output;
    const std::vector<CaughtStates> want = RunFileReader(straight).eventStates(), got = RunFileReader(two).eventStates();
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t k = 0; k < want.size(); ++k) {
        ASSERT_TRUE(got[k].peak && want[k].peak && got[k].onset && want[k].onset);
        EXPECT_EQ(got[k].t_start, want[k].t_start);
        for (const auto& [g, w] : {std::pair{&*got[k].onset, &*want[k].onset}, std::pair{&*got[k].peak, &*want[k].peak}}) {
            EXPECT_EQ(g->step, w->step) << "event " << k;
            EXPECT_EQ(g->x, w->x) << "event " << k;
            EXPECT_EQ(g->v, w->v) << "event " << k;
            EXPECT_EQ(g->omega, w->omega) << "event " << k;
        }
    }
}

} // namespace
} // namespace gs
