// libFuzzer target: a scene text plus --set overrides (scene_fuzz_input.h) through
// parseOverride and parseScene, as `grainscope run` takes them; a scene that loads must
// survive sceneToToml -> parseScene unchanged, text and bits. Only SceneError may escape
// the parser: any other exception, a crash, a sanitizer report or a hang is a finding.
#include "scene_fuzz_input.h"

#include <cstdint>
#include <cstdio>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace gs;
    const fuzz::FuzzInput in = fuzz::splitInput({reinterpret_cast<const char*>(data), size});
    SceneParams p;
    try {
        p = fuzz::parseInput(in);
    } catch (const SceneError&) {
        return 0; // bad input, reported as such: fine
    }
    (void)sceneWarnings(p);
    const std::string why = fuzz::checkRoundTrip(p);
    if (!why.empty()) {
        std::fprintf(stderr, "fuzz_scene: %s\n", why.c_str());
        __builtin_trap();
    }
    return 0;
}
