// Reading run files safely. Every reader (info, resume, and later render, movie, plot,
// export) opens a run file through here, so that a file that is missing, truncated,
// damaged or not a grainscope run file at all is named as such ("not a grainscope run
// file: /scene missing") instead of surfacing as an HDF5 error deep inside a read.
// Errors are h5::H5Error with a message meant for the user.
#pragma once

#include "h5.h"
#include "engine/params.h"
#include "engine/state.h"
#include "scene/scene_params.h"

#include <optional>
#include <string>

namespace gs {

// The path exists, is a regular readable file and starts like an HDF5 file.
void checkRunFilePath(const std::string& path);

// Whether the file begins as an HDF5 file (the signature at 0, or after grainscope's 512-byte
// user block): a run file, or what is meant as one. False when it cannot be read.
bool looksLikeHdf5(const std::string& path);

// Opens a run file read-only (no lock: a running grainscope may be writing it) after
// checkRunFilePath, and checks that /scene and /series are there.
h5::Handle openRunFile(const std::string& path);

// /scene as text, checked against its checksum (attribute scene_fnv1a) when it has one.
std::string readSceneText(hid_t file, const std::string& path);

// Reads every attribute and every dataset (snapshots' only when asked): HDF5 verifies the
// checksums of the metadata and of each chunk on the way (and undoes the compression of the
// snapshots). findDamage gives the first damaged object ("/" when the walk itself fails) and
// what is wrong with it, nullopt for a file that read back whole; verifyFile throws
// "<path> is damaged: <object>: <what>".
struct FileDamage {
    std::string object, what;
};
std::optional<FileDamage> findDamage(hid_t file, bool with_snapshots);
void verifyFile(hid_t file, const std::string& path, bool with_snapshots);

// The layout resume relies on is there and undamaged (verifyFile without the snapshots,
// whose groups it only lists): what it is about to cut back, append to and overwrite.
void checkAppendable(hid_t file, const std::string& path);

// The checkpoint belongs to this scene (number of disks, walls).
void checkCheckpointFitsScene(const State& s, const SceneParams& scene, const std::string& path);

} // namespace gs
