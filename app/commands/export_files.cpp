#include "export_files.h"

#include "commands.h"
#include "export_csv.h"
#include "output_rule.h"
#include "film/frames.h"
#include "runfile/run_reader.h"
#include "scene/scene_file.h"

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <stdexcept>

namespace gs {

namespace {

namespace fs = std::filesystem;

std::string num(double v) { return fmt::format("{:.17g}", v); }

// ---- VTK XML, binary appended data with zlib-compressed blocks ----------------------------
// Each array in the appended block: the header (UInt64: number of blocks, the uncompressed
// block size, the uncompressed size of the last block if partial (else 0), then each block's
// compressed size), then the compressed blocks (vtkZLibDataCompressor's layout).
constexpr std::size_t kBlock = 1 << 15;

class Appended {
public:
    // Adds an array; returns its offset in the appended block.
    template <class T>
    std::size_t add(const std::vector<T>& values) {
        const std::size_t offset = data_.size();
        const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
        const std::size_t size = values.size() * sizeof(T);
        const std::size_t full = size / kBlock, last = size % kBlock;
        const std::size_t blocks = full + (last ? 1 : 0);
        std::vector<std::uint64_t> header{blocks, kBlock, last};
        std::string compressed;
        for (std::size_t b = 0; b < blocks; ++b) {
            const std::size_t n = b < full ? kBlock : last;
            uLongf out = compressBound(static_cast<uLong>(n));
            std::string buf(out, '\0');
            if (compress2(reinterpret_cast<Bytef*>(buf.data()), &out, bytes + b * kBlock, static_cast<uLong>(n), 6) != Z_OK)
                throw std::runtime_error("zlib could not compress an array");
            buf.resize(out);
            header.push_back(out);
            compressed += buf;
        }
        data_.append(reinterpret_cast<const char*>(header.data()), header.size() * sizeof(std::uint64_t));
        data_ += compressed;
        return offset;
    }
    const std::string& data() const { return data_; }

private:
    std::string data_;
};

struct VtkArray {
    std::string name, type; // type: Float64, Int64, Int32, UInt8
    int components = 1;
    std::size_t offset = 0;
};

std::string arrayXml(const VtkArray& a, const std::string& indent) {
    std::string s = indent + fmt::format("<DataArray type=\"{}\"", a.type);
    if (!a.name.empty()) s += fmt::format(" Name=\"{}\"", a.name);
    if (a.components != 1) s += fmt::format(" NumberOfComponents=\"{}\"", a.components);
    return s + fmt::format(" format=\"appended\" offset=\"{}\"/>\n", a.offset);
}

// A PolyData piece: points, verts or lines, point and cell data.
struct Piece {
    std::size_t points = 0, verts = 0, lines = 0;
    std::vector<VtkArray> point_data, cell_data;
    VtkArray point_coords;
    std::vector<VtkArray> verts_arrays, lines_arrays; // connectivity, offsets
};

std::string polyData(const Piece& p, const Appended& data) {
    std::string s = "<?xml version=\"1.0\"?>\n"
                    "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\" "
                    "compressor=\"vtkZLibDataCompressor\">\n  <PolyData>\n";
    s += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" "
                     "NumberOfPolys=\"0\">\n",
                     p.points, p.verts, p.lines);
    auto section = [&s](const char* tag, const std::vector<VtkArray>& arrays) {
        s += fmt::format("      <{}>\n", tag);
        for (const VtkArray& a : arrays) s += arrayXml(a, "        ");
        s += fmt::format("      </{}>\n", tag);
    };
    section("PointData", p.point_data);
    section("CellData", p.cell_data);
    section("Points", {p.point_coords});
    if (!p.verts_arrays.empty()) section("Verts", p.verts_arrays);
    if (!p.lines_arrays.empty()) section("Lines", p.lines_arrays);
    s += "    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";
    s += data.data();
    s += "\n  </AppendedData>\n</VTKFile>\n";
    return s;
}

std::vector<double> points3(const std::vector<double>& xy) {
    std::vector<double> p(3 * (xy.size() / 2), 0.0);
    for (std::size_t k = 0; k < xy.size() / 2; ++k) p[3 * k] = xy[2 * k], p[3 * k + 1] = xy[2 * k + 1];
    return p;
}

// The box's corners (x_lo, x_hi, y_lo, y_hi): the walls, or a periodic scene's box.
std::array<double, 4> boxOf(const SnapshotData& d) {
    if (d.periodic) return {d.box[0], d.box[0] + d.box[2], d.box[1], d.box[1] + d.box[3]};
    return {d.walls[0], d.walls[1], d.walls[2], d.walls[3]};
}

double kineticEnergy(const SnapshotData& d, std::size_t k, double density) {
    const double r = d.r[k], m = density * std::numbers::pi * r * r;
    return 0.5 * m * (d.v[2 * k] * d.v[2 * k] + d.v[2 * k + 1] * d.v[2 * k + 1]) + 0.25 * m * r * r * d.omega[k] * d.omega[k];
}

} // namespace

std::string vtkDisks(const SnapshotData& d, const DiskExtras& extras) {
    const std::size_t n = d.r.size();
    Appended data;
    Piece p;
    p.points = p.verts = n;
    std::vector<double> ke(n), vel(3 * n, 0.0), disp(3 * n, 0.0);
    std::vector<std::int64_t> id(n), coordination(n, 0), conn(n), offs(n);
    for (std::size_t k = 0; k < n; ++k) {
        ke[k] = kineticEnergy(d, k, extras.density);
        vel[3 * k] = d.v[2 * k], vel[3 * k + 1] = d.v[2 * k + 1];
        if (extras.displacement.size() == 2 * n)
            disp[3 * k] = extras.displacement[2 * k], disp[3 * k + 1] = extras.displacement[2 * k + 1];
        id[k] = static_cast<std::int64_t>(k);
        conn[k] = static_cast<std::int64_t>(k);
        offs[k] = static_cast<std::int64_t>(k + 1);
    }
    for (std::int64_t i : d.contact_ij)
        if (i >= 0 && static_cast<std::size_t>(i) < n) ++coordination[static_cast<std::size_t>(i)];
    p.point_data = {{"radius", "Float64", 1, data.add(d.r)},
                    {"velocity", "Float64", 3, data.add(vel)},
                    {"omega", "Float64", 1, data.add(d.omega)},
                    {"theta", "Float64", 1, data.add(d.theta)},
                    {"kinetic_energy", "Float64", 1, data.add(ke)},
                    {"nonaffine_displacement", "Float64", 3, data.add(disp)},
                    {"coordination", "Int64", 1, data.add(coordination)},
                    {"id", "Int64", 1, data.add(id)}};
    p.point_coords = {"", "Float64", 3, data.add(points3(d.x))};
    p.verts_arrays = {{"connectivity", "Int64", 1, data.add(conn)}, {"offsets", "Int64", 1, data.add(offs)}};
    return polyData(p, data);
}

std::string vtkContacts(const SnapshotData& d) {
    const std::size_t n = d.r.size(), m = d.contact_fn.size();
    Appended data;
    Piece p;
    p.points = n;
    p.lines = m;
    std::vector<std::int64_t> offs(m), status(m), ij(d.contact_ij.begin(), d.contact_ij.end());
    std::vector<double> branch(3 * m, 0.0);
    for (std::size_t c = 0; c < m; ++c) {
        offs[c] = static_cast<std::int64_t>(2 * (c + 1));
        status[c] = d.contact_status[c];
        const auto i = static_cast<std::size_t>(d.contact_ij[2 * c]), j = static_cast<std::size_t>(d.contact_ij[2 * c + 1]);
        double bx = d.x[2 * j] - d.x[2 * i], by = d.x[2 * j + 1] - d.x[2 * i + 1];
        if (d.periodic) { // the nearest image: a contact across the box's edge
            bx -= d.box[2] * std::round(bx / d.box[2]);
            by -= d.box[3] * std::round(by / d.box[3]);
        }
        branch[3 * c] = bx;
        branch[3 * c + 1] = by;
    }
    std::vector<std::int64_t> id(n);
    for (std::size_t k = 0; k < n; ++k) id[k] = static_cast<std::int64_t>(k);
    p.point_data = {{"id", "Int64", 1, data.add(id)}};
    p.cell_data = {{"fn", "Float64", 1, data.add(d.contact_fn)},
                   {"ft", "Float64", 1, data.add(d.contact_ft)},
                   {"status", "Int64", 1, data.add(status)},
                   {"branch", "Float64", 3, data.add(branch)}};
    p.point_coords = {"", "Float64", 3, data.add(points3(d.x))};
    p.lines_arrays = {{"connectivity", "Int64", 1, data.add(ij)}, {"offsets", "Int64", 1, data.add(offs)}};
    return polyData(p, data);
}

std::string vtkWalls(const SnapshotData& d) {
    const auto [x0, x1, y0, y1] = boxOf(d);
    Appended data;
    Piece p;
    p.points = 4;
    p.lines = 4;
    // Corners counter-clockwise from (x0, y0); lines bottom, right, top, left.
    const std::vector<double> corners{x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0};
    const std::vector<std::int64_t> conn{0, 1, 1, 2, 2, 3, 3, 0}, offs{2, 4, 6, 8};
    // Which wall (layout of /snapshots' walls: 0 left, 1 right, 2 bottom, 3 top).
    const std::vector<std::int64_t> wall{2, 1, 3, 0};
    p.cell_data = {{"wall", "Int64", 1, data.add(wall)}};
    p.point_coords = {"", "Float64", 3, data.add(corners)};
    p.lines_arrays = {{"connectivity", "Int64", 1, data.add(conn)}, {"offsets", "Int64", 1, data.add(offs)}};
    return polyData(p, data);
}

std::string pvdCollection(const std::vector<PvdEntry>& entries) {
    std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                    "  <Collection>\n";
    for (const PvdEntry& e : entries)
        s += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>\n", num(e.t), e.part, e.file);
    return s + "  </Collection>\n</VTKFile>\n";
}

// ---- LAMMPS ------------------------------------------------------------------------------

namespace {
double largestDiameter(const SnapshotData& d) {
    double r = 0;
    for (double v : d.r) r = std::max(r, v);
    return r > 0 ? 2 * r : 1;
}

std::string boxBounds(const SnapshotData& d) {
    const auto [x0, x1, y0, y1] = boxOf(d);
    const double z = largestDiameter(d);
    return fmt::format("ITEM: BOX BOUNDS {}\n{} {}\n{} {}\n{} {}\n", d.periodic ? "pp pp pp" : "ff ff pp", num(x0), num(x1),
                       num(y0), num(y1), num(-z), num(z));
}
} // namespace

std::string lammpsDumpFrame(const SnapshotData& d, double density) {
    const std::size_t n = d.r.size();
    // ITEM: TIME before ITEM: TIMESTEP, as LAMMPS writes it (dump_modify time yes; its reader
    // expects the number of atoms right after the step).
    std::string s = fmt::format("ITEM: TIME\n{}\nITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\n", num(d.t), d.step, n);
    s += boxBounds(d);
    s += "ITEM: ATOMS id type x y z radius vx vy vz omegaz ke\n";
    for (std::size_t k = 0; k < n; ++k)
        s += fmt::format("{} 1 {} {} 0 {} {} {} 0 {} {}\n", k + 1, num(d.x[2 * k]), num(d.x[2 * k + 1]), num(d.r[k]),
                         num(d.v[2 * k]), num(d.v[2 * k + 1]), num(d.omega[k]), num(kineticEnergy(d, k, density)));
    return s;
}

std::string lammpsLocalFrame(const SnapshotData& d) {
    const std::size_t m = d.contact_fn.size();
    std::string s = fmt::format("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ENTRIES\n{}\n", d.step, m);
    s += boxBounds(d);
    s += "ITEM: ENTRIES index batom1 batom2 fn ft status\n";
    for (std::size_t c = 0; c < m; ++c)
        s += fmt::format("{} {} {} {} {} {}\n", c + 1, d.contact_ij[2 * c] + 1, d.contact_ij[2 * c + 1] + 1, num(d.contact_fn[c]),
                         num(d.contact_ft[c]), d.contact_status[c]);
    return s;
}

std::string lammpsData(const SnapshotData& d, double density, const std::string& title) {
    const std::size_t n = d.r.size();
    const auto [x0, x1, y0, y1] = boxOf(d);
    const double z = largestDiameter(d);
    std::string s = fmt::format("{}\n\n{} atoms\n1 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\nAtoms # sphere\n\n",
                                title, n, num(x0), num(x1), num(y0), num(y1), num(-z), num(z));
    // LAMMPS's density is 3D-equivalent (m = density 4/3 pi r^3): density_2D * 3 / (4 r).
    for (std::size_t k = 0; k < n; ++k)
        s += fmt::format("{} 1 {} {} {} {} 0\n", k + 1, num(2 * d.r[k]), num(density * 3.0 / (4.0 * d.r[k])), num(d.x[2 * k]),
                         num(d.x[2 * k + 1]));
    s += "\nVelocities\n\n";
    for (std::size_t k = 0; k < n; ++k)
        s += fmt::format("{} {} {} 0 0 0 {}\n", k + 1, num(d.v[2 * k]), num(d.v[2 * k + 1]), num(d.omega[k]));
    return s;
}

// ---- The command ---------------------------------------------------------------------------

namespace {

// Bad input: the message and exit 2.
struct ExportInputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};
// A write failing part way: exit 1.
struct ExportWriteError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

void writeFile(const std::string& path, const std::string& bytes, bool first) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) {
        const std::string why = std::strerror(errno);
        if (first) throw ExportInputError(fmt::format("cannot write {} ({})", path, why));
        throw ExportWriteError(fmt::format("cannot write {} ({})", path, why));
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw ExportWriteError(fmt::format("writing {} failed part way ({})", path, std::strerror(errno)));
}

void makeDirectory(const std::string& dir, const char* option) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
        throw ExportInputError(fmt::format("{} {}: cannot create the directory ({})", option, dir,
                                           ec ? ec.message() : "a file of that name is in the way"));
}

// Progress on stderr: at most a line a second, and the last.
class Progress {
public:
    Progress(bool quiet, std::string what, std::size_t total) : quiet_(quiet), what_(std::move(what)), total_(total) {}
    void tick(std::size_t done) {
        if (quiet_) return;
        const auto now = std::chrono::steady_clock::now();
        if (done < total_ && now - last_ < std::chrono::seconds(1)) return;
        last_ = now;
        const double s = std::chrono::duration<double>(now - start_).count();
        const double eta = done > 0 ? s / static_cast<double>(done) * static_cast<double>(total_ - done) : 0;
        std::fprintf(stderr, "export %s: %zu/%zu snapshots, %.1f s, ETA %.0f s\n", what_.c_str(), done, total_, s, eta);
    }

private:
    bool quiet_;
    std::string what_;
    std::size_t total_;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
};

std::vector<SnapshotInfo> selectSnapshots(const RunFileReader& f, const ExportOptions& o) {
    std::vector<SnapshotInfo> all = f.snapshots();
    std::stable_sort(all.begin(), all.end(), [](const SnapshotInfo& a, const SnapshotInfo& b) { return a.t < b.t; });
    if (all.empty()) throw ExportInputError(fmt::format("{} has no snapshots", o.file));
    const double lo = o.from.value_or(-INFINITY), hi = o.to.value_or(INFINITY);
    std::vector<SnapshotInfo> in;
    for (const SnapshotInfo& s : all)
        if (s.t >= lo && s.t <= hi) in.push_back(s);
    if (in.empty())
        throw ExportInputError(fmt::format("--from {} --to {}: no snapshot in that range (the file's snapshots span t = {} .. {})",
                                           o.from ? num(*o.from) : "-", o.to ? num(*o.to) : "-", num(all.front().t),
                                           num(all.back().t)));
    std::vector<SnapshotInfo> out;
    for (std::size_t k = 0; k < in.size(); k += static_cast<std::size_t>(o.every)) out.push_back(in[k]);
    return out;
}

void exportVtk(const RunFileReader& f, const SceneParams& scene, const std::vector<SnapshotInfo>& snaps,
               const ExportOptions& o) {
    makeDirectory(o.vtk_dir, "--vtk");
    const double t_last = snaps.back().t;
    FrameContext ctx = contextFromFile(f, scene, t_last);
    std::vector<PvdEntry> run, disks, contacts, walls;
    Progress progress(o.quiet, "--vtk", snaps.size());
    std::size_t bytes = 0;
    for (std::size_t k = 0; k < snaps.size(); ++k) {
        const SnapshotData d = f.snapshot(snaps[k]);
        DiskExtras extras;
        extras.density = diskDensity(scene);
        extras.displacement = nonAffineDisplacement(d, ctx);
        const std::string stem = snapshotName(d.step);
        const std::string names[3] = {"disks_" + stem + ".vtp", "contacts_" + stem + ".vtp", "walls_" + stem + ".vtp"};
        const std::string body[3] = {vtkDisks(d, extras), vtkContacts(d), vtkWalls(d)};
        for (int part = 0; part < 3; ++part) {
            writeFile((fs::path(o.vtk_dir) / names[part]).string(), body[part], k == 0 && part == 0);
            bytes += body[part].size();
            run.push_back({d.t, part, names[part]});
        }
        disks.push_back({d.t, 0, names[0]});
        contacts.push_back({d.t, 0, names[1]});
        walls.push_back({d.t, 0, names[2]});
        progress.tick(k + 1);
    }
    for (const auto& [name, entries] : {std::pair{"run.pvd", &run}, std::pair{"disks.pvd", &disks},
                                        std::pair{"contacts.pvd", &contacts}, std::pair{"walls.pvd", &walls}})
        writeFile((fs::path(o.vtk_dir) / name).string(), pvdCollection(*entries), false);
    std::cout << fmt::format("wrote {}: {} snapshots (t = {} .. {}), {} .vtp files, {:.1f} MB; open run.pvd in ParaView\n",
                             o.vtk_dir, snaps.size(), num(snaps.front().t), num(t_last), 3 * snaps.size(), bytes / 1e6);
}

void exportLammpsDump(const RunFileReader& f, const SceneParams& scene, const std::vector<SnapshotInfo>& snaps,
                      const ExportOptions& o) {
    const std::string local = o.lammps_dump + ".contacts";
    std::ofstream dump(o.lammps_dump, std::ios::trunc), bonds(local, std::ios::trunc);
    if (!dump) throw ExportInputError(fmt::format("--lammps-dump {}: cannot write it ({})", o.lammps_dump, std::strerror(errno)));
    if (!bonds) throw ExportInputError(fmt::format("--lammps-dump: cannot write {} ({})", local, std::strerror(errno)));
    Progress progress(o.quiet, "--lammps-dump", snaps.size());
    for (std::size_t k = 0; k < snaps.size(); ++k) {
        const SnapshotData d = f.snapshot(snaps[k]);
        dump << lammpsDumpFrame(d, diskDensity(scene));
        bonds << lammpsLocalFrame(d);
        if (!dump || !bonds) throw ExportWriteError(fmt::format("writing {} failed part way ({})", o.lammps_dump, std::strerror(errno)));
        progress.tick(k + 1);
    }
    dump.close();
    bonds.close();
    if (!dump || !bonds) throw ExportWriteError(fmt::format("writing {} failed part way", o.lammps_dump));
    std::cout << fmt::format("wrote {} ({} frames of {} disks) and {} (their contacts, dump local)\n", o.lammps_dump,
                             snaps.size(), snaps.empty() ? 0 : f.snapshot(snaps.front()).r.size(), local);
}

void exportLammpsData(const RunFileReader& f, const SceneParams& scene, const ExportOptions& o) {
    std::vector<SnapshotInfo> all = f.snapshots();
    if (all.empty()) throw ExportInputError(fmt::format("{} has no snapshots", o.file));
    const SnapshotInfo* chosen = &all.back();
    if (o.step) {
        chosen = nullptr;
        for (const SnapshotInfo& s : all)
            if (s.step == *o.step) chosen = &s;
        if (!chosen)
            throw ExportInputError(fmt::format("--step {}: {} has no snapshot at that step (its snapshots: steps {} .. {}, "
                                               "`grainscope info {}` lists them)",
                                               *o.step, o.file, all.front().step, all.back().step, o.file));
    }
    const SnapshotData d = f.snapshot(*chosen);
    const std::string title =
        fmt::format("LAMMPS data file written by grainscope export from {} (snapshot at step {}, t = {})", o.file, d.step, num(d.t));
    writeFile(o.lammps_data, lammpsData(d, diskDensity(scene), title), true);
    std::cout << fmt::format("wrote {} ({} disks of the snapshot at step {}, t = {})\n", o.lammps_data, d.r.size(), d.step,
                             num(d.t));
}

// Every file the export would write, checked by the overwrite rule before anything is written.
void checkOutputs(const RunFileReader& f, const ExportOptions& o, const std::vector<SnapshotInfo>& snaps) {
    if (!o.csv_dir.empty()) {
        std::vector<std::string> names{"series.csv"};
        for (const std::string& name : f.eventNames()) names.push_back(name + ".csv");
        checkOutputFiles(o.csv_dir, names, o.force, "--csv");
    }
    if (!o.vtk_dir.empty()) {
        std::vector<std::string> names{"run.pvd", "disks.pvd", "contacts.pvd", "walls.pvd"};
        for (const SnapshotInfo& s : snaps)
            for (const char* part : {"disks_", "contacts_", "walls_"})
                names.push_back(part + snapshotName(s.step) + ".vtp");
        checkOutputFiles(o.vtk_dir, names, o.force, "--vtk");
    }
    if (!o.lammps_dump.empty()) {
        checkOutputFile(o.lammps_dump, o.force, "--lammps-dump");
        checkOutputFile(o.lammps_dump + ".contacts", o.force, "--lammps-dump (its contacts)");
    }
    if (!o.lammps_data.empty()) checkOutputFile(o.lammps_data, o.force, "--lammps-data");
}

} // namespace

int exportCommand(const ExportOptions& o) {
    if (o.csv_dir.empty() && o.vtk_dir.empty() && o.lammps_dump.empty() && o.lammps_data.empty()) {
        std::cerr << "grainscope export: nothing to write: give --csv DIR, --vtk DIR, --lammps-dump FILE or --lammps-data FILE\n";
        return kExitUsage;
    }
    if (o.every < 1) {
        std::cerr << fmt::format("grainscope export: --every {}: must be a whole number >= 1\n", o.every);
        return kExitUsage;
    }
    if (o.from && o.to && *o.from > *o.to) {
        std::cerr << fmt::format("grainscope export: --from {} is after --to {}\n", num(*o.from), num(*o.to));
        return kExitUsage;
    }
    h5::silenceErrors();
    try {
        const RunFileReader f(o.file);
        const SceneParams scene = parseStoredScene(f.sceneText(), o.file + ":/scene");
        std::vector<SnapshotInfo> snaps;
        if (!o.vtk_dir.empty() || !o.lammps_dump.empty()) snaps = selectSnapshots(f, o);
        checkOutputs(f, o, snaps);
        if (!o.csv_dir.empty())
            if (const int rc = exportCsv(o.file, o.csv_dir); rc != kExitOk) return rc;
        if (!o.vtk_dir.empty()) exportVtk(f, scene, snaps, o);
        if (!o.lammps_dump.empty()) exportLammpsDump(f, scene, snaps, o);
        if (!o.lammps_data.empty()) exportLammpsData(f, scene, o);
    } catch (const OutputRefused& e) {
        std::cerr << "grainscope export: " << e.what() << "\n";
        return kExitUsage;
    } catch (const ExportInputError& e) {
        std::cerr << "grainscope export: " << e.what() << "\n";
        return kExitUsage;
    } catch (const ExportWriteError& e) {
        std::cerr << "grainscope export: " << e.what() << "\n";
        return kExitNumerical;
    } catch (const h5::H5Error& e) {
        const std::string m = e.what();
        std::cerr << "grainscope export: " << (m.rfind(o.file, 0) == 0 ? m : o.file + ": " + m) << "\n";
        return kExitUsage;
    } catch (const SceneError& e) {
        std::cerr << "grainscope export: " << e.what() << "\n";
        return kExitUsage;
    }
    return kExitOk;
}

} // namespace gs
