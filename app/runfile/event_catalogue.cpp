#include "event_catalogue.h"

#include "layout.h"
#include "scene/scene_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <iterator>
#include <numeric>
#include <optional>

namespace gs {

namespace {

namespace mc = layout::event::measure;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// The columns, in layout.h's order.
struct MeasureColumn {
    const char* name;
    double EventMeasures::*field;
};
const MeasureColumn kColumns[] = {
    {mc::kTSnapshot, &EventMeasures::t_snapshot},
    {mc::kTRiseFrom, &EventMeasures::t_rise_from},
    {mc::kXEpicentre, &EventMeasures::x_epicentre},
    {mc::kYEpicentre, &EventMeasures::y_epicentre},
    {mc::kRadius, &EventMeasures::radius},
    {mc::kHotFraction, &EventMeasures::hot_fraction},
    {mc::kHotShare, &EventMeasures::hot_share},
    {mc::kHotFractionNa, &EventMeasures::hot_fraction_na},
    {mc::kHotShareNa, &EventMeasures::hot_share_na},
    {mc::kHotFractionRise, &EventMeasures::hot_fraction_rise},
    {mc::kHotShareRise, &EventMeasures::hot_share_rise},
    {mc::kDrop, &EventMeasures::drop},
    {mc::kDropPerDisk, &EventMeasures::drop_per_disk},
    {mc::kEnergyReleased, &EventMeasures::energy_released},
    {mc::kStressDrop, &EventMeasures::stress_drop},
    {mc::kDuration, &EventMeasures::duration},
    {mc::kContactsLost, &EventMeasures::contacts_lost},
    {mc::kContactsGained, &EventMeasures::contacts_gained},
    {mc::kLostPermanently, &EventMeasures::lost_permanently},
    {mc::kGainedPermanently, &EventMeasures::gained_permanently},
    {mc::kContactsChange, &EventMeasures::contacts_change},
    {mc::kKMin, &EventMeasures::k_min},
    {mc::kTStiffnessMin, &EventMeasures::t_stiffness_min},
    {mc::kLeadTime, &EventMeasures::lead_time},
};

// What the catalogue reads from /scene.
struct SceneFacts {
    double dense_window = 0, sample_interval = 0, density = 1, disks = 0;
};

SceneFacts sceneFacts(const RunFileReader& file) {
    const SceneParams s = parseStoredScene(file.sceneText(), file.path() + ":/scene");
    SceneFacts f;
    f.dense_window = s.output.dense_window;
    f.sample_interval = s.output.sample_interval;
    const bool biaxial = s.type == SceneType::Biaxial;
    f.density = diskDensity(s);
    f.disks = biaxial ? s.packing.n : static_cast<double>(s.particles.r.size());
    return f;
}

// The rows of /series in time order, with the columns the catalogue reads (empty when absent).
struct Rows {
    std::string missing_t; // why there are no rows ("" when there are)
    std::vector<double> t;
    std::map<std::string, std::vector<double>> col;

    // The reason a column cannot be read ("" when it can).
    std::string absent(const char* name) const {
        if (!missing_t.empty()) return missing_t;
        return col.at(name).empty() ? fmt::format("/series has no column {}", name) : "";
    }
    // The index of the row nearest t within `reach` (the earlier on ties), or nullopt.
    std::optional<std::size_t> nearest(double when, double reach) const {
        if (t.empty() || !std::isfinite(when)) return std::nullopt;
        const auto it = std::lower_bound(t.begin(), t.end(), when);
        std::optional<std::size_t> best;
        double gap = reach;
        auto consider = [&](std::size_t k) {
            const double g = std::abs(t[k] - when);
            if (g < gap || (g == gap && !best)) best = k, gap = g;
        };
        const std::size_t at = static_cast<std::size_t>(it - t.begin());
        if (at > 0) consider(at - 1);
        if (at < t.size()) consider(at);
        return best;
    }
    // The rows with t in [a, b].
    std::pair<std::size_t, std::size_t> within(double a, double b) const {
        const auto lo = std::lower_bound(t.begin(), t.end(), a);
        const auto hi = std::upper_bound(t.begin(), t.end(), b);
        return {static_cast<std::size_t>(lo - t.begin()), static_cast<std::size_t>(std::max(lo, hi) - t.begin())};
    }
};

Rows readRows(const RunFileReader& file) {
    namespace s = layout::series;
    const char* wanted[] = {"stress", "e_elastic", "work", "contacts", s::kStiffness};
    Rows r;
    for (const char* w : wanted) r.col[w];
    if (!file.hasColumn(s::kT)) {
        r.missing_t = fmt::format("/series has no column {}", s::kT);
        return r;
    }
    const Table table = file.seriesTable();
    const std::vector<double>& t = *table.find(s::kT);
    std::vector<std::size_t> order(t.size());
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return t[a] < t[b]; });
    for (std::size_t k : order) r.t.push_back(t[k]);
    for (auto& [name, c] : r.col)
        if (const auto* src = table.find(name))
            for (std::size_t k : order) c.push_back((*src)[k]);
    if (r.t.empty()) r.missing_t = "/series has no rows";
    return r;
}

// The snapshots an event may use, in time order, and the data of those the current event
// uses (read once; consecutive events often share one, and no more are held: a snapshot of
// N = 16384 disks is some megabytes).
class Snapshots {
public:
    Snapshots(const RunFileReader& file, double t_failure) : file_(file) {
        for (const SnapshotInfo& s : file.snapshots())
            if (!(s.t > t_failure) && !s.stop) list_.push_back(s); // NaN t_failure: all; never a stop's
        std::stable_sort(list_.begin(), list_.end(),
                         [](const SnapshotInfo& a, const SnapshotInfo& b) { return a.t < b.t; });
    }
    const std::vector<SnapshotInfo>& list() const { return list_; }
    const SnapshotData& data(const SnapshotInfo& s) {
        auto it = cache_.find(s.step);
        if (it == cache_.end()) it = cache_.emplace(s.step, file_.snapshot(s)).first;
        return it->second;
    }
    // Forgets the data of every snapshot but these (nullptr: none).
    void keepOnly(std::initializer_list<const SnapshotInfo*> keep) {
        for (auto it = cache_.begin(); it != cache_.end();) {
            bool kept = false;
            for (const SnapshotInfo* k : keep) kept = kept || (k && k->step == it->first);
            it = kept ? std::next(it) : cache_.erase(it);
        }
    }

private:
    const RunFileReader& file_;
    std::vector<SnapshotInfo> list_;
    std::map<std::int64_t, SnapshotData> cache_;
};

// An event's snapshots (event_catalogue.h), nullptr where there is none.
struct Chosen {
    const SnapshotInfo *peak = nullptr, *before = nullptr, *after = nullptr, *later = nullptr;
};

Chosen choose(const std::vector<SnapshotInfo>& list, const Precursor& e, double dense_window) {
    Chosen c;
    const double until = e.t_end + dense_window;
    for (const SnapshotInfo& s : list) {
        if (std::isfinite(e.t_ekin_peak) && s.t >= e.t_start && s.t <= until &&
            (!c.peak || std::abs(s.t - e.t_ekin_peak) < std::abs(c.peak->t - e.t_ekin_peak)))
            c.peak = &s; // the earlier on ties: the list is in time order
        if (s.t <= e.t_start) c.before = &s;        // the latest
        if (s.t >= e.t_end && !c.after) c.after = &s; // the earliest
    }
    if (c.after)
        for (const SnapshotInfo& s : list)
            if (s.t > c.after->t && s.t <= until) c.later = &s; // the latest
    return c;
}

void setNaN(EventMeasures& m, const char* column, const std::string& why) {
    for (const auto& c : kColumns)
        if (std::string(c.name) == column) m.*(c.field) = kNaN;
    m.why_nan[column] = why;
}

void setWhereNaN(EventMeasures& m, const std::string& why) {
    for (const char* c : {mc::kTSnapshot, mc::kTRiseFrom, mc::kXEpicentre, mc::kYEpicentre, mc::kRadius, mc::kHotFraction,
                          mc::kHotShare, mc::kHotFractionNa, mc::kHotShareNa, mc::kHotFractionRise, mc::kHotShareRise})
        setNaN(m, c, why);
}

// The 'where' columns, at `d` (the caught peak state, or the snapshot nearest the peak), the
// rise over `b` (the caught onset state, or the snapshot before; nullptr: none).
void measureWhere(EventMeasures& m, const SceneFacts& scene, const SnapshotData& d, const SnapshotData* b,
                  const EventCatalogueParams& params) {
    const char* cols[] = {mc::kTSnapshot,   mc::kXEpicentre,      mc::kYEpicentre, mc::kRadius,
                          mc::kHotFraction,  mc::kHotShare,        mc::kHotFractionNa, mc::kHotShareNa,
                          mc::kHotFractionRise, mc::kHotShareRise};
    m.t_snapshot = d.t;
    if (d.r.empty()) {
        for (const char* c : cols)
            if (std::string(c) != mc::kTSnapshot) setNaN(m, c, "the peak snapshot holds no disks");
        setNaN(m, mc::kTRiseFrom, "the peak snapshot holds no disks");
        return;
    }
    const SnapshotMeasures s =
        measureEventSnapshot(DiskMotion{d.x, d.v, d.r, d.omega, scene.density}, params.epicentre);
    m.hot_fraction = s.raw.fraction;
    m.hot_share = s.raw.share;
    m.hot_fraction_na = s.non_affine.fraction;
    m.hot_share_na = s.non_affine.share;
    m.x_epicentre = s.epicentre.x;
    m.y_epicentre = s.epicentre.y;
    m.radius = s.epicentre.radius;
    if (s.epicentre.hot == 0)
        for (const char* c : {mc::kXEpicentre, mc::kYEpicentre, mc::kRadius})
            setNaN(m, c, "no disk above the mean non-affine kinetic energy at the peak snapshot (all at rest)");
    // The event's own energy: each disk's non-affine kinetic energy at the peak less that at the
    // snapshot before the onset (no less than 0). The deforming packing's own agitation (about
    // the whole E_kin at a weak precursor of a large packing) cancels; the epicentre is found
    // on this rise when there is a 'before' snapshot of the same disks.
    const char* rise_cols[] = {mc::kTRiseFrom, mc::kHotFractionRise, mc::kHotShareRise};
    if (!b) {
        for (const char* c : rise_cols) setNaN(m, c, "no snapshot at or before t_start (the rise needs one)");
        return;
    }
    if (b->r.size() != d.r.size()) {
        for (const char* c : rise_cols) setNaN(m, c, "the snapshot before holds other disks");
        return;
    }
    m.t_rise_from = b->t;
    if (b->step == d.step) { // a caught peak that is the onset: E_kin fell through the event
        for (const char* c : {mc::kHotFractionRise, mc::kHotShareRise})
            setNaN(m, c, "the peak state is the onset state (E_kin did not rise during the event)");
        return;
    }
    const DiskMotion at_peak{d.x, d.v, d.r, d.omega, scene.density};
    const std::vector<double> e_peak = nonAffineEnergies(at_peak);
    const std::vector<double> e_before = nonAffineEnergies(DiskMotion{b->x, b->v, b->r, b->omega, scene.density});
    std::vector<double> rise(e_peak.size());
    for (std::size_t k = 0; k < rise.size(); ++k) rise[k] = std::max(0.0, e_peak[k] - e_before[k]);
    const HotShare h = hotShare(rise);
    m.hot_fraction_rise = h.fraction;
    m.hot_share_rise = h.share;
    // The epicentre on where the hot disks crowd, each counting once: the rise of a single
    // disk (a rattler set going) can exceed a whole region's, its count cannot.
    std::vector<double> crowd(rise.size());
    const double mean_rise = rise.empty() ? 0 : std::accumulate(rise.begin(), rise.end(), 0.0) / static_cast<double>(rise.size());
    for (std::size_t k = 0; k < rise.size(); ++k) crowd[k] = rise[k] > mean_rise ? 1.0 : 0.0;
    const Epicentre ep = findEpicentre(d.x, crowd, epicentreWindow(at_peak, params.epicentre));
    if (ep.hot > 0) {
        m.x_epicentre = ep.x;
        m.y_epicentre = ep.y;
        m.radius = ep.radius;
    }
}

// The contact columns.
void measureContacts(EventMeasures& m, const Chosen& chosen, Snapshots& snaps, bool failed) {
    const SnapshotInfo *before = chosen.before, *after = chosen.after, *later = chosen.later;
    if (before) m.t_before = before->t;
    if (after) m.t_after = after->t;
    const char* pair_cols[] = {mc::kContactsLost, mc::kContactsGained, mc::kLostPermanently, mc::kGainedPermanently};
    std::string why;
    if (!before) why = "no snapshot at or before t_start";
    else if (!after) why = failed ? "no snapshot at or after t_end before failure" : "no snapshot at or after t_end";
    if (!why.empty()) {
        for (const char* c : pair_cols) setNaN(m, c, why);
        return;
    }
    const SnapshotData& b = snaps.data(*before);
    const SnapshotData& a = snaps.data(*after);
    ContactChanges c;
    if (later) {
        m.t_later = later->t;
        c = contactChanges(b.contact_ij, a.contact_ij, snaps.data(*later).contact_ij);
    } else {
        c = contactChanges(b.contact_ij, a.contact_ij);
        const std::string w = failed ? "no snapshot after the 'after' one up to t_end + dense_window before failure"
                                     : "no snapshot after the 'after' one up to t_end + dense_window";
        setNaN(m, mc::kLostPermanently, w);
        setNaN(m, mc::kGainedPermanently, w);
    }
    m.contacts_lost = c.lost;
    m.contacts_gained = c.gained;
    if (later) {
        m.lost_permanently = c.lost_permanently;
        m.gained_permanently = c.gained_permanently;
    }
}

// The columns of the rows.
void measureRows(EventMeasures& m, const Precursor& e, const SceneFacts& scene, const Rows& rows) {
    const double si = scene.sample_interval;
    // A column's value at t, or the reason there is none.
    auto at = [&](const char* name, double when, const char* which, double& out) -> std::string {
        if (std::string a = rows.absent(name); !a.empty()) return a;
        if (!std::isfinite(when)) return fmt::format("{} is NaN", which);
        const auto k = rows.nearest(when, si);
        if (!k) return fmt::format("no row within one sample_interval of {}", which);
        out = rows.col.at(name)[*k];
        if (std::isnan(out)) return fmt::format("{} is NaN at the row nearest {}", name, which);
        return "";
    };

    // energy_released
    {
        double e0 = 0, e1 = 0, w0 = 0, w1 = 0;
        std::string why = at("e_elastic", e.t_start, "t_start", e0);
        if (why.empty()) why = at("e_elastic", e.t_end, "t_end", e1);
        if (why.empty()) why = at("work", e.t_start, "t_start", w0);
        if (why.empty()) why = at("work", e.t_end, "t_end", w1);
        if (why.empty()) m.energy_released = (e0 - e1) + (w1 - w0);
        else setNaN(m, mc::kEnergyReleased, why);
    }
    // contacts_change
    {
        double a = 0, b = 0;
        std::string why = at("contacts", e.t_start, "t_start", a);
        if (why.empty()) why = at("contacts", e.t_min, "t_min", b);
        if (why.empty()) m.contacts_change = b - a;
        else setNaN(m, mc::kContactsChange, why);
    }
    // stress_drop: the dip below the stress's own trend (under the force-controlled load
    // sigma1 - sigma2 keeps rising through an event; what the event takes is the shortfall):
    // a straight line fitted to the rows of [t_start - 20 sample_interval, t_start],
    // extrapolated over [t_start, t_end]; the largest trend - stress there.
    {
        std::string why = rows.absent("stress");
        double dip = -INFINITY;
        if (why.empty()) {
            const auto& s = rows.col.at("stress");
            const auto [a0, a1] = rows.within(e.t_start - 20 * si, e.t_start);
            double n = 0, st = 0, ss = 0, stt = 0, sts = 0;
            for (std::size_t k = a0; k < a1; ++k)
                if (!std::isnan(s[k])) {
                    const double u = rows.t[k] - e.t_start;
                    n += 1, st += u, ss += s[k], stt += u * u, sts += u * s[k];
                }
            const double det = n * stt - st * st;
            if (n < 3 || !(det > 0)) {
                why = "fewer than 3 rows with stress in [t_start - 20 sample_interval, t_start] (the trend)";
            } else {
                const double slope = (n * sts - st * ss) / det, at0 = (ss - slope * st) / n;
                const auto [b0, b1] = rows.within(e.t_start, e.t_end);
                for (std::size_t k = b0; k < b1; ++k)
                    if (!std::isnan(s[k])) dip = std::max(dip, at0 + slope * (rows.t[k] - e.t_start) - s[k]);
                if (!std::isfinite(dip)) why = "no stress in the rows of [t_start, t_end]";
            }
        }
        if (why.empty()) m.stress_drop = dip;
        else setNaN(m, mc::kStressDrop, why);
    }
    // t_stiffness_min, lead_time
    {
        std::string why = rows.absent(layout::series::kStiffness);
        if (why.empty()) {
            const auto& k = rows.col.at(layout::series::kStiffness);
            const auto [a, b] = rows.within(e.t_start, e.t_end);
            double least = INFINITY;
            for (std::size_t j = a; j < b; ++j)
                if (!std::isnan(k[j]) && k[j] < least) least = k[j], m.t_stiffness_min = rows.t[j];
            if (std::isnan(m.t_stiffness_min)) why = "no stiffness in the rows of [t_start, t_end]";
            else m.k_min = least;
        }
        if (!why.empty()) {
            setNaN(m, mc::kKMin, why);
            setNaN(m, mc::kTStiffnessMin, why);
            setNaN(m, mc::kLeadTime, why);
        } else if (!std::isfinite(e.t_ekin_peak)) {
            setNaN(m, mc::kLeadTime, "the event has no E_kin peak (t_ekin_peak is NaN: ekin not recorded)");
        } else {
            m.lead_time = e.t_ekin_peak - m.t_stiffness_min;
        }
    }
}

} // namespace

const std::vector<std::string>& eventMeasureNames() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const auto& c : kColumns) n.emplace_back(c.name);
        return n;
    }();
    return names;
}

std::vector<double> eventMeasureValues(const EventMeasures& m) {
    std::vector<double> v;
    for (const auto& c : kColumns) v.push_back(m.*(c.field));
    return v;
}

std::optional<std::vector<EventMeasures>> readEventMeasures(const RunFileReader& file) {
    const auto table = file.eventTable(layout::event::kPrecursors);
    if (!table) return std::nullopt;
    bool any = false;
    for (const auto& c : kColumns) any = any || table->find(c.name) != nullptr;
    if (!any) return std::nullopt;
    std::vector<EventMeasures> out(table->rows());
    for (const auto& c : kColumns)
        if (const std::vector<double>* col = table->find(c.name))
            for (std::size_t k = 0; k < out.size() && k < col->size(); ++k) out[k].*(c.field) = (*col)[k];
    return out;
}

std::vector<EventMeasures> measureEvents(const RunFileReader& file, const std::vector<Precursor>& events,
                                         const EventCatalogueParams& params) {
    std::vector<EventMeasures> out;
    if (events.empty()) return out;
    const SceneFacts scene = sceneFacts(file);
    const double t_failure = file.eventNumber(layout::event::kFailure, layout::event::kT);
    const bool failed = std::isfinite(t_failure);
    Snapshots snaps(file, t_failure);
    const Rows rows = readRows(file);
    const std::vector<CaughtStates> caught = file.eventStates();
    for (const Precursor& e : events) {
        EventMeasures m;
        m.duration = e.t_end - e.t_start;
        m.drop = e.sliding_before - e.sliding_min;
        if (scene.disks > 0) m.drop_per_disk = m.drop / scene.disks;
        else setNaN(m, mc::kDropPerDisk, "/scene gives no number of disks");
        const Chosen chosen = choose(snaps.list(), e, scene.dense_window);
        snaps.keepOnly({chosen.peak, chosen.before, chosen.after, chosen.later});
        // The states caught for this event (its t_start, to the last digit), else the snapshots.
        const CaughtStates* states = nullptr;
        for (const CaughtStates& c : caught)
            if (c.t_start == e.t_start && c.peak) states = &c;
        if (states) {
            measureWhere(m, scene, *states->peak, states->onset ? &*states->onset : nullptr, params);
        } else if (!std::isfinite(e.t_ekin_peak)) {
            setWhereNaN(m, "the event has no E_kin peak (t_ekin_peak is NaN: ekin not recorded)");
        } else if (!chosen.peak) {
            setWhereNaN(m, failed ? "no snapshot in [t_start, t_end + dense_window] before failure"
                                  : "no snapshot in [t_start, t_end + dense_window]");
        } else {
            measureWhere(m, scene, snaps.data(*chosen.peak), chosen.before ? &snaps.data(*chosen.before) : nullptr,
                         params);
        }
        measureContacts(m, chosen, snaps, failed);
        measureRows(m, e, scene, rows);
        out.push_back(std::move(m));
    }
    return out;
}

} // namespace gs
