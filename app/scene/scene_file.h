// Scene files: TOML in, validated SceneParams out, and back to TOML text for the
// run file. Every bad value stops here, before anything runs.
#pragma once

#include "engine/params.h"
#include "scene_params.h"

#include <stdexcept>
#include <string>
#include <vector>

namespace gs {

// A bad scene or override: the message names the file (or --set), the key, the
// value and what is allowed.
class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// "section.key=value"; value is TOML (1e-3, "text", [1, 2]) or a bare word.
struct Override {
    std::string section, key, value;
};
Override parseOverride(const std::string& text);

// Whether [section] key is a key of scene files at all (the console and --set tell a typo from
// a key that may not change).
bool isSceneKey(const std::string& section, const std::string& key);

SceneParams loadScene(const std::string& path, const std::vector<Override>& overrides = {});
// Parses TOML text; `origin` names it in messages.
SceneParams parseScene(const std::string& text, const std::string& origin,
                       const std::vector<Override>& overrides = {});

// A run file's /scene (sceneToToml of its run), read as parseScene does, except for what
// an older engine wrote without a key whose default changed since: a /scene without
// neighbor.adaptive was run with the fixed skin, and keeps it (its resumed run continues as
// it began).
SceneParams parseStoredScene(const std::string& text, const std::string& origin,
                             const std::vector<Override>& overrides = {});

// The resolved scene (every default and derived value filled in) as TOML text;
// parseScene(sceneToToml(p)) gives p back.
std::string sceneToToml(const SceneParams& p);

// Warnings about legal but risky choices (e.g. few steps per contact), one per line.
std::vector<std::string> sceneWarnings(const SceneParams& p);

} // namespace gs
