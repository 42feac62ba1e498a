#include "run_file.h"

#include "recorder.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace gs {

namespace {
constexpr char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
} // namespace

void checkRunFilePath(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (!fs::exists(st)) throw h5::H5Error(fmt::format("{} does not exist", path));
    if (fs::is_directory(st)) throw h5::H5Error(fmt::format("{} is a directory, not a run file", path));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw h5::H5Error(fmt::format("{} cannot be read ({})", path, std::strerror(errno)));
    char head[8] = {};
    in.read(head, sizeof head);
    // HDF5 also looks for its signature at 512, 1024, ... (a user block); grainscope writes none.
    if (in.gcount() < 8 || std::memcmp(head, kSignature, 8) != 0)
        throw h5::H5Error(fmt::format("{} is not a grainscope run file: it is not an HDF5 file{}", path,
                                      in.gcount() < 8 ? fmt::format(" ({} bytes long)", in.gcount()) : ""));
}

h5::Handle openRunFile(const std::string& path) {
    checkRunFilePath(path);
    h5::Handle f;
    try {
        f = h5::openFile(path, /*writable=*/false);
    } catch (const h5::H5Error& e) {
        const std::string cause = h5::errorCause();
        if (cause.find("truncated") != std::string::npos)
            throw h5::H5Error(fmt::format("{} is truncated: it is shorter than its HDF5 superblock says ({})", path,
                                          cause));
        throw h5::H5Error(fmt::format("{} cannot be opened: its HDF5 structure is damaged ({})", path,
                                      cause.empty() ? e.what() : cause));
    }
    if (!h5::exists(f, "scene")) throw h5::H5Error("not a grainscope run file: /scene missing");
    if (!h5::exists(f, "series")) throw h5::H5Error("not a grainscope run file: /series missing");
    return f;
}

std::string readSceneText(hid_t file, const std::string& path) {
    if (!h5::exists(file, "scene")) throw h5::H5Error("not a grainscope run file: /scene missing");
    std::string text;
    try {
        text = h5::readString(file, "scene");
    } catch (const h5::H5Error& e) {
        throw h5::H5Error(fmt::format("/scene cannot be read: {}", e.what()));
    }
    if (h5::hasAttr(file, "scene_fnv1a") &&
        static_cast<std::uint64_t>(h5::getAttrInt(file, "scene_fnv1a")) != fnv1a(text))
        throw h5::H5Error(fmt::format("{}: /scene does not match its checksum (attribute scene_fnv1a): the file is "
                                      "damaged",
                                      path));
    return text;
}

void checkCheckpointFitsScene(const State& s, const SceneParams& scene, const std::string& path) {
    const std::size_t n = scene.type == SceneType::Biaxial ? static_cast<std::size_t>(scene.packing.n)
                                                          : scene.particles.x.size();
    if (static_cast<std::size_t>(s.particles.size()) != n)
        throw h5::H5Error(fmt::format("{}: the checkpoint holds {} disks, but /scene has {}", path, s.particles.size(), n));
    if (s.walls.present != (scene.type == SceneType::Biaxial))
        throw h5::H5Error(fmt::format("{}: the checkpoint's walls do not match the scene type", path));
}

} // namespace gs
