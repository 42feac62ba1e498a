// Which scene parameters may change in the middle of a run (grainscope step's `set`,
// grainscope resume --set), and the scene they give. What may change: the loading rate and
// stop conditions, the time step, damping, the numerical checks, the output cadences and
// the render settings. What may not: anything that makes the disks, the contact springs'
// history or the recorded layout another one (N, radii, density, stiffnesses, friction's
// history, the skin, the scene type, the series columns, the precursor rule).
#pragma once

#include "engine/params.h"
#include "scene_file.h"

#include <string>
#include <vector>

namespace gs {

// Empty when section.key may change mid-run, else why not (a sentence for the user).
std::string whyNotChangeable(const std::string& section, const std::string& key);

// Every changeable key, "section.key", for help texts.
std::vector<std::string> changeableKeys();

// The scene `current` with the overrides applied, validated like a scene file (messages
// name `origin`, the key, the value and what is allowed). Throws SceneError for a key that
// may not change mid-run (whyNotChangeable) or a bad value.
SceneParams changedScene(const SceneParams& current, const std::vector<Override>& overrides,
                         const std::string& origin);

} // namespace gs
