// The states of an event (engine/event_states.h): which captures become the onset and the
// peak, on synthetic E_kin series offered at a fixed cadence, and a save/restore in the middle.
#include "engine/event_states.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

namespace gs {
namespace {

constexpr double kCell = 0.01;
constexpr int kPerCell = 50; // captures a cell
constexpr double kStep = kCell / kPerCell;

// A state that says where it came from: t, E_kin, and one disk whose x is the capture's index.
EventState stateAt(double t, double ekin, int index) {
    EventState s;
    s.t = t;
    s.ekin = ekin;
    s.step = index;
    s.x = {static_cast<double>(index), 0};
    s.v = {0, 0};
    s.theta = {0};
    s.omega = {0};
    s.r = {1};
    s.walls = {0, 1, 0, 1};
    return s;
}

// Offers captures k = from .. to-1 at t = (k + 0.5) kStep with E_kin ekin(k).
void offer(EventStates& e, int from, int to, const std::function<double(int)>& ekin) {
    for (int k = from; k < to; ++k) {
        const double t = (k + 0.5) * kStep;
        e.offer(t, ekin(k), [t, k](double en) { return stateAt(t, en, k); });
    }
}

// The record of an event over cells [c0, c1] (t_start, t_end: their centres).
Precursor eventOver(int c0, int c1) {
    Precursor p;
    p.t_start = (c0 + 0.5) * kCell;
    p.t_end = (c1 + 0.5) * kCell;
    return p;
}

// A quiet level of 1, an event whose onset cell is 20: a sharp spike in cell 22 (to 2.2 at
// capture 22*50 + 10, back to 1.5) and then the wave, a slow rise to 3 at the end of cell 26.
double spikeThenWave(int k) {
    const int spike = 22 * kPerCell + 10;
    double e = 1.0;
    if (k >= spike - 5 && k <= spike) e = 1.0 + 1.2 * (k - spike + 5) / 5.0;
    else if (k > spike && k < spike + 20) e = 2.2 - 0.7 * (k - spike) / 20.0;
    else if (k >= spike + 20) e = 1.5 + 1.5 * std::min(1.0, (k - spike - 20) / (26.0 * kPerCell + 49 - spike - 20));
    return e;
}

TEST(EventStates, PeakIsTheBurstNotTheLaterWave) {
    EventStates e(kCell);
    offer(e, 0, 23 * kPerCell, spikeThenWave); // the detector confirms in cell 23
    e.started(eventOver(20, 26));
    offer(e, 23 * kPerCell, 27 * kPerCell + 1, spikeThenWave); // the first capture of cell 27 closes 26
    EventState onset, peak;
    e.ended(eventOver(20, 26), onset, peak);
    ASSERT_FALSE(onset.empty());
    ASSERT_FALSE(peak.empty());
    EXPECT_EQ(onset.step, 20 * kPerCell);      // the entry of the onset cell
    EXPECT_EQ(peak.step, 22 * kPerCell + 10);  // the spike: a local maximum above half the rise
    EXPECT_DOUBLE_EQ(peak.ekin, 2.2);
}

TEST(EventStates, PeakIsTheLargestWhenTheRiseIsMonotone) {
    EventStates e(kCell);
    auto rise = [](int k) { return k < 20 * kPerCell ? 1.0 : 1.0 + (k - 20 * kPerCell) * 0.01; };
    offer(e, 0, 22 * kPerCell, rise);
    e.started(eventOver(20, 24));
    offer(e, 22 * kPerCell, 25 * kPerCell + 1, rise);
    EventState onset, peak;
    e.ended(eventOver(20, 24), onset, peak);
    EXPECT_EQ(onset.step, 20 * kPerCell);
    EXPECT_EQ(peak.step, 25 * kPerCell - 1); // the last capture of cell 24 (not 25's)
}

TEST(EventStates, AWiggleBelowHalfTheRiseIsNotThePeak) {
    EventStates e(kCell);
    // A small local maximum (1.2) in cell 21, then a spike to 3 in cell 23.
    auto series = [](int k) {
        const int w = 21 * kPerCell + 5, s = 23 * kPerCell + 5;
        if (k == w) return 1.2;
        if (k >= s && k < s + 10) return 3.0 - 0.1 * (k - s);
        return 1.0;
    };
    offer(e, 0, 22 * kPerCell, series);
    e.started(eventOver(20, 24));
    offer(e, 22 * kPerCell, 25 * kPerCell + 1, series);
    EventState onset, peak;
    e.ended(eventOver(20, 24), onset, peak);
    EXPECT_EQ(peak.step, 23 * kPerCell + 5);
}

TEST(EventStates, OnsetBeyondTheRingIsTheOldestCellKept) {
    EventStates e(kCell);
    offer(e, 0, 40 * kPerCell, [](int) { return 1.0; });
    e.started(eventOver(5, 39)); // onset 35 cells back: only the last kRing closed cells are kept
    offer(e, 40 * kPerCell, 40 * kPerCell + 1, [](int) { return 1.0; });
    EventState onset, peak;
    e.ended(eventOver(5, 39), onset, peak);
    EXPECT_EQ(onset.step, static_cast<int>(39 - EventStates::kRing) * kPerCell); // cell 39 is still open
}

TEST(EventStates, NoStatesWithoutAConfirmedEvent) {
    EventStates e(kCell);
    offer(e, 0, 10 * kPerCell, [](int) { return 1.0; });
    EventState onset, peak;
    e.ended(eventOver(2, 8), onset, peak);
    EXPECT_TRUE(onset.empty());
    EXPECT_TRUE(peak.empty());
}

TEST(EventStates, SaveRestoreInTheMiddleContinuesExactly) {
    auto run = [](bool interrupt) {
        EventStates e(kCell);
        offer(e, 0, 23 * kPerCell, spikeThenWave);
        e.started(eventOver(20, 26));
        offer(e, 23 * kPerCell, 24 * kPerCell + 7, spikeThenWave);
        if (interrupt) {
            const std::vector<double> saved = e.save();
            EventStates fresh(kCell);
            fresh.restore(saved);
            EXPECT_EQ(fresh.save(), saved);
            e = std::move(fresh);
        }
        offer(e, 24 * kPerCell + 7, 27 * kPerCell + 1, spikeThenWave);
        EventState onset, peak;
        e.ended(eventOver(20, 26), onset, peak);
        return std::pair{onset.step, peak.step};
    };
    EXPECT_EQ(run(false), run(true));
    EXPECT_EQ(run(true).second, 22 * kPerCell + 10);
}

TEST(EventStates, RestoreRefusesDamagedState) {
    EventStates e(kCell);
    offer(e, 0, 3 * kPerCell, [](int) { return 1.0; });
    std::vector<double> saved = e.save();
    EventStates other(kCell);
    std::vector<double> shorter(saved.begin(), saved.end() - 3);
    EXPECT_THROW(other.restore(shorter), std::invalid_argument);
    std::vector<double> longer = saved;
    longer.push_back(0);
    EXPECT_THROW(other.restore(longer), std::invalid_argument);
    std::vector<double> version = saved;
    version[0] = 99;
    EXPECT_THROW(other.restore(version), std::invalid_argument);
}

} // namespace
} // namespace gs
