// The scene reader's checked access to a TOML table: each value read with its type and range
// checked, each error naming where the key came from (the file and its section, or --set)
// and what is allowed (a SceneError). Internal to app/scene/scene_file.cpp's reader.
#pragma once

#include "scene_file.h"

#include <toml++/toml.h>

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace gs {

// The keys each section accepts.
using SceneSchema = std::map<std::string, std::set<std::string>>;

// A TOML value as a scene error shows it: strings quoted, arrays and tables by kind.
std::string showToml(const toml::node& n);

// Reads one scene table, remembering where each key came from.
class SceneReader {
public:
    SceneReader(const toml::table& root, std::string origin, std::set<std::string> overridden)
        : root_(root), origin_(std::move(origin)), overridden_(std::move(overridden)) {}

    // "FILE: [sec] key", or "--set sec.key" for a key given on the command line.
    std::string where(const std::string& sec, const std::string& key) const;
    [[noreturn]] void error(const std::string& sec, const std::string& key, const std::string& why) const;
    const toml::node* node(const std::string& sec, const std::string& key) const;
    bool has(const std::string& sec, const std::string& key) const { return node(sec, key) != nullptr; }

    // A real number (integers accepted). check returns "" or what is allowed.
    void real(const std::string& sec, const std::string& key, Real& out, const std::function<std::string(Real)>& check,
              bool required = false) const;
    void integer(const std::string& sec, const std::string& key, std::int64_t& out,
                 const std::function<std::string(std::int64_t)>& check, bool required = false) const;
    // A string, one of `allowed` (any when empty); `fallback` when absent and not required.
    std::string word(const std::string& sec, const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed, bool required = false) const;
    void array(const std::string& sec, const std::string& key, std::vector<Real>& out, bool required,
               const std::function<std::string(Real)>& check) const;
    bool boolean(const std::string& sec, const std::string& key, bool fallback) const;
    // An array of strings, each one of `allowed` (any when empty).
    void words(const std::string& sec, const std::string& key, std::vector<std::string>& out,
               const std::vector<std::string>& allowed) const;
    // Every section and key of the table is one of `schema`'s.
    void checkUnknown(const SceneSchema& schema) const;

private:
    const toml::table& root_;
    std::string origin_;
    std::set<std::string> overridden_;
};

} // namespace gs
