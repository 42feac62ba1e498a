// A study's results: every case's summary (read from its run file as `info --json` gives it),
// the groups' statistics, and DIR/study.h5, study.csv, events.csv, study.md (study.h).
#include "study.h"

#include "commands/commands.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace gs::study {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The summaries of a case, in the columns' order: name, what it is (study.md, docs).
struct SummaryDef {
    const char* name;
    const char* what;
};
const std::vector<SummaryDef>& summaryDefs() {
    static const std::vector<SummaryDef> defs = {
        {"n", "disks"},
        {"reached_failure", "1 when the strain crossed load.failure_strain before the run's end, else 0"},
        {"failure_f_over_f0", "the load f/f0 at failure (NaN: no failure before the end)"},
        {"failure_t_load", "loading time at failure"},
        {"sliding_max", "the largest number of sliding contacts M_s before failure"},
        {"sliding_max_per_disk", "sliding_max / n"},
        {"sliding_max_f_over_f0", "the load at that maximum"},
        {"volume_min", "the smallest volume of the box"},
        {"volume_min_f_over_f0", "the load at the volume's minimum"},
        {"precursors", "precursor events detected (the averaged rule has no start-up events)"},
        {"precursors_before_failure", "those that start before failure and do not run into it"},
        {"first_precursor_f_over_f0", "the load at the first precursor's start (NaN: none)"},
        {"ekin_after_global_damping", "kinetic energy at the end of the preparation's first stage"},
        {"ekin_after_grain_damping", "kinetic energy at the end of the preparation"},
        {"mean_overlap_ratio_prepared", "mean overlap / mean radius of the prepared packing"},
        {"contacts_prepared", "contacts of the prepared packing"},
        {"steps", "steps run"},
        {"wall_seconds", "wall time of the run (all its segments; the run file's own count)"},
        {"cpu_seconds", "CPU time of the case's processes as the study measured them"},
        {"prepared_wall_seconds", "wall time to the end of the preparation"},
    };
    return defs;
}

// The pooled precursor table's columns (info --json's precursor fields).
const std::vector<const char*>& eventColumns() {
    static const std::vector<const char*> cols = {"k", "t_start", "t_min", "t_end", "f_over_f0", "sliding_before",
                                                  "sliding_min", "sliding_max_before", "drop_fraction", "ekin_peak",
                                                  "t_ekin_peak", "stiffness_min", "ttest_max", "complete",
                                                  "into_failure"};
    return cols;
}

double number(const json& j, const char* key) {
    const auto it = j.find(key);
    if (it == j.end()) return kNaN;
    if (it->is_number()) return it->get<double>();
    if (it->is_boolean()) return it->get<bool>() ? 1 : 0;
    return kNaN;
}

std::string csvField(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
    return out + "\"";
}

std::string num(double v) { return std::isnan(v) ? std::string() : fmt::format("{:.17g}", v); }

std::string unquote(const std::string& v) {
    return v.size() >= 2 && (v.front() == '"' || v.front() == '\'') ? v.substr(1, v.size() - 2) : v;
}

bool numeric(const std::string& v) {
    if (v.empty()) return false;
    char* end = nullptr;
    std::strtod(v.c_str(), &end);
    return *end == '\0';
}

} // namespace

Stat statOf(const std::vector<double>& v) {
    Stat s;
    double sum = 0;
    for (double x : v)
        if (!std::isnan(x)) sum += x, ++s.n;
    if (s.n == 0) return s;
    s.mean = sum / s.n;
    if (s.n < 2) return s;
    double ss = 0;
    for (double x : v)
        if (!std::isnan(x)) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / (s.n - 1));
    s.se = s.sd / std::sqrt(double(s.n));
    return s;
}

SpreadFit fitSpread(const std::vector<double>& x, const std::vector<Stat>& s) {
    SpreadFit f;
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    std::vector<std::array<double, 3>> pts;
    for (std::size_t k = 0; k < x.size() && k < s.size(); ++k) {
        if (s[k].n < 2 || !(s[k].sd > 0) || !(x[k] > 0)) continue;
        const double w = 2.0 * (s[k].n - 1), lx = std::log(x[k]), ly = std::log(s[k].sd);
        pts.push_back({lx, ly, w});
        sw += w, sx += w * lx, sy += w * ly, sxx += w * lx * lx, sxy += w * lx * ly;
    }
    f.points = static_cast<int>(pts.size());
    if (f.points < 2) return f;
    const double det = sw * sxx - sx * sx;
    if (!(det > 0)) return f;
    f.exponent = (sw * sxy - sx * sy) / det;
    const double a = (sy * sxx - sx * sxy) / det;
    f.prefactor = std::exp(a);
    double chi2 = 0;
    for (const auto& p : pts) chi2 += p[2] * std::pow(p[1] - a - f.exponent * p[0], 2);
    double var = sw / det;
    if (f.points > 2) {
        f.chi2_per_dof = chi2 / (f.points - 2);
        var *= std::max(1.0, f.chi2_per_dof);
    }
    f.exponent_se = std::sqrt(var);
    return f;
}

std::vector<Group> groupsOf(const StudyData& d) {
    const StudyTextColumn* ids = d.text("id");
    const std::size_t rows = ids ? ids->values.size() : 0;
    std::vector<Group> out;
    std::map<std::string, std::size_t> at;
    for (std::size_t r = 0; r < rows; ++r) {
        Group g;
        for (const auto& a : d.axes) {
            if (a == kSeedKey) continue;
            std::string v;
            if (const StudyColumn* c = d.param(a)) v = fmt::format("{:g}", c->values[r]);
            for (const auto& t : d.text_params)
                if (t.name == a) v = t.values[r];
            g.values.emplace_back(a, v);
        }
        std::string label;
        for (const auto& [k, v] : g.values) label += (label.empty() ? "" : ", ") + k.substr(k.find('.') + 1) + " = " + v;
        if (label.empty()) label = "all";
        g.label = label;
        const auto it = at.find(label);
        if (it == at.end()) {
            at[label] = out.size();
            g.rows.push_back(r);
            out.push_back(std::move(g));
        } else {
            out[it->second].rows.push_back(r);
        }
    }
    return out;
}

std::vector<Stat> pairedBySeed(const StudyData& d, const std::vector<Group>& groups, std::size_t ref,
                               const std::string& summary) {
    const StudyColumn* seed = d.param(kSeedKey);
    const StudyColumn* v = d.summaryColumn(summary);
    const StudyTextColumn* status = d.text("status");
    std::vector<Stat> out(groups.size());
    if (!seed || !v || !status || ref >= groups.size()) return out;
    auto usable = [&](std::size_t r) { return status->values[r] == "done" && !std::isnan(v->values[r]); };
    std::map<double, double> at_ref; // seed -> the reference's value
    for (std::size_t r : groups[ref].rows)
        if (usable(r)) at_ref[seed->values[r]] = v->values[r];
    for (std::size_t g = 0; g < groups.size(); ++g) {
        std::vector<double> diff;
        for (std::size_t r : groups[g].rows)
            if (const auto it = at_ref.find(seed->values[r]); usable(r) && it != at_ref.end())
                diff.push_back(v->values[r] - it->second);
        out[g] = statOf(diff);
    }
    return out;
}

namespace {

// The paired comparison's reference group (study.md): with exactly one axis besides the seed,
// not packing.n (another N is another packing), the group whose value of it is the base
// scene's (with the study's `set`), else the first group. None (groups.size()) otherwise.
std::size_t pairedReference(const Plan& p, const StudyData& d, const std::vector<Group>& groups, std::string& what) {
    // The one axis but the seed that takes more than one value (groups' values: every axis but the seed).
    std::size_t which = 0, varied = 0;
    for (std::size_t k = 0; !groups.empty() && k < groups.front().values.size(); ++k)
        if (std::any_of(groups.begin(), groups.end(),
                        [&](const Group& g) { return g.values[k].second != groups.front().values[k].second; }))
            which = k, ++varied;
    if (varied != 1 || groups.front().values[which].first == "packing.n" ||
        std::find(p.axes.begin(), p.axes.end(), kSeedKey) == p.axes.end())
        return groups.size();
    const std::string& axis = groups.front().values[which].first;
    // The base scene's value of it: a number, or a text (a boolean as TOML writes it).
    std::optional<double> base_number;
    std::optional<std::string> base_text;
    try {
        std::vector<Override> o;
        for (const auto& s : p.sets) o.push_back(parseOverride(s));
        const toml::table t = toml::parse(sceneToToml(loadScene(p.scene, o)));
        if (const toml::node* n = t.at_path(axis).node()) {
            base_number = n->value<double>();
            base_text = n->is_boolean() ? std::optional<std::string>(*n->value<bool>() ? "true" : "false")
                                        : n->value<std::string>();
        }
    } catch (const std::exception&) {
    }
    const StudyColumn* col = d.param(axis); // a numeric axis is compared as numbers
    for (std::size_t g = 0; g < groups.size(); ++g) {
        const std::string& v = groups[g].values[which].second;
        if (col ? base_number && col->values[groups[g].rows.front()] == *base_number : base_text && v == *base_text) {
            what = fmt::format("{} = {}, the base scene's", axis, v);
            return g;
        }
    }
    what = fmt::format("{} = {}, the first value", axis, groups.front().values[which].second);
    return 0;
}

} // namespace

int writeResults(const Plan& p, const std::string& dir, bool quiet) {
    StudyData d;
    d.name = p.name;
    d.study_text = p.text;
    {
        std::ifstream f(p.scene);
        std::stringstream ss;
        ss << f.rdbuf();
        d.scene_text = ss.str();
    }
    d.axes = p.axes;
    StudyTextColumn id{"id", {}}, file{"file", {}}, status{"status", {}}, message{"message", {}}, commit{"git_commit", {}};
    std::vector<StudyColumn> summary;
    for (const auto& s : summaryDefs()) summary.push_back({s.name, {}});
    std::vector<StudyColumn> events;
    events.push_back({"case", {}});
    for (const char* c : eventColumns()) events.push_back({c, {}});
    std::size_t row = 0;
    for (const Case& c : p.cases) {
        const std::string path = caseFile(dir, c);
        const std::optional<Record> rec = readRecord(dir, c);
        std::string st = "pending", msg, git;
        json s;
        std::error_code ec;
        if (fs::exists(path, ec)) {
            try {
                const std::optional<std::string> last = RunFileReader(path).rootString("last_stop");
                st = last && *last == "done" ? "done" : last && *last == "numerical failure" ? "failed" : "interrupted";
                if (st != "interrupted") s = json::parse(runSummary(path, true));
            } catch (const std::exception& e) {
                st = "unreadable";
                msg = e.what();
            }
        }
        if (rec && rec->status == "failed") st = "failed", msg = rec->message;
        if (s.is_object()) git = s.value("/created_by/git_commit"_json_pointer, std::string());
        id.values.push_back(c.id);
        file.values.push_back(fs::path(path).filename().string());
        status.values.push_back(st);
        message.values.push_back(msg);
        commit.values.push_back(git);
        const double n = number(s, "n");
        for (auto& col : summary) {
            double v = kNaN;
            if (s.is_object()) {
                if (col.name == "reached_failure") v = std::isnan(number(s, "failure_f_over_f0")) ? 0 : 1;
                else if (col.name == "sliding_max_per_disk") v = number(s, "sliding_max") / n;
                else if (col.name == "cpu_seconds") v = rec ? rec->cpu_s : kNaN;
                else if (col.name == "precursors" || col.name == "precursors_before_failure") {
                    const json& pre = s.contains("precursors") && s["precursors"].is_array() ? s["precursors"] : json::array();
                    const double ff = number(s, "failure_f_over_f0");
                    int count = 0;
                    for (const auto& e : pre)
                        if (col.name == "precursors" ||
                            (!e.value("into_failure", false) && (std::isnan(ff) || number(e, "f_over_f0") < ff)))
                            ++count;
                    v = count;
                } else v = number(s, col.name.c_str());
            }
            col.values.push_back(v);
        }
        if (p.events && s.is_object() && s.contains("precursors") && s["precursors"].is_array())
            for (const auto& e : s["precursors"]) {
                events[0].values.push_back(double(row));
                for (std::size_t k = 0; k < eventColumns().size(); ++k)
                    events[k + 1].values.push_back(number(e, eventColumns()[k]));
            }
        ++row;
    }
    d.cases = {id, file, status, message, commit};
    for (const auto& a : p.axes) {
        std::vector<std::string> vals;
        bool all_numeric = true;
        for (const Case& c : p.cases) {
            std::string v;
            for (const auto& [k, x] : c.values)
                if (k == a) v = x;
            all_numeric = all_numeric && numeric(v);
            vals.push_back(v);
        }
        if (all_numeric) {
            StudyColumn col{a, {}};
            for (const auto& v : vals) col.values.push_back(std::strtod(v.c_str(), nullptr));
            d.params.push_back(std::move(col));
        } else {
            StudyTextColumn col{a, {}};
            for (const auto& v : vals) col.values.push_back(unquote(v));
            d.text_params.push_back(std::move(col));
        }
    }
    d.summary = summary;
    if (p.events) d.events = events;
    try {
        writeStudyFile(dir + "/study.h5", d);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "grainscope study: %s/study.h5: cannot write it: %s\n", dir.c_str(), e.what());
        return kExitNumerical;
    }
    // study.csv: a row per case.
    {
        std::ofstream f(dir + "/study.csv");
        f << "id,status";
        for (const auto& a : p.axes) f << "," << a;
        for (const auto& s : summary) f << "," << s.name;
        f << ",git_commit,message\n";
        for (std::size_t r = 0; r < p.cases.size(); ++r) {
            f << csvField(id.values[r]) << "," << status.values[r];
            for (const auto& a : p.axes) {
                std::string v;
                for (const auto& [k, x] : p.cases[r].values)
                    if (k == a) v = unquote(x);
                f << "," << csvField(v);
            }
            for (const auto& s : summary) f << "," << num(s.values[r]);
            f << "," << commit.values[r] << "," << csvField(message.values[r]) << "\n";
        }
    }
    // events.csv: the pooled precursors, each with its case's id.
    if (p.events) {
        std::ofstream f(dir + "/events.csv");
        f << "case_id";
        for (const auto& c : events) f << "," << c.name;
        f << "\n";
        for (std::size_t k = 0; k < events[0].values.size(); ++k) {
            f << id.values[static_cast<std::size_t>(events[0].values[k])];
            for (const auto& c : events) f << "," << num(c.values[k]);
            f << "\n";
        }
    }
    // study.md: each group's statistics, and the spread's scaling with N.
    const std::vector<Group> groups = groupsOf(d);
    const std::vector<std::string> shown = {"failure_f_over_f0", "sliding_max_per_disk", "sliding_max_f_over_f0",
                                            "precursors_before_failure", "first_precursor_f_over_f0"};
    std::ostringstream md;
    md << "# Study " << p.name << "\n\n"
       << "Made by grainscope " << "from `" << p.path << "` (base scene `" << p.scene << "`), " << p.cases.size()
       << " cases; every number below is recomputed from the cases' run files by `grainscope study --report-only`.\n\n";
    md << "| group | cases done | reached failure |";
    for (const auto& s : shown) md << " " << s << " mean ± sd (± se) |";
    md << "\n|---|---|---|";
    for (std::size_t k = 0; k < shown.size(); ++k) md << "---|";
    md << "\n";
    std::map<std::string, std::vector<Stat>> by_summary;
    std::vector<double> group_n;
    for (const Group& g : groups) {
        int done = 0, failed_load = 0;
        for (std::size_t r : g.rows) {
            done += status.values[r] == "done";
            failed_load += d.summaryColumn("reached_failure")->values[r] == 1;
        }
        md << "| " << g.label << " | " << done << " of " << g.rows.size() << " | " << failed_load << " |";
        for (const auto& name : shown) {
            std::vector<double> v;
            for (std::size_t r : g.rows) v.push_back(d.summaryColumn(name)->values[r]);
            const Stat st = statOf(v);
            by_summary[name].push_back(st);
            if (st.n == 0) md << " – |";
            else if (st.n == 1) md << fmt::format(" {:.4g} (1 case) |", st.mean);
            else md << fmt::format(" {:.4g} ± {:.3g} (± {:.2g}, n = {}) |", st.mean, st.sd, st.se, st.n);
        }
        md << "\n";
        std::vector<double> nv;
        for (std::size_t r : g.rows) nv.push_back(d.summaryColumn("n")->values[r]);
        group_n.push_back(statOf(nv).mean);
    }
    const bool by_n = std::find(p.axes.begin(), p.axes.end(), "packing.n") != p.axes.end() && groups.size() >= 2;
    if (by_n) {
        md << "\n## How the spread scales with N\n\nsd = A N^b, fitted by weighted least squares on log sd against log N "
              "(weights 2 (n − 1), the inverse variance of log sd for n normal values; b's error scaled by "
              "sqrt(chi2/dof) when that exceeds 1):\n\n| summary | b | ± | A | groups | chi2/dof |\n|---|---|---|---|---|---|\n";
        for (const auto& name : shown) {
            const SpreadFit f = fitSpread(group_n, by_summary[name]);
            if (f.points < 2) continue;
            md << fmt::format("| {} | {:.3f} | {:.3f} | {:.4g} | {} | {} |\n", name, f.exponent, f.exponent_se,
                              f.prefactor, f.points, std::isnan(f.chi2_per_dof) ? "–" : fmt::format("{:.2f}", f.chi2_per_dof));
        }
    }
    std::string against;
    if (const std::size_t ref = pairedReference(p, d, groups, against); ref < groups.size()) {
        md << "\n## Paired by seed, against " << against
           << "\n\nEach finished case minus the case of the same seed at the reference: the same seed gives the "
              "same packing, so the seed-to-seed spread drops out of the difference (where the axis changes the "
              "preparation, the packings differ too). Mean ± sd (± se, pairs):\n\n| group |";
        for (const auto& s : shown) md << " Δ " << s << " |";
        md << "\n|---|";
        for (std::size_t k = 0; k < shown.size(); ++k) md << "---|";
        md << "\n";
        std::vector<std::vector<Stat>> paired;
        for (const auto& name : shown) paired.push_back(pairedBySeed(d, groups, ref, name));
        for (std::size_t g = 0; g < groups.size(); ++g) {
            if (g == ref) continue;
            md << "| " << groups[g].label << " |";
            for (const auto& st : paired) {
                const Stat& x = st[g];
                if (x.n == 0) md << " – |";
                else if (x.n == 1) md << fmt::format(" {:+.3g} (1 pair) |", x.mean);
                else md << fmt::format(" {:+.3g} ± {:.2g} (± {:.2g}, {} pairs) |", x.mean, x.sd, x.se, x.n);
            }
            md << "\n";
        }
    }
    md << "\nThe columns (DIR/study.h5 /cases/summary, study.csv):\n\n";
    for (const auto& s : summaryDefs()) md << "- `" << s.name << "`: " << s.what << "\n";
    std::ofstream(dir + "/study.md") << md.str();
    if (!quiet) std::printf("wrote %s/study.h5, study.csv%s and study.md\n", dir.c_str(), p.events ? ", events.csv" : "");
    return kExitOk;
}

} // namespace gs::study
