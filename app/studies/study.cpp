// The study: its file, its cases, where each stands in DIR, the scheduler and its progress
// (study.h). The summaries and results are study_report.cpp.
#include "study.h"

#include "case_runner.h"
#include "commands/commands.h"
#include "runfile/file_lock.h"
#include "runfile/run_file.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace gs {

const char* const kStudyHelp = R"(
A study file (TOML; scenes/study_tiny.toml is an example, docs/studies.md the reference):
  [study]
  scene = "biaxial_tiny.toml"    the base scene (a path relative to the study file)
  name = "study_tiny"            (default: the file's name)
  threads = 1                    engine threads of each case (integrator.threads)
  set = ["render.views=[]"]      overrides of every case (as run --set)
  [[sweep]]                      a full product of its axes; several [[sweep]] tables add up
  scene.seed = { from = 1, to = 8 }    a range of integers (step = 1 unless given)
  packing.n = [256, 1024]              a list; a single value holds the key fixed
  [[case]]                       one case, every key one value
  [collect]
  events = true                  pool the cases' precursor tables (DIR/study.h5 /events)
Each case is DIR/<its values>.h5 (n1024-seed3.h5), an ordinary run file, run as a child
`grainscope run` (an interrupted one: `grainscope resume`), its output in DIR/logs/<id>.log.
A finished case is never run again; a failed one is recorded in DIR/records/<id>.json with the
engine's message and not run again (--retry-failed runs it anew). The study runs the longest
first, --jobs at a time, and prints a line per case and the whole study's progress and ETA.
Then DIR/study.h5, study.csv, events.csv and study.md (each group of seeds: mean, sd, standard
error; the spread's scaling with N; with one axis besides the seed, the groups paired by seed
against the base scene's value). `grainscope plot DIR/study.h5 --figure ensemble-failure`.
On a cluster: `mpirun -n K grainscope study ...` (or srun): rank 0 hands cases out to every rank
(itself included), --jobs at a time on each; DIR must be on a file system every rank sees
(docs/studies.md has a Slurm script).)";

namespace study {

namespace fs = std::filesystem;
using nlohmann::json;

const char* stateName(State s) {
    switch (s) {
    case State::Pending: return "pending";
    case State::Run: return "to run";
    case State::Resume: return "to resume";
    case State::Done: return "done";
    case State::Failed: return "failed";
    }
    return "?";
}

namespace {

// A node's value as TOML text (what --set takes): strings quoted, numbers as written.
std::string tomlText(const toml::node& n) {
    // A float as its shortest text that reads back the same (0.0064, not toml++'s
    // 0.0064000000000000003): it names the case files and goes to `run --set`.
    if (const auto* f = n.as_floating_point()) {
        std::string t = fmt::format("{}", f->get());
        if (t.find_first_of(".eEn") == std::string::npos) t += ".0"; // still a float: 1.0, not 1
        return t;
    }
    std::ostringstream os;
    n.visit([&](auto&& v) { os << v; });
    return os.str();
}

bool isRange(const toml::table& t) {
    if (!t.contains("from") || !t.contains("to")) return false;
    for (const auto& [k, v] : t)
        if (k != "from" && k != "to" && k != "step") return false;
    return true;
}

// The values of one axis: a list, a range { from, to, step } of integers, or one value.
std::vector<std::string> axisValues(const std::string& where, const std::string& key, const toml::node& n) {
    std::vector<std::string> out;
    if (const toml::array* a = n.as_array()) {
        if (a->empty()) throw SceneError(fmt::format("{}: {} = []: a list of values needs at least one", where, key));
        for (const auto& e : *a) {
            if (e.is_table() || e.is_array())
                throw SceneError(fmt::format("{}: {}: the list holds a {}; give numbers, strings or booleans", where,
                                             key, e.is_table() ? "table" : "list"));
            out.push_back(tomlText(e));
        }
        return out;
    }
    if (const toml::table* t = n.as_table()) {
        auto integer = [&](const char* part) -> std::int64_t {
            const toml::node* v = t->get(part);
            if (!v) return 1;
            if (!v->is_integer())
                throw SceneError(fmt::format("{}: {}.{} = {}: a range takes integers (for other values give a list)",
                                             where, key, part, tomlText(*v)));
            return v->as_integer()->get();
        };
        const std::int64_t from = integer("from"), to = integer("to"), step = integer("step");
        if (step < 1) throw SceneError(fmt::format("{}: {}.step = {}: must be at least 1", where, key, step));
        if (to < from) throw SceneError(fmt::format("{}: {} = {{ from = {}, to = {} }}: `to` is below `from`", where, key, from, to));
        if ((to - from) / step >= 100000)
            throw SceneError(fmt::format("{}: {}: {} values; a study takes at most 100000 cases", where, key,
                                         (to - from) / step + 1));
        for (std::int64_t v = from; v <= to; v += step) out.push_back(std::to_string(v));
        return out;
    }
    out.push_back(tomlText(n));
    return out;
}

// Flattens a sweep's or case's table into "section.key" -> node (dotted keys and quoted
// "section.key" both work); ranges stay whole.
void flatten(const std::string& where, const toml::table& t, const std::string& prefix,
             std::vector<std::pair<std::string, const toml::node*>>& out) {
    for (const auto& [k, v] : t) {
        const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const toml::table* sub = v.as_table(); sub && !isRange(*sub)) {
            flatten(where, *sub, key, out);
            continue;
        }
        out.emplace_back(key, &v);
    }
}

void checkKey(const std::string& where, const std::string& key) {
    const auto dot = key.find('.');
    if (dot == std::string::npos || key.find('.', dot + 1) != std::string::npos)
        throw SceneError(fmt::format("{}: {}: expected a scene key section.key (for example packing.n or scene.seed)",
                                     where, key));
    const std::string section = key.substr(0, dot), name = key.substr(dot + 1);
    if (!isSceneKey(section, name))
        throw SceneError(fmt::format("{}: {}: there is no such scene key (docs/scenes.md lists them)", where, key));
    if (key == "integrator.threads")
        throw SceneError(fmt::format("{}: {}: give the threads of every case as [study] threads (they change no "
                                     "result: every count gives the same run bit for bit)",
                                     where, key));
}

// The part of an id that a value makes: n1024, seed3, alpha0.0128, schemegear.
std::string idPart(const std::string& shortname, const std::string& value) {
    std::string v;
    for (char c : value) {
        if (c == '"' || c == '\'') continue;
        v += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-') ? c : '_';
    }
    return shortname + v;
}

// Each axis's short name: its key's last part, or the whole key (dots as '_') when two
// axes share a last part.
std::map<std::string, std::string> shortNames(const std::vector<std::string>& axes) {
    std::map<std::string, int> count;
    for (const auto& a : axes) ++count[a.substr(a.find('.') + 1)];
    std::map<std::string, std::string> out;
    for (const auto& a : axes) {
        std::string s = a.substr(a.find('.') + 1);
        if (count[s] > 1) {
            s = a;
            std::replace(s.begin(), s.end(), '.', '_');
        }
        out[a] = s;
    }
    return out;
}

std::vector<Override> overridesOf(const Plan& p, const Case& c) {
    std::vector<Override> o;
    for (const auto& s : caseSets(p, c)) o.push_back(parseOverride(s));
    return o;
}

// A resolved scene as text with its threads left out (they change no result): what a case's
// run file must hold to be that case.
std::string comparable(SceneParams s) {
    s.integrator.threads = 0;
    return sceneToToml(s);
}

} // namespace

std::string caseFile(const std::string& dir, const Case& c) { return (fs::path(dir) / (c.id + ".h5")).string(); }

std::vector<std::string> caseSets(const Plan& p, const Case& c) {
    std::vector<std::string> out = p.sets;
    out.push_back(fmt::format("integrator.threads={}", p.threads));
    for (const auto& [k, v] : c.values) out.push_back(k + "=" + v);
    return out;
}

Plan loadPlan(const std::string& path) {
    Plan p;
    p.path = path;
    {
        std::ifstream f(path);
        if (!f) throw SceneError(fmt::format("{}: cannot read the study file", path));
        std::stringstream ss;
        ss << f.rdbuf();
        p.text = ss.str();
    }
    if (looksLikeHdf5(path))
        throw SceneError(fmt::format("{} is an HDF5 file, not a study file (TOML; scenes/study_tiny.toml is one)", path));
    toml::table root;
    try {
        root = toml::parse(p.text, path);
    } catch (const toml::parse_error& e) {
        const auto& b = e.source().begin;
        throw SceneError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, b.line, b.column, e.description()));
    }
    for (const auto& [k, v] : root)
        if (k != "study" && k != "sweep" && k != "case" && k != "collect")
            throw SceneError(fmt::format("{}: [{}]: not a part of a study file; the parts are [study], [[sweep]], "
                                         "[[case]] and [collect]",
                                         path, k.str()));
    const toml::table* st = root["study"].as_table();
    if (!st) throw SceneError(fmt::format("{}: [study] is missing: it names the base scene (scene = \"biaxial_tiny.toml\")", path));
    for (const auto& [k, v] : *st)
        if (k != "scene" && k != "name" && k != "threads" && k != "set" && k != "description")
            throw SceneError(fmt::format("{}: [study] {}: no such key; the keys are scene, name, threads, set and "
                                         "description",
                                         path, k.str()));
    const auto scene = (*st)["scene"].value<std::string>();
    if (!scene || scene->empty())
        throw SceneError(fmt::format("{}: [study] scene: required, a string: the base scene's path (relative to the "
                                     "study file), e.g. \"biaxial_tiny.toml\"",
                                     path));
    fs::path sp = *scene;
    if (sp.is_relative()) sp = fs::path(path).parent_path() / sp;
    p.scene = sp.lexically_normal().string();
    if (!fs::is_regular_file(p.scene))
        throw SceneError(fmt::format("{}: [study] scene = \"{}\": there is no such file ({})", path, *scene, p.scene));
    p.name = (*st)["name"].value_or(fs::path(path).stem().string());
    if (const toml::node* t = st->get("threads")) {
        if (!t->is_integer() || t->as_integer()->get() < 1 || t->as_integer()->get() > 256)
            throw SceneError(fmt::format("{}: [study] threads = {}: expected an integer 1 .. 256 (engine threads of "
                                         "each case)",
                                         path, tomlText(*t)));
        p.threads = static_cast<int>(t->as_integer()->get());
    }
    if (const toml::node* s = st->get("set")) {
        const toml::array* a = s->as_array();
        if (!a) throw SceneError(fmt::format("{}: [study] set: expected a list of \"section.key=value\" strings", path));
        for (const auto& e : *a) {
            const auto text = e.value<std::string>();
            if (!text) throw SceneError(fmt::format("{}: [study] set: {} is not a string \"section.key=value\"", path, tomlText(e)));
            try {
                const Override o = parseOverride(*text);
                checkKey(fmt::format("{}: [study] set", path), o.section + "." + o.key);
            } catch (const SceneError& err) {
                throw SceneError(std::string(err.what()).find(path) == 0 ? err.what()
                                                                          : fmt::format("{}: [study] set: {}", path, err.what()));
            }
            p.sets.push_back(*text);
        }
    }
    if (const toml::node* c = root.get("collect")) {
        const toml::table* t = c->as_table();
        if (!t) throw SceneError(fmt::format("{}: collect: expected a table [collect]", path));
        for (const auto& [k, v] : *t) {
            if (k != "events")
                throw SceneError(fmt::format("{}: [collect] {}: no such key; the key is events (true: pool the "
                                             "precursor tables); the summaries are always collected",
                                             path, k.str()));
            if (!v.is_boolean()) throw SceneError(fmt::format("{}: [collect] events = {}: expected true or false", path, tomlText(v)));
            p.events = v.as_boolean()->get();
        }
    }
    // The cases: each [[sweep]] a product, each [[case]] one.
    std::vector<std::vector<std::pair<std::string, std::string>>> raw;
    auto addTables = [&](const char* part, bool product) {
        const toml::node* n = root.get(part);
        if (!n) return;
        const toml::array* arr = n->as_array();
        if (!arr || !arr->is_array_of_tables())
            throw SceneError(fmt::format("{}: {}: write it as [[{}]] tables", path, part, part));
        int k = 0;
        for (const auto& e : *arr) {
            ++k;
            const std::string where = fmt::format("{}: [[{}]] {}", path, part, k);
            std::vector<std::pair<std::string, const toml::node*>> keys;
            flatten(where, *e.as_table(), "", keys);
            if (keys.empty()) throw SceneError(fmt::format("{}: empty: give at least one key (e.g. scene.seed = {{ from = 1, to = 4 }})", where));
            std::vector<std::pair<std::string, std::vector<std::string>>> axes;
            for (const auto& [key, node] : keys) {
                checkKey(where, key);
                std::vector<std::string> vals = axisValues(where, key, *node);
                if (!product && vals.size() != 1)
                    throw SceneError(fmt::format("{}: {}: a [[case]] gives one value of each key ({} given); a "
                                                 "[[sweep]] takes lists and ranges",
                                                 where, key, vals.size()));
                axes.emplace_back(key, std::move(vals));
                if (std::find(p.axes.begin(), p.axes.end(), key) == p.axes.end()) p.axes.push_back(key);
            }
            std::size_t total = 1;
            for (const auto& a : axes) total *= a.second.size();
            if (total > 100000) throw SceneError(fmt::format("{}: {} cases; a study takes at most 100000", where, total));
            for (std::size_t i = 0; i < total; ++i) {
                std::vector<std::pair<std::string, std::string>> c;
                std::size_t rest = i;
                for (auto a = axes.rbegin(); a != axes.rend(); ++a) {
                    c.emplace_back(a->first, a->second[rest % a->second.size()]);
                    rest /= a->second.size();
                }
                std::reverse(c.begin(), c.end());
                raw.push_back(std::move(c));
            }
        }
    };
    addTables("sweep", true);
    addTables("case", false);
    if (raw.empty())
        throw SceneError(fmt::format("{}: no case: give a [[sweep]] (e.g. scene.seed = {{ from = 1, to = 4 }}) or "
                                     "[[case]] tables",
                                     path));
    // A case without a value of some axis (a table that leaves it out) keeps the base scene's.
    const std::map<std::string, std::string> shorts = shortNames(p.axes);
    std::set<std::string> seen;
    for (auto& r : raw) {
        Case c;
        for (const auto& a : p.axes) {
            const auto it = std::find_if(r.begin(), r.end(), [&](const auto& kv) { return kv.first == a; });
            if (it != r.end()) c.values.emplace_back(a, it->second);
        }
        std::string id;
        for (const auto& [k, v] : c.values) id += (id.empty() ? "" : "-") + idPart(shorts.at(k), v);
        c.id = id.empty() ? p.name : id;
        if (!seen.insert(c.id).second) continue; // the same case from two tables: once
        SceneParams s;
        try {
            s = loadScene(p.scene, overridesOf(p, c));
        } catch (const SceneError& e) {
            throw SceneError(fmt::format("{}: case {}: {}", path, c.id, e.what()));
        }
        if (s.type != SceneType::Biaxial)
            throw SceneError(fmt::format("{}: [study] scene = \"{}\": a {} scene; a study runs biaxial scenes (their "
                                         "summaries are the failure load, M_s and the precursors)",
                                         path, *scene, s.type == SceneType::Periodic ? "periodic" : "free"));
        // A disk-step costs about the same at every N; steps ~ 1/dt ~ sqrt(N) (the paper's total
        // mass), times the run's length in time: the preparation, and the loading to max_time or,
        // sooner, past failure (f/f0 about 2.2 in these packings, docs/ensembles, and the strain
        // runs to its stop soon after): about 1.3 f0 / alpha after the ramp. Only the order of
        // the cases and the estimate of what is left depend on it.
        const double n = s.packing.n;
        const double loading = s.load.alpha > 0 ? std::min<double>(s.load.max_time,
                                                                   s.load.ramp_time + 1.3 * s.walls.f0 / s.load.alpha)
                                                : s.load.max_time;
        const double length = s.prepare.global_damping_time + s.prepare.particle_damping_time + loading;
        c.cost = n * std::sqrt(n) * length * s.integrator.steps_per_contact / 50.0;
        p.cases.push_back(std::move(c));
    }
    return p;
}

namespace {

std::string recordPath(const std::string& dir, const Case& c) { return dir + "/records/" + c.id + ".json"; }
std::string logPath(const std::string& dir, const Case& c) { return dir + "/logs/" + c.id + ".log"; }

} // namespace

std::optional<Record> readRecord(const std::string& dir, const Case& c) {
    std::ifstream f(recordPath(dir, c));
    if (!f) return std::nullopt;
    try {
        const json j = json::parse(f);
        Record r;
        r.status = j.value("status", "");
        r.message = j.value("message", "");
        r.exit_code = j.value("exit_code", 0);
        r.cpu_s = j.value("cpu_s", 0.0);
        r.wall_s = j.value("wall_s", 0.0);
        r.segments = j.value("segments", 0);
        return r;
    } catch (...) {
        return std::nullopt; // a record cut by a kill: as if none
    }
}

namespace {

void writeRecord(const std::string& dir, const Case& c, const Record& r) {
    const json j = {{"id", c.id},           {"status", r.status}, {"message", r.message}, {"exit_code", r.exit_code},
                    {"cpu_s", r.cpu_s},     {"wall_s", r.wall_s}, {"segments", r.segments}};
    const std::string path = recordPath(dir, c), tmp = path + ".tmp";
    {
        std::ofstream f(tmp);
        f << j.dump(1) << "\n";
    }
    fs::rename(tmp, path);
}

// The engine's message in a case's log: the first "grainscope: " line of its last segment.
std::string failureMessage(const std::string& log) {
    std::ifstream f(log);
    std::string line, first;
    while (std::getline(f, line)) {
        if (line.rfind("== ", 0) == 0) first.clear();
        else if (first.empty() && line.rfind("grainscope", 0) == 0) first = line;
    }
    return first.empty() ? "no message (see " + log + ")" : first;
}

struct Standing {
    State state = State::Run;
    std::string note; // why (a resumed case's last stop, a failure's message)
};

Standing standing(const Plan& p, const std::string& dir, const Case& c, bool retry_failed) {
    const std::string file = caseFile(dir, c);
    const std::optional<Record> rec = readRecord(dir, c);
    if (rec && rec->status == "failed" && !retry_failed) return {State::Failed, rec->message};
    std::error_code ec;
    if (!fs::exists(file, ec)) return {State::Run, ""};
    std::optional<std::string> last;
    bool checkpoint = false;
    try {
        // A process writing it (an orphan of a study killed elsewhere, a run by hand): leave it be.
        FileLock::acquire(file, false);
    } catch (const LockError& e) {
        throw SceneError(fmt::format("{} (a study leaves a case alone while another process writes it: a study "
                                     "started elsewhere on {}, or a run by hand)",
                                     e.what(), dir));
    }
    try {
        RunFileReader r(file);
        const SceneParams want = loadScene(p.scene, overridesOf(p, c));
        if (comparable(parseStoredScene(r.sceneText(), file)) != comparable(want))
            throw SceneError(fmt::format("{} holds another scene than case {} of {} (it was made by another study or "
                                         "by hand); a study's directory holds that study's cases: move the file, or "
                                         "choose another -o",
                                         file, c.id, p.path));
        last = r.rootString("last_stop");
        try {
            checkpoint = r.hasCheckpoint();
        } catch (const std::exception&) {
            checkpoint = false;
        }
    } catch (const SceneError&) {
        throw;
    } catch (const std::exception& e) {
        // Unreadable (cut before its first commit, damaged): made by this study, started again.
        return {State::Run, fmt::format("its run file could not be read ({}): started again", e.what())};
    }
    if (last && *last == "done") return {State::Done, ""};
    if (last && *last == "numerical failure") {
        if (retry_failed) return {State::Run, "failed before: started again"};
        return {State::Failed, rec ? rec->message : failureMessage(logPath(dir, c))};
    }
    if (!checkpoint) return {State::Run, "it holds no checkpoint yet: started again"};
    return {State::Resume, last ? "stopped: " + *last : "killed while it ran"};
}

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// "1:02:03" / "4:05" / "12 s"
std::string clock(double s) {
    const long t = std::lround(std::max(0.0, s));
    if (t < 60) return fmt::format("{} s", t);
    if (t < 3600) return fmt::format("{}:{:02}", t / 60, t % 60);
    return fmt::format("{}:{:02}:{:02}", t / 3600, (t / 60) % 60, t % 60);
}

bool matchesOnly(const Case& c, const std::vector<std::string>& only) {
    for (const auto& o : only) {
        const auto eq = o.find('=');
        const std::string key = o.substr(0, eq);
        std::set<std::string> vals;
        std::stringstream ss(o.substr(eq + 1));
        for (std::string v; std::getline(ss, v, ',');) vals.insert(v);
        bool ok = false;
        for (const auto& [k, v] : c.values)
            if (k == key && vals.count(v)) ok = true;
        if (!ok) return false;
    }
    return true;
}

int runStudy(const studies::World& w, const StudyOptions& o, const Plan& p) {
    const std::string& dir = o.dir;
    for (const char* sub : {"logs", "records"}) fs::create_directories(dir + "/" + sub);
    {
        std::ofstream(dir + "/study.toml") << p.text; // what the study was, beside its cases
    }
    for (const auto& key : o.only) {
        const auto eq = key.find('=');
        if (eq == std::string::npos || std::find(p.axes.begin(), p.axes.end(), key.substr(0, eq)) == p.axes.end())
            throw SceneError(fmt::format("--only {}: expected AXIS=V1,V2 with AXIS one of the study's axes: {}", key,
                                         fmt::join(p.axes, ", ")));
    }
    // One study at a time in a directory (--list only reads).
    FileLock study_lock;
    if (!o.list) {
        try {
            study_lock = FileLock::acquire(dir + "/.study.lock", true);
        } catch (const LockError&) {
            throw SceneError(fmt::format("-o {}: another `grainscope study` is running in this directory; a study's "
                                         "directory takes one at a time (`--list` shows where its cases stand)",
                                         dir));
        }
    }
    std::vector<Standing> st;
    for (const Case& c : p.cases) st.push_back(standing(p, dir, c, o.retry_failed));
    if (o.list) {
        std::map<State, int> count;
        for (std::size_t k = 0; k < p.cases.size(); ++k) {
            const bool held = !matchesOnly(p.cases[k], o.only);
            const State s = held && (st[k].state == State::Run || st[k].state == State::Resume) ? State::Pending : st[k].state;
            ++count[s];
            std::printf("%-32s %-10s %s\n", p.cases[k].id.c_str(), stateName(s), st[k].note.c_str());
        }
        std::printf("%zu cases:", p.cases.size());
        for (const auto& [s, n] : count) std::printf(" %d %s", n, stateName(s));
        std::printf(" (%s)\n", dir.c_str());
        return kExitOk;
    }
    // The jobs: what is left, the longest first.
    std::vector<std::size_t> order;
    for (std::size_t k = 0; k < p.cases.size(); ++k)
        if ((st[k].state == State::Run || st[k].state == State::Resume) && matchesOnly(p.cases[k], o.only))
            order.push_back(k);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.cases[a].cost > p.cases[b].cost; });
    std::vector<studies::Job> jobs;
    std::map<std::string, std::size_t> of_job;
    for (std::size_t k : order) {
        const Case& c = p.cases[k];
        studies::Job j;
        j.id = c.id;
        j.log = logPath(dir, c);
        const std::string file = caseFile(dir, c);
        if (st[k].state == State::Resume) {
            j.args = {"resume", file, "-q"};
        } else {
            std::error_code ec;
            fs::remove(file, ec); // unreadable, without checkpoint, or failed before (--retry-failed)
            j.args = {"run", p.scene};
            for (const auto& s : caseSets(p, c)) {
                j.args.push_back("--set");
                j.args.push_back(s);
            }
            j.args.insert(j.args.end(), {"-o", file, "-q"});
        }
        of_job[c.id] = k;
        jobs.push_back(std::move(j));
    }
    const int slots = o.jobs > 0 ? o.jobs
                      : w.size > 1 ? 1
                                   : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / p.threads);
    int done = 0, failed = 0, interrupted = 0, running = 0;
    for (const auto& s : st) done += s.state == State::Done, failed += s.state == State::Failed;
    const int total = static_cast<int>(p.cases.size());
    const int held = total - done - failed - static_cast<int>(jobs.size());
    std::printf("grainscope study %s: %d cases in %s: %d done, %d failed, %zu to run%s; %d at a time on %d %s\n",
                p.name.c_str(), total, dir.c_str(), done, failed, jobs.size(),
                held > 0 ? fmt::format(", {} held back by --only", held).c_str() : "", slots, w.size,
                w.size > 1 ? "ranks" : "machine");
    std::fflush(stdout);
    const double t0 = now();
    double cost_left = 0, cost_done = 0, wall_done = 0;
    for (std::size_t k : order) cost_left += p.cases[k].cost;
    std::map<std::string, double> started_at;
    studies::PoolCallbacks cb;
    cb.started = [&](const studies::Job& j, int rank) {
        ++running;
        started_at[j.id] = now();
        if (!o.quiet) {
            const Case& c = p.cases[of_job.at(j.id)];
            std::printf("  start  %-28s %s%s\n", c.id.c_str(), j.args[0] == "resume" ? "resumed" : "run",
                        w.size > 1 ? fmt::format(" on rank {}", rank).c_str() : "");
            std::fflush(stdout);
        }
    };
    cb.ended = [&](const studies::Job& j, const studies::JobEnd& e) {
        --running;
        const Case& c = p.cases[of_job.at(j.id)];
        Record r = readRecord(dir, c).value_or(Record{});
        r.cpu_s += e.cpu_s;
        r.wall_s += e.wall_s;
        r.segments += 1;
        r.exit_code = e.exit_code;
        std::string what;
        std::optional<std::string> last;
        try {
            last = RunFileReader(caseFile(dir, c)).rootString("last_stop");
        } catch (const std::exception&) {
        }
        if (e.exit_code == 0 && last && *last == "done") {
            r.status = "done";
            r.message.clear();
            ++done;
            cost_done += c.cost;
            wall_done += e.wall_s;
            try {
                const json s = json::parse(runSummary(caseFile(dir, c), true));
                const auto f = s.find("failure_f_over_f0");
                what = f != s.end() && f->is_number() ? fmt::format("failure at f/f0 = {:.4f}", f->get<double>())
                                                      : "no failure before the end";
            } catch (const std::exception&) {
            }
        } else if (e.exit_code == 0 || e.exit_code >= 128) {
            r.status = "interrupted";
            ++interrupted;
            what = e.exit_code == 130 ? "interrupted (checkpointed): the study's next start resumes it"
                   : e.exit_code > 128 ? fmt::format("killed by signal {}: the study's next start resumes it", e.exit_code - 128)
                                       : "stopped before its end: the study's next start resumes it";
        } else {
            r.status = "failed";
            r.message = e.exit_code < 0 ? e.reason : failureMessage(j.log);
            ++failed;
            cost_done += c.cost;
            what = r.message;
        }
        writeRecord(dir, c, r);
        cost_left -= c.cost;
        if (!o.quiet) {
            const double el = now() - t0;
            const int places = slots * w.size;
            std::string eta = "ETA after the first case";
            if (wall_done > 0 && cost_done > 0) eta = "about " + clock(cost_left * (wall_done / cost_done) / places) + " left";
            if (cost_left <= 0) eta = "nothing left";
            std::printf("  %-6s %-28s %8.1f s  %s\n", r.status == "done" ? "done" : r.status == "failed" ? "FAILED" : "stop",
                        c.id.c_str(), e.wall_s, what.c_str());
            std::printf("[%d/%d done, %d running, %d failed%s] %s elapsed, %s\n", done, total, running, failed,
                        held > 0 ? fmt::format(", {} held back", held).c_str() : "", clock(el).c_str(), eta.c_str());
            std::fflush(stdout);
        }
    };
    const int code = studies::runJobs(w, jobs, slots, cb);
    const int results = writeResults(p, dir, o.quiet);
    std::printf("study %s: %d of %d cases done, %d failed", p.name.c_str(), done, total, failed);
    if (interrupted) std::printf(", %d interrupted (run the same command again to go on)", interrupted);
    if (held > 0) std::printf(", %d held back by --only", held);
    std::printf("; %s/study.h5\n", dir.c_str());
    if (code == kExitInterrupted) return kExitInterrupted;
    if (interrupted) return kExitInterrupted;
    return results;
}

} // namespace

} // namespace study

int studyCommand(const StudyOptions& o) {
    using namespace study;
    studies::World w;
    try {
        w = studies::startWorld();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "grainscope study: %s\n", e.what());
        return kExitUsage;
    }
    if (w.rank > 0) { // a rank that runs what rank 0 hands out
        const int code = studies::serveJobs(w);
        studies::finishWorld(w);
        return code;
    }
    int code = kExitOk;
    try {
        if (o.dir.empty()) throw SceneError("-o DIR is required: the directory of the study's cases and results");
        std::error_code ec;
        if (fs::exists(o.dir, ec) && !fs::is_directory(o.dir, ec))
            throw SceneError(fmt::format("-o {}: that is a file; the study needs a directory (created if absent; an "
                                         "existing study's directory goes on with it)",
                                         o.dir));
        const Plan p = loadPlan(o.file);
        fs::create_directories(o.dir);
        if (o.report_only) code = writeResults(p, o.dir, o.quiet);
        else code = runStudy(w, o, p);
    } catch (const SceneError& e) {
        std::fprintf(stderr, "grainscope study: %s\n", e.what());
        code = kExitUsage;
    } catch (const fs::filesystem_error& e) {
        std::fprintf(stderr, "grainscope study: -o %s: %s\n", o.dir.c_str(), e.code().message().c_str());
        code = kExitUsage;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "grainscope study: %s\n", e.what());
        code = kExitNumerical;
    }
    studies::releaseRanks(w);
    studies::finishWorld(w);
    return code;
}

} // namespace gs
