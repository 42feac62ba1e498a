#include "event_states.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gs {

EventState captureState(const Simulation& sim, double ekin) {
    const State& st = sim.state();
    const Particles& p = st.particles;
    EventState s;
    s.t = st.time;
    s.ekin = ekin;
    s.f_x = st.walls.f_applied_x;
    s.f_y = st.walls.f_applied_y;
    s.step = st.step;
    s.phase = static_cast<std::int64_t>(st.protocol.phase);
    const Index n = p.size();
    s.x.resize(2 * static_cast<std::size_t>(n));
    s.v.resize(2 * static_cast<std::size_t>(n));
    s.theta.resize(n);
    s.omega.resize(n);
    s.r.resize(n);
    for (Index k = 0; k < n; ++k) {
        const auto id = static_cast<std::size_t>(p.id[k]);
        s.x[2 * id] = p.x[k];
        s.x[2 * id + 1] = p.y[k];
        s.v[2 * id] = p.vx[k];
        s.v[2 * id + 1] = p.vy[k];
        s.theta[id] = p.theta[k];
        s.omega[id] = p.omega[k];
        s.r[id] = p.r[k];
    }
    const auto& w = st.walls;
    s.walls = {w.x_left, w.x_right, w.y_bottom, w.y_top};
    return s;
}

EventStates::EventStates(double cell) : width_(cell) {}

void EventStates::step(const Simulation& sim) {
    const State& st = sim.state();
    if (every_ == 0) every_ = std::max<std::int64_t>(1, std::llround(width_ / (kPerCell * sim.dt())));
    if (st.step % every_ != 0) return;
    offer(st.time, sim.kineticEnergy(), [&sim](double ekin) { return captureState(sim, ekin); });
}

void EventStates::offer(double t, double ekin, const std::function<EventState(double)>& capture) {
    const std::int64_t cell = cellIndex(t, width_);
    if (cell != open_.index) {
        closeOpen(ekin);
        open_.index = cell;
    }
    const bool first = open_.entry.empty();
    if (!first && !(ekin > open_.peak.ekin)) {
        open_.followed = open_.followed || ekin < open_.peak.ekin;
        return;
    }
    EventState s = capture(ekin);
    if (first) open_.entry = s;
    open_.peak = std::move(s);
    open_.followed = false;
}

void EventStates::closeOpen(double next_ekin) {
    if (open_.entry.empty()) return;
    open_.local = open_.followed || next_ekin < open_.peak.ekin;
    if (active_) consider(open_);
    ring_.push_back(std::move(open_));
    open_ = Cell{};
    while (ring_.size() > kRing) ring_.pop_front();
}

void EventStates::consider(const Cell& c) {
    if (c.index < start_cell_ || c.peak.empty()) return;
    if (best_.empty() || c.peak.ekin > best_.ekin) best_ = c.peak;
    if (c.local && (candidates_.empty() || c.peak.ekin > candidates_.back().ekin)) {
        candidates_.push_back(c.peak);
        if (candidates_.size() > kCandidates) candidates_.erase(candidates_.begin());
    }
}

void EventStates::started(const Precursor& so_far) {
    active_ = true;
    start_cell_ = cellIndex(so_far.t_start, width_);
    onset_ = EventState{};
    best_ = EventState{};
    candidates_.clear();
    // The onset: the entry of the onset cell, or of the oldest cell kept after it.
    for (const Cell& c : ring_)
        if (c.index >= start_cell_ && onset_.empty()) onset_ = c.entry;
    if (onset_.empty() && open_.index >= start_cell_) onset_ = open_.entry;
    for (const Cell& c : ring_) consider(c);
    // The open cell is considered when it closes, or at the end (ended()).
}

void EventStates::ended(const Precursor& record, EventState& onset, EventState& peak) {
    onset = EventState{};
    peak = EventState{};
    if (!active_) return;
    // The open cell belongs to the event if it is not past the cell of t_end (this step may be
    // the first of the next cell without being a capture step); its peak is a local maximum
    // if a capture after it had less E_kin.
    if (open_.index <= cellIndex(record.t_end, width_)) {
        Cell c;
        c.index = open_.index;
        c.peak = open_.peak;
        c.local = open_.followed;
        consider(c);
    }
    if (!best_.empty()) {
        const double base = onset_.empty() ? 0.0 : onset_.ekin;
        const double half = base + 0.5 * (best_.ekin - base);
        for (EventState& c : candidates_)
            if (c.ekin >= half) {
                peak = std::move(c);
                break;
            }
        if (peak.empty()) peak = std::move(best_);
    }
    onset = std::move(onset_);
    active_ = false;
    onset_ = EventState{};
    best_ = EventState{};
    candidates_.clear();
}

void EventStates::clear() {
    open_ = Cell{};
    ring_.clear();
    active_ = false;
    onset_ = EventState{};
    best_ = EventState{};
    candidates_.clear();
}

// ---- save / restore: doubles, a state as [present, t, ekin, f_x, f_y, step, phase, n,
// x (2n), v (2n), theta, omega, r (n each), walls (4)] --------------------------------------
namespace {
constexpr double kVersion = 1;

void put(std::vector<double>& out, const EventState& s) {
    out.push_back(s.empty() ? 0 : 1);
    if (s.empty()) return;
    const std::size_t n = s.r.size();
    out.insert(out.end(), {s.t, s.ekin, s.f_x, s.f_y, static_cast<double>(s.step), static_cast<double>(s.phase),
                           static_cast<double>(n)});
    for (const auto* a : {&s.x, &s.v, &s.theta, &s.omega, &s.r, &s.walls}) out.insert(out.end(), a->begin(), a->end());
}

struct Reader {
    const std::vector<double>& s;
    std::size_t at = 0;
    double next() {
        if (at >= s.size()) throw std::invalid_argument("event states: the saved state is too short");
        return s[at++];
    }
    void take(std::vector<double>& a, std::size_t count) {
        if (s.size() - at < count) throw std::invalid_argument("event states: the saved state is too short");
        a.assign(s.begin() + static_cast<std::ptrdiff_t>(at), s.begin() + static_cast<std::ptrdiff_t>(at + count));
        at += count;
    }
    EventState state() {
        EventState e;
        if (next() == 0) return e;
        e.t = next(), e.ekin = next(), e.f_x = next(), e.f_y = next();
        e.step = static_cast<std::int64_t>(next()), e.phase = static_cast<std::int64_t>(next());
        const double n = next();
        if (!(n >= 0 && n < 1e9) || n != std::floor(n)) throw std::invalid_argument("event states: a bad disk count");
        const auto k = static_cast<std::size_t>(n);
        take(e.x, 2 * k), take(e.v, 2 * k), take(e.theta, k), take(e.omega, k), take(e.r, k), take(e.walls, 4);
        if (e.step < 0) throw std::invalid_argument("event states: a bad step");
        return e;
    }
};
} // namespace

std::vector<double> EventStates::save() const {
    std::vector<double> out{kVersion, static_cast<double>(every_), active_ ? 1.0 : 0.0, static_cast<double>(start_cell_),
                            static_cast<double>(ring_.size())};
    auto cell = [&out](const Cell& c) {
        out.insert(out.end(), {static_cast<double>(c.index), c.followed ? 1.0 : 0.0, c.local ? 1.0 : 0.0});
        put(out, c.entry);
        put(out, c.peak);
    };
    for (const Cell& c : ring_) cell(c);
    cell(open_);
    put(out, onset_);
    put(out, best_);
    out.push_back(static_cast<double>(candidates_.size()));
    for (const EventState& c : candidates_) put(out, c);
    return out;
}

void EventStates::restore(const std::vector<double>& s) {
    Reader r{s};
    if (r.next() != kVersion) throw std::invalid_argument("event states: an unknown version");
    EventStates e(width_);
    e.every_ = static_cast<std::int64_t>(r.next());
    e.active_ = r.next() != 0;
    e.start_cell_ = static_cast<std::int64_t>(r.next());
    const double cells = r.next();
    if (!(cells >= 0 && cells <= static_cast<double>(kRing)) || cells != std::floor(cells))
        throw std::invalid_argument("event states: a bad number of cells");
    auto cell = [&r]() {
        Cell c;
        c.index = static_cast<std::int64_t>(r.next());
        c.followed = r.next() != 0;
        c.local = r.next() != 0;
        c.entry = r.state();
        c.peak = r.state();
        return c;
    };
    for (int k = 0; k < static_cast<int>(cells); ++k) e.ring_.push_back(cell());
    e.open_ = cell();
    e.onset_ = r.state();
    e.best_ = r.state();
    const double candidates = r.next();
    if (!(candidates >= 0 && candidates <= static_cast<double>(kCandidates)) || candidates != std::floor(candidates))
        throw std::invalid_argument("event states: a bad number of candidates");
    for (int k = 0; k < static_cast<int>(candidates); ++k) e.candidates_.push_back(r.state());
    if (r.at != s.size()) throw std::invalid_argument("event states: the saved state is too long");
    *this = std::move(e);
}

} // namespace gs
