#include "scene_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace gs {

std::string showToml(const toml::node& n) {
    std::ostringstream s;
    if (n.is_string())
        s << '"' << *n.value<std::string>() << '"';
    else if (n.is_array())
        s << "[array of " << n.as_array()->size() << "]";
    else if (n.is_table())
        s << "{table}";
    else
        n.visit([&](auto&& v) { s << v; });
    return s.str();
}

std::string SceneReader::where(const std::string& sec, const std::string& key) const {
    if (overridden_.count(sec + "." + key)) return fmt::format("--set {}.{}", sec, key);
    return fmt::format("{}: [{}] {}", origin_, sec, key);
}

void SceneReader::error(const std::string& sec, const std::string& key, const std::string& why) const {
    throw SceneError(fmt::format("{}: {}", where(sec, key), why));
}

const toml::node* SceneReader::node(const std::string& sec, const std::string& key) const {
    const toml::node* s = root_.get(sec);
    if (!s || !s->is_table()) return nullptr;
    return s->as_table()->get(key);
}

void SceneReader::real(const std::string& sec, const std::string& key, Real& out,
                       const std::function<std::string(Real)>& check, bool required) const {
    const toml::node* n = node(sec, key);
    if (!n) {
        if (required) error(sec, key, "missing (required)");
        return;
    }
    Real v;
    if (n->is_floating_point())
        v = *n->value<double>();
    else if (n->is_integer())
        v = static_cast<Real>(*n->value<std::int64_t>());
    else
        error(sec, key, fmt::format("= {} has the wrong type: expected a number", showToml(*n)));
    if (!std::isfinite(v)) error(sec, key, fmt::format("= {} is not a finite number", v));
    const std::string why = check(v);
    if (!why.empty()) error(sec, key, fmt::format("= {} is out of range: must be {}", v, why));
    out = v;
}

void SceneReader::integer(const std::string& sec, const std::string& key, std::int64_t& out,
                          const std::function<std::string(std::int64_t)>& check, bool required) const {
    const toml::node* n = node(sec, key);
    if (!n) {
        if (required) error(sec, key, "missing (required)");
        return;
    }
    if (!n->is_integer())
        error(sec, key, fmt::format("= {} has the wrong type: expected an integer", showToml(*n)));
    const std::int64_t v = *n->value<std::int64_t>();
    const std::string why = check(v);
    if (!why.empty()) error(sec, key, fmt::format("= {} is out of range: must be {}", v, why));
    out = v;
}

std::string SceneReader::word(const std::string& sec, const std::string& key, const std::string& fallback,
                              const std::vector<std::string>& allowed, bool required) const {
    const toml::node* n = node(sec, key);
    if (!n) {
        if (required) error(sec, key, "missing (required)");
        return fallback;
    }
    if (!n->is_string()) error(sec, key, fmt::format("= {} has the wrong type: expected a string", showToml(*n)));
    const std::string v = *n->value<std::string>();
    if (allowed.empty()) return v;
    for (const auto& a : allowed)
        if (v == a) return v;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    error(sec, key, fmt::format("= \"{}\" is not allowed: expected one of {}", v, list));
}

void SceneReader::array(const std::string& sec, const std::string& key, std::vector<Real>& out, bool required,
                        const std::function<std::string(Real)>& check) const {
    const toml::node* n = node(sec, key);
    if (!n) {
        if (required) error(sec, key, "missing (required)");
        return;
    }
    if (!n->is_array()) error(sec, key, fmt::format("= {} has the wrong type: expected an array of numbers", showToml(*n)));
    out.clear();
    std::size_t idx = 0;
    for (const toml::node& e : *n->as_array()) {
        Real v;
        if (e.is_floating_point())
            v = *e.value<double>();
        else if (e.is_integer())
            v = static_cast<Real>(*e.value<std::int64_t>());
        else
            error(sec, key, fmt::format("element {} = {} has the wrong type: expected a number", idx, showToml(e)));
        const std::string why = check(v);
        if (!why.empty() || !std::isfinite(v))
            error(sec, key, fmt::format("element {} = {} is out of range: must be {}", idx, v,
                                        why.empty() ? "finite" : why));
        out.push_back(v);
        ++idx;
    }
}

bool SceneReader::boolean(const std::string& sec, const std::string& key, bool fallback) const {
    const toml::node* n = node(sec, key);
    if (!n) return fallback;
    if (!n->is_boolean()) error(sec, key, fmt::format("= {} has the wrong type: expected true or false", showToml(*n)));
    return *n->value<bool>();
}

void SceneReader::words(const std::string& sec, const std::string& key, std::vector<std::string>& out,
                        const std::vector<std::string>& allowed) const {
    const toml::node* n = node(sec, key);
    if (!n) return;
    if (!n->is_array()) error(sec, key, fmt::format("= {} has the wrong type: expected an array of strings", showToml(*n)));
    out.clear();
    std::size_t idx = 0;
    for (const toml::node& e : *n->as_array()) {
        if (!e.is_string())
            error(sec, key, fmt::format("element {} = {} has the wrong type: expected a string", idx, showToml(e)));
        const std::string v = *e.value<std::string>();
        if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
            std::string list;
            for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
            error(sec, key, fmt::format("element {} = \"{}\" is not allowed: expected one of {}", idx, v, list));
        }
        out.push_back(v);
        ++idx;
    }
}

void SceneReader::checkUnknown(const SceneSchema& schema) const {
    if (root_.contains("study") && schema.find("study") == schema.end())
        throw SceneError(fmt::format("{} is a study file (it has a [study] table), not a scene: `grainscope study {} -o "
                                     "DIR` runs its cases (docs/studies.md)",
                                     origin_, origin_));
    for (const auto& [sec, node] : root_) {
        const std::string s(sec.str());
        auto it = schema.find(s);
        if (it == schema.end()) {
            std::string list;
            for (const auto& [k, _] : schema) list += (list.empty() ? "" : ", ") + k;
            throw SceneError(fmt::format("{}: unknown section [{}]: known sections are {}", origin_, s, list));
        }
        if (!node.is_table())
            throw SceneError(fmt::format("{}: [{}] must be a table", origin_, s));
        for (const auto& [key, _] : *node.as_table()) {
            const std::string k(key.str());
            if (!it->second.count(k)) {
                std::string list;
                for (const auto& a : it->second) list += (list.empty() ? "" : ", ") + a;
                error(s, k, fmt::format("unknown key: [{}] accepts {}", s, list));
            }
        }
    }
}

} // namespace gs
