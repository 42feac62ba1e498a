// `grainscope export FILE.h5 ...`: a run leaves grainscope for the tools physicists already use
// (docs/export.md):
//   --csv DIR          the series and event tables as CSV (export_csv.h)
//   --vtk DIR          per snapshot, VTK XML PolyData (.vtp) of the disks (points with their
//                      fields), of the contact network (lines with Fn, Ft, status, branch) and
//                      of the walls (the box's outline), and .pvd collections of them over time
//                      (run.pvd: the three as parts; disks.pvd, contacts.pvd, walls.pvd)
//   --lammps-dump FILE one multi-frame LAMMPS text dump of the disks (OVITO, LAMMPS read_dump),
//                      and FILE.contacts: the contacts of every frame as a `dump local` file
//   --lammps-data FILE one snapshot (--step S, or the last) as a LAMMPS data file (atom_style
//                      sphere, 2D), which `grainscope run` can import again ([packing] format =
//                      "lammps") and LAMMPS reads with read_data
// The snapshots exported (--vtk, --lammps-dump): those with from <= t <= to, then every K-th of
// them, in time order. Bad input (a file that is not a run file, an empty range, a missing
// step, an unwritable path) exits 2 with the cause; a write failing part way exits 1.
#pragma once

#include "runfile/snapshot.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gs {

struct ExportOptions {
    std::string file;
    std::string csv_dir, vtk_dir, lammps_dump, lammps_data;
    std::optional<double> from, to; // [time]
    std::int64_t every = 1;
    std::optional<std::int64_t> step; // --lammps-data
    bool quiet = false;               // no progress on stderr
    bool force = false;               // overwrite files that exist (output_rule.h)
};

int exportCommand(const ExportOptions& options);

// ---- The formats (for the command and the tests) -----------------------------------------

// What a disk carries into the VTK file besides the snapshot: its non-affine displacement
// since the start of loading (interleaved x, y; zeros without a reference), the 2D density.
struct DiskExtras {
    std::vector<double> displacement;
    double density = 1;
};

// The VTK XML PolyData files (binary appended data, zlib-compressed blocks of 32 KiB, UInt64
// headers), as bytes.
std::string vtkDisks(const SnapshotData& d, const DiskExtras& extras);
std::string vtkContacts(const SnapshotData& d);
std::string vtkWalls(const SnapshotData& d);
// A .pvd collection: (time, part, file) in order.
struct PvdEntry {
    double t = 0;
    int part = 0;
    std::string file;
};
std::string pvdCollection(const std::vector<PvdEntry>& entries);

// One frame of a LAMMPS text dump (ITEM: TIME, ITEM: TIMESTEP ... ITEM: ATOMS id type x y z
// radius vx vy vz omegaz ke), and of a `dump local` of the contacts (ITEM: ENTRIES index batom1 batom2 fn
// ft status). Atom ids are disk ids + 1.
std::string lammpsDumpFrame(const SnapshotData& d, double density);
std::string lammpsLocalFrame(const SnapshotData& d);
// A LAMMPS data file (atom_style sphere: id type diameter density x y z; Velocities: id vx vy vz
// wx wy wz) of snapshot d, the density LAMMPS's 3D-equivalent one (lammps_data.h).
std::string lammpsData(const SnapshotData& d, double density, const std::string& title);

} // namespace gs
