// `grainscope info`: the summary of a run file.
#include "checkpoint.h"
#include "commands.h"
#include "h5.h"
#include "run_file.h"
#include "scene_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

namespace gs {

namespace {

struct Field {
    std::string key, text; // JSON key, human-readable line
    double value;
    bool is_int = false;
};

std::string jsonNumber(double v, bool is_int) {
    if (!std::isfinite(v)) return "null";
    if (is_int) return fmt::format("{}", static_cast<long long>(v));
    return fmt::format("{:.17g}", v);
}

double eventAttr(hid_t file, const std::string& event, const std::string& attr) {
    const std::string path = "events/" + event;
    if (!h5::exists(file, path)) return NAN;
    h5::Handle g = h5::openGroup(file, path);
    return h5::hasAttr(g, attr) ? h5::getAttrDouble(g, attr) : NAN;
}

} // namespace

std::string runSummary(const std::string& path, bool json) {
    h5::Handle f = openRunFile(path);
    const SceneParams scene = parseScene(readSceneText(f, path), path + ":/scene");
    std::vector<Field> fields;
    auto add = [&](std::string key, std::string text, double v, bool is_int = false) {
        fields.push_back({std::move(key), std::move(text), v, is_int});
    };
    const bool biaxial = scene.type == SceneType::Biaxial;
    const double n = biaxial ? scene.packing.n : static_cast<double>(scene.particles.x.size());

    // A running grainscope may have flushed one column a row ahead of another: read the
    // rows all columns have.
    std::map<std::string, std::vector<double>> s;
    std::size_t rows = std::numeric_limits<std::size_t>::max();
    for (const char* name : {"t", "phase", "f_over_f0", "sliding", "strain", "contacts", "ekin"}) {
        const std::string full = std::string("series/") + name;
        if (!h5::exists(f, full)) throw h5::H5Error(fmt::format("not a grainscope run file: /{} missing", full));
        try {
            s[name] = h5::readDoubles(f, full);
        } catch (const h5::H5Error& e) {
            throw h5::H5Error(fmt::format("/{} cannot be read: {}", full, e.what()));
        }
        rows = std::min(rows, s[name].size());
    }
    for (auto& [name, v] : s) v.resize(rows);
    double t_checkpoint = NAN;
    if (hasCompleteCheckpoint(f)) // throws when a slot is damaged
        t_checkpoint = h5::getAttrDouble(h5::openGroup(f, newestCheckpoint(f)), "time");
    const auto& t = s["t"];
    const double t_end = t.empty() ? 0 : t.back();
    const double wall = h5::hasAttr(f, "wall_seconds") ? h5::getAttrDouble(f, "wall_seconds") : NAN;
    const double steps = h5::hasAttr(f, "steps_run") ? static_cast<double>(h5::getAttrInt(f, "steps_run")) : NAN;
    const std::string last_stop = h5::hasAttr(f, "last_stop") ? h5::getAttrString(f, "last_stop") : "running or killed";

    add("n", fmt::format("N = {}", n), n, true);
    if (biaxial) {
        const bool prepared = h5::exists(f, "events/loading_start");
        add("preparation_finished", prepared ? "" : "preparation not finished: no loading yet", prepared ? 1 : 0, true);
    }
    add("rows", fmt::format("series rows = {}", t.size()), static_cast<double>(t.size()), true);
    add("t_end", fmt::format("t at the last row = {:.6g}", t_end), t_end);
    add("t_checkpoint",
        std::isfinite(t_checkpoint) ? fmt::format("checkpoint at t = {:.6g}", t_checkpoint) : "no complete checkpoint",
        t_checkpoint);
    if (biaxial) {
        const double t1 = eventAttr(f, "particle_damping_start", "t");
        const double t2 = eventAttr(f, "loading_start", "t");
        const double d0 = std::isfinite(t1) ? t1 : t_end;
        const double d1 = std::isfinite(t2) ? t2 - t1 : (std::isfinite(t1) ? t_end - t1 : 0);
        const double d2 = std::isfinite(t2) ? t_end - t2 : 0;
        add("duration_global_damping", fmt::format("phase 0 (global damping): {:.6g}", d0), d0);
        add("duration_grain_damping", fmt::format("phase 1 (grain damping):  {:.6g}", d1), d1);
        add("duration_loading", fmt::format("phase 2 (loading):        {:.6g}", d2), d2);
        const double e1 = eventAttr(f, "particle_damping_start", "ekin");
        const double e2 = eventAttr(f, "loading_start", "ekin");
        add("ekin_after_global_damping", fmt::format("ekin after global damping = {:.3g}", e1), e1);
        add("ekin_after_grain_damping", fmt::format("ekin after grain damping = {:.3g}", e2), e2);
        const double ov = eventAttr(f, "loading_start", "mean_overlap_ratio");
        add("mean_overlap_ratio_prepared", fmt::format("mean overlap / r at the end of preparation = {:.4g}", ov), ov);
        const double m0 = eventAttr(f, "loading_start", "contacts");
        add("contacts_prepared", fmt::format("contacts at the end of preparation = {}", m0), m0, true);
        const double lx = eventAttr(f, "loading_start", "lx"), ly = eventAttr(f, "loading_start", "ly");
        add("lx0", fmt::format("box at the end of preparation = {:.6g} x {:.6g}", lx, ly), lx);
        add("ly0", "", ly);
        const double ff = eventAttr(f, "failure", "f_over_f0");
        const double tf = eventAttr(f, "failure", "t_load");
        if (std::isfinite(ff))
            add("failure_f_over_f0", fmt::format("failure at f/f0 = {:.5f}, loading time {:.6g}", ff, tf), ff);
        else
            add("failure_f_over_f0", "failure: not reached", NAN);
        add("failure_t_load", "", tf);
        double ms_max = NAN, ms_f = NAN;
        const auto& ph = s["phase"];
        const auto& ms = s["sliding"];
        const auto& fo = s["f_over_f0"];
        // The paper's maximum of M_s comes before failure: search the loading rows before it.
        const double t_fail = eventAttr(f, "failure", "t");
        for (std::size_t k = 0; k < ms.size() && k < ph.size(); ++k) {
            if (ph[k] != 2 || (std::isfinite(t_fail) && t[k] >= t_fail)) continue;
            if (!(ms[k] <= ms_max)) {
                ms_max = ms[k];
                ms_f = fo[k];
            }
        }
        add("sliding_max", fmt::format("maximum M_s before failure = {} at f/f0 = {:.5f}", ms_max, ms_f), ms_max, true);
        add("sliding_max_f_over_f0", "", ms_f);
        const double e_end = s["strain"].empty() ? NAN : s["strain"].back();
        add("strain_end", fmt::format("strain at the last row = {:.5f}", e_end), e_end);
    }
    const double sps = steps / wall;
    add("steps", fmt::format("steps run = {}", steps), steps, true);
    add("wall_seconds", fmt::format("wall time = {:.1f} s", wall), wall);
    add("steps_per_second", fmt::format("steps/s = {:.1f}, particle-steps/s = {:.3g}", sps, sps * n), sps);
    add("particle_steps_per_second", "", sps * n);

    std::ostringstream o;
    if (json) {
        o << "{\n  \"file\": \"" << path << "\",\n  \"scene\": \"" << scene.name << "\",\n  \"type\": \""
          << (biaxial ? "biaxial" : "free") << "\",\n  \"last_stop\": \"" << last_stop << "\"";
        for (const auto& fl : fields) o << ",\n  \"" << fl.key << "\": " << jsonNumber(fl.value, fl.is_int);
        o << "\n}\n";
    } else {
        o << path << " (" << scene.name << ", " << (biaxial ? "biaxial" : "free") << ", last stop: " << last_stop << ")\n";
        for (const auto& fl : fields) // values that do not exist (yet) are left out of the text
            if (!fl.text.empty() &&
                (std::isfinite(fl.value) || fl.key == "failure_f_over_f0" || fl.key == "t_checkpoint"))
                o << "  " << fl.text << "\n";
    }
    return o.str();
}

} // namespace gs
