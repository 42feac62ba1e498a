#include "run_file.h"

#include "engine/observables.h"
#include "layout.h"
#include "recorder.h"
#include "version.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace gs {

namespace {
constexpr char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
} // namespace

const char* grainscopeVersion() { return GRAINSCOPE_VERSION; }

namespace {
bool hdf5Head(const char* head, std::streamsize got) {
    return (got >= 8 && std::memcmp(head, kSignature, 8) == 0) || (got >= 520 && std::memcmp(head + 512, kSignature, 8) == 0);
}
} // namespace

bool looksLikeHdf5(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    char head[520] = {};
    in.read(head, sizeof head);
    return hdf5Head(head, in.gcount());
}

void checkRunFilePath(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (!fs::exists(st)) throw h5::H5Error(fmt::format("{} does not exist", path));
    if (fs::is_directory(st)) throw h5::H5Error(fmt::format("{} is a directory, not a run file", path));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw h5::H5Error(fmt::format("{} cannot be read ({})", path, std::strerror(errno)));
    // The HDF5 signature comes at 0 or after a user block (grainscope's is 512 bytes).
    char head[520] = {};
    in.read(head, sizeof head);
    const auto got = in.gcount();
    if (got >= 16 && std::memcmp(head, "GRAINSCOPE RUN\n", 15) == 0 &&
        (got < 520 || std::memcmp(head + 512, kSignature, 8) != 0))
        throw h5::H5Error(fmt::format("{} is truncated or damaged: it begins as a grainscope run file, but its HDF5 "
                                      "part (from byte 512) is {}",
                                      path, got < 520 ? fmt::format("missing ({} bytes long)", got) : "not there"));
    if (got == 0)
        throw h5::H5Error(fmt::format("{} is empty (0 bytes), not an HDF5 file: a run killed as it started leaves "
                                      "such a file, with no complete checkpoint; start it again with `grainscope run`",
                                      path));
    if (!hdf5Head(head, got))
        throw h5::H5Error(fmt::format("{} is not a grainscope run file: it is not an HDF5 file{}", path,
                                      got < 520 ? fmt::format(" ({} bytes long)", got) : ""));
}

h5::Handle openRunFile(const std::string& path) {
    checkRunFilePath(path);
    h5::Handle f;
    try {
        f = h5::openFile(path, /*writable=*/false);
    } catch (const h5::H5Error& e) {
        const std::string what = e.what();
        if (what.find("truncated file") != std::string::npos) { // HDF5: "truncated file: eof = .., stored_eof = .."
            // Say it in the file's own sizes, not in HDF5's words (stored_eof: the whole file's length).
            auto number = [&](const char* key) -> long long {
                const auto at = what.find(key);
                return at == std::string::npos ? -1 : std::atoll(what.c_str() + at + std::strlen(key));
            };
            const long long stored = number("stored_eof = ");
            std::error_code ec;
            const auto size = std::filesystem::file_size(path, ec);
            throw h5::H5Error(fmt::format(
                "{} is truncated: {} bytes long where its HDF5 structure says {}{} (a copy or download cut short, or "
                "a full disk); it cannot be read",
                path, ec ? std::string("fewer") : std::to_string(size),
                stored >= 0 ? std::to_string(stored) : std::string("more"),
                size > 0 && stored > 0 ? fmt::format(", {:.1f} % of it", 100.0 * static_cast<double>(size) /
                                                                         static_cast<double>(stored))
                                       : std::string()));
        }
        throw h5::H5Error(fmt::format("{} cannot be opened: its HDF5 structure is damaged ({})", path, what));
    }
    if (!h5::exists(f, layout::kScene)) throw h5::H5Error("not a grainscope run file: /scene missing");
    if (!h5::exists(f, layout::kSeries)) throw h5::H5Error("not a grainscope run file: /series missing");
    return f;
}

std::string readSceneText(hid_t file, const std::string& path) {
    if (!h5::exists(file, layout::kScene)) throw h5::H5Error("not a grainscope run file: /scene missing");
    std::string text;
    try {
        text = h5::readString(file, layout::kScene);
    } catch (const h5::H5Error& e) {
        throw h5::H5Error(fmt::format("/scene cannot be read: {}", e.what()));
    }
    if (h5::hasAttr(file, layout::kSceneChecksum) &&
        static_cast<std::uint64_t>(h5::getAttrInt(file, layout::kSceneChecksum)) != fnv1a(text))
        throw h5::H5Error(fmt::format("{} is damaged: /scene does not match its checksum (attribute scene_fnv1a)",
                                      path));
    return text;
}

namespace {

struct Walk {
    bool with_snapshots;
    std::string bad, cause; // the first object that could not be read, and why
};

// Reads every attribute of an object, and a dataset's values (its checksums are verified
// on the way); records the first failure.
herr_t visitObject(hid_t obj, const char* name, const H5O_info_t* info, void* data) {
    auto* w = static_cast<Walk*>(data);
    const std::string path = std::string("/") + (std::strcmp(name, ".") == 0 ? "" : name);
    auto failed = [&](const std::string& what) {
        w->bad = path;
        const std::string cause = h5::errorCause();
        w->cause = cause.empty() ? what : what + " (" + cause + ")";
        return herr_t(1); // stops the walk
    };
    h5::Handle o(H5Oopen(obj, name, H5P_DEFAULT));
    if (!o.valid()) return failed("it cannot be opened");
    for (hsize_t k = 0; k < info->num_attrs; ++k) {
        h5::Handle a(H5Aopen_by_idx(o, ".", H5_INDEX_NAME, H5_ITER_INC, k, H5P_DEFAULT, H5P_DEFAULT));
        if (!a.valid()) return failed(fmt::format("its attribute {} cannot be opened", k));
        h5::Handle t(H5Aget_type(a)), sp(H5Aget_space(a));
        if (!t.valid() || !sp.valid()) return failed("an attribute's type cannot be read");
        if (H5Tis_variable_str(t) > 0) { // grainscope's string attributes (in the global heap)
            const hssize_t n = H5Sget_simple_extent_npoints(sp);
            if (n < 0 || n > 4096) return failed("an attribute's size is implausible");
            h5::Handle st(H5Tcopy(t)); // read as stored (its character set included)
            if (!st.valid()) return failed("an attribute's type cannot be read");
            std::vector<char*> text(static_cast<std::size_t>(std::max<hssize_t>(n, 1)), nullptr);
            if (H5Aread(a, st, text.data()) < 0) return failed("an attribute cannot be read");
            for (char* c : text) H5free_memory(c);
            continue;
        }
        h5::Handle mt(H5Tget_native_type(t, H5T_DIR_ASCEND));
        std::vector<unsigned char> buf(static_cast<std::size_t>(std::max<hssize_t>(H5Sget_simple_extent_npoints(sp), 1)) *
                                       std::max<std::size_t>(H5Tget_size(mt), 1));
        if (H5Aread(a, mt, buf.data()) < 0) return failed("an attribute cannot be read");
    }
    if (info->type != H5O_TYPE_DATASET) return 0;
    if (!w->with_snapshots && path.rfind("/snapshots/", 0) == 0) return 0;
    h5::Handle t(H5Dget_type(o)), sp(H5Dget_space(o));
    if (!t.valid() || !sp.valid()) return failed("its type or shape cannot be read");
    if (H5Tget_class(t) == H5T_STRING) return 0; // /scene: read and checked against its checksum after the walk
    h5::Handle mt(H5Tget_native_type(t, H5T_DIR_ASCEND));
    const hssize_t n = H5Sget_simple_extent_npoints(sp);
    if (n < 0 || n > (hssize_t(1) << 31)) return failed("its size is implausible");
    std::vector<unsigned char> buf(static_cast<std::size_t>(std::max<hssize_t>(n, 1)) * H5Tget_size(mt));
    if (n > 0 && H5Dread(o, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0) return failed("its values cannot be read");
    return 0;
}

} // namespace

std::optional<FileDamage> findDamage(hid_t file, bool with_snapshots) {
    Walk w{with_snapshots, {}, {}};
    const herr_t r = H5Ovisit(file, H5_INDEX_NAME, H5_ITER_INC, visitObject, &w);
    if (!w.bad.empty()) return FileDamage{w.bad, w.cause};
    if (r < 0) return FileDamage{"/", fmt::format("its groups cannot be walked ({})", h5::errorCause())};
    // /scene (a string the walk leaves to readSceneText), against its checksum.
    const std::string scene = std::string("/") + layout::kScene;
    try {
        if (!h5::exists(file, layout::kScene)) return std::nullopt; // not a run file: its readers say so
        const std::string text = h5::readString(file, layout::kScene);
        if (h5::hasAttr(file, layout::kSceneChecksum) &&
            static_cast<std::uint64_t>(h5::getAttrInt(file, layout::kSceneChecksum)) != fnv1a(text))
            return FileDamage{scene, "its text does not match its checksum (attribute scene_fnv1a)"};
    } catch (const h5::H5Error& e) {
        return FileDamage{scene, fmt::format("it cannot be read ({})", e.what())};
    }
    return std::nullopt;
}

void verifyFile(hid_t file, const std::string& path, bool with_snapshots) {
    if (const auto d = findDamage(file, with_snapshots))
        throw h5::H5Error(fmt::format("{} is damaged: {}: {}", path, d->object, d->what));
}

void checkAppendable(hid_t file, const std::string& path) {
    for (const char* group : {layout::kSeries, layout::kSnapshots, layout::kEvents, layout::kCheckpoint})
        if (!h5::exists(file, group)) throw h5::H5Error(fmt::format("not a grainscope run file: /{} missing", group));
    for (const std::string& name : sampleNames()) {
        // Columns added after a file's grainscope version: the run keeps the columns it has.
        const bool later = name == layout::series::kPressure;
        if (later && !h5::exists(file, layout::join(layout::kSeries, name))) continue;
        if (!h5::exists(file, layout::join(layout::kSeries, name)))
            throw h5::H5Error(fmt::format("not a grainscope run file: /series/{} missing", name));
        try {
            h5::readDoubles(file, layout::join(layout::kSeries, name)); // float64, one-dimensional, readable
        } catch (const h5::H5Error& e) {
            throw h5::H5Error(fmt::format("{} is damaged: /series/{} cannot be read ({})", path, name, e.what()));
        }
    }
    verifyFile(file, path, /*with_snapshots=*/false);
}

void checkCheckpointFitsScene(const State& s, const SceneParams& scene, const std::string& path) {
    const std::size_t n = scene.type == SceneType::Free ? scene.particles.x.size()
                                                        : static_cast<std::size_t>(scene.packing.n);
    if (static_cast<std::size_t>(s.particles.size()) != n)
        throw h5::H5Error(fmt::format("{}: the checkpoint holds {} disks, but /scene has {}", path, s.particles.size(), n));
    if (s.walls.present != (scene.type == SceneType::Biaxial))
        throw h5::H5Error(fmt::format("{}: the checkpoint's walls do not match the scene type", path));
    if (s.box.periodic != (scene.type == SceneType::Periodic))
        throw h5::H5Error(fmt::format("{}: the checkpoint's periodic box does not match the scene type", path));
}

} // namespace gs
