// libFuzzer target: a scene that loads (scene_fuzz_input.h) is set up and stepped a few
// times, as `grainscope run` would start it. SceneError, SetupError and NumericalError
// are the documented outcomes of bad input; anything else is a finding.
#include "scene_fuzz_input.h"

#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace gs;
    const fuzz::FuzzInput in = fuzz::splitInput({reinterpret_cast<const char*>(data), size});
    SceneParams p;
    try {
        p = fuzz::parseInput(in);
    } catch (const SceneError&) {
        return 0;
    }
    fuzz::setUpAndStep(p);
    return 0;
}
