#include "helpers.h"

#include <filesystem>
#include <unistd.h>

namespace gs::test {

std::string scratchDir(const std::string& name) {
    namespace fs = std::filesystem;
    const fs::path p = fs::temp_directory_path() / ("grainscope_test_" + name + "_" + std::to_string(getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p.string();
}

} // namespace gs::test
