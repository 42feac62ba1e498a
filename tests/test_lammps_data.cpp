// LAMMPS data files (app/lammps_data) and the periodic scenes that read them: values, id
// order, the density rule, the errors with their line numbers, the scene's validation and
// round trip, and the box in checkpoints and snapshots.
#include "runfile/checkpoint.h"
#include "commands/commands.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "scene/lammps_data.h"
#include "runfile/recorder.h"
#include "runfile/run_file.h"
#include "scene/scene_file.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace gs {
namespace {

struct Atom {
    long id;
    double d, x, y;
    double vx = 0, vy = 0, wz = 0;
};

// The 3D-equivalent density LAMMPS stores for a disk of 2D density rho: m = rho pi r^2 = density 4/3 pi r^3.
double density3d(double rho, double d) { return rho * 3 / (2 * d); }

// A data file as write_data lays it out (title, header, Atoms # sphere, Velocities).
std::string dataText(const std::vector<Atom>& atoms, bool velocities = true, double rho = 1.0) {
    std::ostringstream o;
    o.precision(17);
    o << "LAMMPS data file via write_data, version 29 Sep 2021, timestep = 100\n\n"
      << atoms.size() << " atoms\n1 atom types\n\n"
      << "0.5 2.5 xlo xhi\n-1 1 ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n";
    for (const Atom& a : atoms)
        o << a.id << " 1 " << a.d << " " << density3d(rho, a.d) << " " << a.x << " " << a.y << " 0 0 0 0\n";
    if (velocities) {
        o << "\nVelocities\n\n";
        for (const Atom& a : atoms) o << a.id << " " << a.vx << " " << a.vy << " 0 0 0 " << a.wz << "\n";
    }
    return o.str();
}

// Three disks listed out of id order; the Atoms lines are lines 12, 13, 14 of the file.
const std::vector<Atom> kAtoms = {{7, 0.2, 1.0, 0.0, 0.1, -0.2, 3.0},
                                  {2, 0.3, 1.5, 0.5, -0.4, 0.5, -1.0},
                                  {5, 0.25, 2.0, -0.5, 0.0, 0.25, 0.5}};

LammpsData parse(const std::string& text) {
    std::istringstream in(text);
    return parseLammpsData(in, "t.data");
}

std::string errorOf(const std::string& text) {
    try {
        parse(text);
    } catch (const LammpsDataError& e) {
        return e.what();
    }
    return "";
}

void expectMentions(const std::string& msg, std::initializer_list<const char*> parts) {
    ASSERT_FALSE(msg.empty()) << "no error raised";
    for (const char* p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

// Replaces the first occurrence of `from` (which must be there).
std::string replaced(std::string s, const std::string& from, const std::string& to) {
    const auto k = s.find(from);
    EXPECT_NE(k, std::string::npos) << from;
    if (k != std::string::npos) s.replace(k, from.size(), to);
    return s;
}

void writeFile(const std::string& path, const std::string& text) {
    std::ofstream o(path);
    o << text;
}

TEST(LammpsData, ReadsBoxAndDisksSortedById) {
    const LammpsData d = parse(dataText(kAtoms));
    EXPECT_EQ(d.x_lo, 0.5);
    EXPECT_EQ(d.x_hi, 2.5);
    EXPECT_EQ(d.y_lo, -1.0);
    EXPECT_EQ(d.ly(), 2.0);
    ASSERT_EQ(d.ids, (std::vector<std::int64_t>{2, 5, 7}));
    EXPECT_TRUE(d.has_velocities);
    const ParticleSpec& p = d.particles;
    EXPECT_EQ(p.x, (std::vector<Real>{1.5, 2.0, 1.0}));
    EXPECT_EQ(p.y, (std::vector<Real>{0.5, -0.5, 0.0}));
    EXPECT_EQ(p.r, (std::vector<Real>{0.15, 0.125, 0.1}));
    EXPECT_EQ(p.vx, (std::vector<Real>{-0.4, 0.0, 0.1}));
    EXPECT_EQ(p.vy, (std::vector<Real>{0.5, 0.25, -0.2}));
    EXPECT_EQ(p.omega, (std::vector<Real>{-1.0, 0.5, 3.0}));
    EXPECT_NEAR(p.density, 1.0, 1e-15);
}

TEST(LammpsData, DerivesThe2DDensity) {
    const LammpsData d = parse(dataText(kAtoms, true, 2.5));
    EXPECT_NEAR(d.particles.density, 2.5, 2.5e-15);
    // m = density 4/3 pi r^3 of the file equals grainscope's rho pi r^2 for every disk.
    for (std::size_t k = 0; k < d.ids.size(); ++k) {
        const double r = d.particles.r[k];
        EXPECT_NEAR(d.particles.density * kPi * r * r, density3d(2.5, 2 * r) * 4.0 / 3.0 * kPi * r * r * r, 1e-14);
    }
}

TEST(LammpsData, VelocitiesAreOptional) {
    const LammpsData d = parse(dataText(kAtoms, /*velocities=*/false));
    EXPECT_FALSE(d.has_velocities);
    EXPECT_EQ(d.particles.vx, (std::vector<Real>{0, 0, 0}));
    EXPECT_EQ(d.particles.omega, (std::vector<Real>{0, 0, 0}));
    EXPECT_EQ(d.particles.r.size(), 3u);
}

TEST(LammpsData, WrapsPositionsIntoTheBoxAndSkipsOtherSections) {
    std::vector<Atom> atoms = kAtoms;
    atoms[0].x = 3.0;  // lx = 2: 1.0
    atoms[1].y = -1.5; // ly = 2: 0.5
    std::string text = dataText(atoms);
    text = replaced(text, "Atoms # sphere", "Masses\n\n1 0.5\n\nAtoms # sphere");
    const LammpsData d = parse(text);
    EXPECT_EQ(d.particles.x[2], 1.0);
    EXPECT_EQ(d.particles.y[0], 0.5);
}

TEST(LammpsData, NonUniformDensityNamesTheLineAndValue) {
    std::string text = dataText(kAtoms);
    // Atom 5 (line 14) with 1.5 times the density.
    const std::string good = "5 1 0.25 " + [] {
        std::ostringstream o;
        o.precision(17);
        o << density3d(1.0, 0.25);
        return o.str();
    }();
    text = replaced(text, good, "5 1 0.25 9");
    const std::string m = errorOf(text);
    expectMentions(m, {"t.data:14:", "atom 5", "2D density", "1.5", "atom 2", "line 13"});
}

TEST(LammpsData, TinyDensityDifferencesPass) {
    std::vector<Atom> atoms = kAtoms;
    std::string text = dataText(atoms);
    std::ostringstream good, close;
    good.precision(17);
    close.precision(17);
    good << "5 1 0.25 " << density3d(1.0, 0.25);
    close << "5 1 0.25 " << density3d(1.0, 0.25) * (1 + 1e-11);
    EXPECT_NO_THROW(parse(replaced(text, good.str(), close.str())));
    std::ostringstream far;
    far.precision(17);
    far << "5 1 0.25 " << density3d(1.0, 0.25) * (1 + 1e-8);
    expectMentions(errorOf(replaced(text, good.str(), far.str())), {"t.data:14:", "2D density"});
}

TEST(LammpsData, MalformedFilesNameTheLine) {
    const std::string text = dataText(kAtoms);
    // An Atoms line with too few values (line 13 is atom 2).
    expectMentions(errorOf(replaced(text, "2 1 0.29999999999999999", "2 1")),
                   {"t.data:13:", "9 values", "expected 7 or 10", "id type diameter density x y z"});
    expectMentions(errorOf(replaced(text, "\n2 1 0.29", "\n2 1 abc 0.29")), {"t.data:13:", "expected 7 or 10"});
    expectMentions(errorOf(replaced(text, "2 1 0.29999999999999999", "2 1 x0.3")),
                   {"t.data:13:", "diameter = \"x0.3\"", "not a finite number"});
    expectMentions(errorOf(replaced(text, "2 1 0.29999999999999999", "2 1 -0.3")), {"t.data:13:", "diameter", "> 0"});
    expectMentions(errorOf(replaced(text, "\n2 1 ", "\n7 1 ")), {"t.data:13:", "atom id 7 appears twice", "lines 12 and 13"});
    expectMentions(errorOf(replaced(text, "\n2 1 ", "\n0 1 ")), {"t.data:13:", "atom id 0", "positive"});
    expectMentions(errorOf(replaced(text, "0 0 0 0\n\nVel", "0.25 0 0 0\n\nVel")), {"t.data:14:", "z = 0.25", "2D"});
    expectMentions(errorOf(replaced(text, "3 atoms", "4 atoms")), {"t.data", "4 atoms", "3 lines"});
    expectMentions(errorOf(replaced(text, "3 atoms", "2 atoms")), {"t.data:14:", "more Atoms lines", "2 atoms"});
    expectMentions(errorOf(replaced(text, "3 atoms\n", "")), {"t.data:9:", "before", "\"N atoms\""});
    expectMentions(errorOf(replaced(text, "0.5 2.5 xlo xhi\n", "")), {"t.data", "xlo xhi"});
    expectMentions(errorOf(replaced(text, "0.5 2.5 xlo xhi", "2.5 0.5 xlo xhi")), {"t.data:6:", "xhi > xlo"});
    expectMentions(errorOf(replaced(text, "-0.5 0.5 zlo zhi", "-0.5 0.5 zlo zhi\n0.1 0 0 xy xz yz")),
                   {"t.data:9:", "triclinic"});
    expectMentions(errorOf(replaced(text, "1 atom types", "3 bonds")), {"t.data:4:", "3 bonds", "none"});
    expectMentions(errorOf(replaced(text, "1 atom types", "1 atom kinds")), {"t.data:4:", "\"1 atom kinds\"", "header"});
    expectMentions(errorOf(replaced(text, "Atoms # sphere", "Atoms # atomic")), {"t.data:10:", "atom_style sphere"});
    expectMentions(errorOf(replaced(text, "Atoms # sphere", "Nothing")), {"t.data", "no Atoms section"});
    expectMentions(errorOf(""), {"t.data", "empty"});
    // Velocities: line 18 is atom 7's.
    expectMentions(errorOf(replaced(text, "\n7 0.10000000000000001", "\n8 0.10000000000000001")),
                   {"t.data:18:", "atom 8", "Atoms section does not have"});
    expectMentions(errorOf(replaced(text, "\n7 0.10000000000000001 -0.20000000000000001 0 0 0",
                                    "\n7 0.10000000000000001 -0.20000000000000001 0 0")),
                   {"t.data:18:", "6 values", "expected 7"});
    expectMentions(errorOf(replaced(text, "\n7 0.10000000000000001", "\n2 0.10000000000000001")),
                   {"t.data:", "a second Velocities line for atom 2"});
    expectMentions(errorOf(text + "\nVelocities\n\n"), {"a second Velocities section"});
}

TEST(LammpsData, MissingFileIsNamed) {
    try {
        readLammpsData("/nonexistent/x.data");
        FAIL() << "no error";
    } catch (const LammpsDataError& e) {
        expectMentions(e.what(), {"/nonexistent/x.data", "cannot open"});
    }
}

// ---- Periodic scenes ----

const char* kPeriodicScene = "[scene]\ntype = \"periodic\"\nname = \"p\"\n[packing]\nfile = \"pk.data\"\n"
                             "format = \"lammps\"\n[deform]\nerate_y = -0.003\n[integrator]\ndt = 1e-3\n"
                             "threads = 2\nprecision = \"float\"\n[run]\nsteps = 150\n";

struct SceneDir {
    std::string dir, scene, data;
};

SceneDir writeScene(const std::string& name, const std::string& scene = kPeriodicScene) {
    SceneDir s;
    s.dir = test::scratchDir(name);
    s.scene = s.dir + "/scene.toml";
    s.data = s.dir + "/pk.data";
    writeFile(s.scene, scene);
    writeFile(s.data, dataText(kAtoms));
    return s;
}

std::string loadError(const std::string& path, const std::vector<Override>& o = {}) {
    try {
        loadScene(path, o);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

std::string parseError(const std::string& text, const std::vector<Override>& o = {}) {
    try {
        parseScene(text, "bad.toml", o);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

TEST(PeriodicScene, LoadsThePackingRelativeToTheSceneFile) {
    const SceneDir s = writeScene("periodic_load");
    const SceneParams p = loadScene(s.scene);
    EXPECT_EQ(p.type, SceneType::Periodic);
    EXPECT_EQ(p.packing_file, std::filesystem::path(s.data).lexically_normal().string());
    EXPECT_EQ(p.periodic.x_lo, 0.5);
    EXPECT_EQ(p.periodic.y_lo, -1.0);
    EXPECT_EQ(p.periodic.lx, 2.0);
    EXPECT_EQ(p.periodic.ly, 2.0);
    EXPECT_EQ(p.periodic.erate_y, -0.003);
    EXPECT_EQ(p.packing.n, 3);
    EXPECT_EQ(p.packing.r_min, 0.1);
    EXPECT_EQ(p.packing.r_max, 0.15);
    EXPECT_NEAR(p.packing.density, 1.0, 1e-15);
    EXPECT_EQ(p.particles.x, (std::vector<Real>{1.5, 2.0, 1.0}));
    EXPECT_EQ(p.particles.omega, (std::vector<Real>{-1.0, 0.5, 3.0}));
    EXPECT_EQ(p.particles.density, p.packing.density);
    EXPECT_EQ(p.integrator.threads, 2);
    EXPECT_EQ(p.integrator.precision, Precision::Float);
    EXPECT_EQ(p.duration, 150 * 1e-3); // steps = 150: duration = 150 dt
    EXPECT_FALSE(p.events.precursors);
}

TEST(PeriodicScene, ResolvedTextRoundTripsWithoutTheDisks) {
    const SceneDir s = writeScene("periodic_roundtrip");
    const SceneParams p = loadScene(s.scene);
    const std::string text = sceneToToml(p);
    EXPECT_NE(text.find("periodic"), std::string::npos);
    EXPECT_NE(text.find(p.packing_file), std::string::npos);
    EXPECT_EQ(text.find("[particles]"), std::string::npos); // the file reference, not the disks
    const SceneParams q = parseScene(text, "resolved");
    EXPECT_EQ(sceneToToml(q), text);
    EXPECT_TRUE(q.particles.x.empty());
    EXPECT_EQ(q.packing.n, p.packing.n);
    EXPECT_EQ(q.packing.r_min, p.packing.r_min);
    EXPECT_EQ(q.packing.density, p.packing.density);
    EXPECT_EQ(q.particles.density, p.packing.density);
    EXPECT_EQ(q.periodic.lx, p.periodic.lx);
    EXPECT_EQ(q.periodic.y_lo, p.periodic.y_lo);
    EXPECT_EQ(q.periodic.erate_y, p.periodic.erate_y);
    EXPECT_EQ(q.packing_file, p.packing_file);
    EXPECT_EQ(q.duration, p.duration);
    EXPECT_EQ(q.integrator.threads, 2);
    EXPECT_EQ(q.integrator.precision, Precision::Float);
    EXPECT_EQ(timeStep(q), timeStep(p));

    // `run` on the resolved text reads the file again; a changed file is refused.
    const std::string again = s.dir + "/resolved.toml";
    writeFile(again, text);
    const SceneParams r = loadScene(again);
    EXPECT_EQ(r.particles.x, p.particles.x);
    EXPECT_EQ(sceneToToml(r), text);
    std::vector<Atom> other = kAtoms;
    other[1].d = 0.32; // r_max 0.15 -> 0.16
    writeFile(s.data, dataText(other));
    expectMentions(loadError(again), {"resolved.toml", "[packing] r_max", "not the one"});
    EXPECT_NO_THROW(loadScene(s.scene)); // the scene without the derived keys takes the file as it is
}

TEST(PeriodicScene, SetPackingFileIsRelativeToTheWorkingDirectory) {
    const SceneDir s = writeScene("periodic_set");
    const std::string other = s.dir + "/other.data";
    std::vector<Atom> atoms = kAtoms;
    atoms.pop_back();
    writeFile(other, dataText(atoms));
    const SceneParams p = loadScene(s.scene, {parseOverride("packing.file=" + other)});
    EXPECT_EQ(p.packing.n, 2);
    EXPECT_EQ(p.packing_file, other);
    expectMentions(loadError(s.scene, {parseOverride("packing.file=nowhere/x.data")}),
                   {"--set packing.file", "nowhere/x.data", "cannot open"});
}

TEST(PeriodicScene, BadPackingFileIsASceneErrorNamingBoth) {
    const SceneDir s = writeScene("periodic_bad");
    writeFile(s.data, replaced(dataText(kAtoms), "\n2 1 0.29999999999999999", "\n2 1"));
    expectMentions(loadError(s.scene), {"scene.toml: [packing] file = \"pk.data\"", "pk.data:13:", "expected 7 or 10"});
}

TEST(PeriodicScene, RunRefusesABadPackingFileWithExitCode2) {
    const SceneDir s = writeScene("periodic_cli");
    writeFile(s.data, replaced(dataText(kAtoms), "3 atoms", "4 atoms"));
    const auto r = test::runCommand(test::grainscope() + " run " + s.scene + " -o " + s.dir + "/r.h5 --quiet");
    EXPECT_EQ(r.code, 2) << r.output;
    expectMentions(r.output, {"[packing] file", "pk.data", "4 atoms", "3 lines"});
    EXPECT_FALSE(std::filesystem::exists(s.dir + "/r.h5"));
}

TEST(PeriodicScene, ValidationNamesKeyAndValue) {
    const std::string base = kPeriodicScene;
    expectMentions(parseError("[scene]\ntype = \"periodic\"\n[run]\nduration = 1\n"),
                   {"bad.toml", "[packing] file", "missing (required)"});
    expectMentions(parseError(base + "[walls]\nf0 = 1\n"), {"[walls]", "biaxial", "periodic"});
    expectMentions(parseError(base + "[prepare]\nglobal_damping = 1\n"), {"[prepare]", "periodic"});
    expectMentions(parseError(base + "[load]\nalpha = 1\n"), {"[load]", "periodic"});
    expectMentions(parseError(base + "[particles]\nx = [0]\n"), {"[particles]", "free scenes", "[packing] file"});
    expectMentions(parseError(replaced(base, "format = \"lammps\"", "format = \"lammps\"\nv_init = 0.1")),
                   {"[packing] v_init", "biaxial"});
    expectMentions(parseError(replaced(base, "format = \"lammps\"", "format = \"xyz\"")),
                   {"[packing] format", "\"xyz\"", "\"lammps\""});
    expectMentions(parseError(replaced(base, "file = \"pk.data\"", "file = \"\"")), {"[packing] file", "path"});
    expectMentions(parseError(replaced(base, "file = \"pk.data\"", "file = \"a\\nb'''c\"")),
                   {"[packing] file", "control characters"});
    expectMentions(parseError(replaced(base, "steps = 150", "steps = 150\nduration = 1")),
                   {"[run] steps", "duration", "one"});
    expectMentions(parseError(replaced(base, "steps = 150", "steps = 0")), {"[run] steps", "= 0", "1 .. 1e12"});
    expectMentions(parseError(replaced(base, "dt = 1e-3\n", "")), {"[run] steps", "time step", "duration"});
    expectMentions(parseError(replaced(base, "erate_y = -0.003", "erate_y = -10")),
                   {"[deform] erate_y", "= -10", "height would reach 0"});
    expectMentions(parseError(replaced(base, "format = \"lammps\"", "format = \"lammps\"\nn = 3\nlx = 1")),
                   {"[packing] r_min", "missing", "all together"});
    expectMentions(parseError(replaced(base, "threads = 2", "threads = 300")),
                   {"[integrator] threads", "= 300", "0 .. 256"});
    expectMentions(parseError(replaced(base, "precision = \"float\"", "precision = \"half\"")),
                   {"[integrator] precision", "\"half\"", "\"double\", \"float\""});
    expectMentions(parseError("[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\nfile = \"x.data\"\n"),
                   {"[packing] file", "periodic"});
    expectMentions(parseError("[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\n[deform]\nerate_y = 1\n"),
                   {"[deform]", "periodic", "biaxial"});
    expectMentions(parseError("[scene]\ntype = \"free\"\n[particles]\nx = [0]\ny = [0]\nr = [1]\n[run]\nduration = 1\n"
                              "[deform]\nerate_y = 1\n"),
                   {"[deform]", "periodic", "free"});
    expectMentions(parseError("[scene]\ntype = \"torus\"\n"), {"[scene] type", "\"periodic\""});
}

TEST(PeriodicScene, ThreadsAndPrecisionForEveryScene) {
    const SceneParams b = parseScene("[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\n", "b.toml",
                                     {parseOverride("integrator.threads=1"), parseOverride("integrator.precision=float")});
    EXPECT_EQ(b.integrator.threads, 1);
    EXPECT_EQ(b.integrator.precision, Precision::Float);
    const SceneParams q = parseScene(sceneToToml(b), "resolved");
    EXPECT_EQ(q.integrator.threads, 1);
    EXPECT_EQ(q.integrator.precision, Precision::Float);
    const SceneParams d = parseScene("[scene]\ntype = \"biaxial\"\n[packing]\nn = 4\n", "b.toml");
    EXPECT_EQ(d.integrator.threads, 0);
    EXPECT_EQ(d.integrator.precision, Precision::Double);
    // [run] steps in a free scene: duration = steps * dt.
    const SceneParams f = parseScene("[scene]\ntype = \"free\"\n[particles]\nx = [0]\ny = [0]\nr = [0.01]\n"
                                     "[run]\nsteps = 40\n",
                                     "f.toml");
    EXPECT_EQ(f.duration, 40 * timeStep(f));
}

// ---- The box in checkpoints and snapshots ----

State smallState(bool periodic) {
    State s;
    s.particles.resize(3);
    for (Index k = 0; k < 3; ++k) {
        s.particles.x[k] = 0.1 * k;
        s.particles.y[k] = 0.2 * k;
        s.particles.r[k] = 0.01;
        s.particles.mass[k] = 1;
        s.particles.inertia[k] = 1;
        s.particles.id[k] = k;
    }
    s.pairs.x_ref = s.particles.x;
    s.pairs.y_ref = s.particles.y;
    s.protocol.phase = Phase::Free;
    if (periodic) s.box = Box{true, 0.066215806157868262, -0.25, 0.74343286051, 0.7434328605100001};
    return s;
}

TEST(PeriodicCheckpoint, TheBoxRoundTripsBitForBit) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("periodic_checkpoint") + "/c.h5";
    const State s = smallState(true);
    {
        h5::Handle f = h5::createFile(path);
        writeCheckpoint(f, s);
    }
    h5::Handle f = h5::openFile(path, false);
    const State r = readCheckpoint(f);
    EXPECT_TRUE(r.box.periodic);
    EXPECT_EQ(std::memcmp(&r.box.x_lo, &s.box.x_lo, sizeof(Real)), 0);
    EXPECT_EQ(r.box.y_lo, s.box.y_lo);
    EXPECT_EQ(r.box.lx, s.box.lx);
    EXPECT_EQ(r.box.ly, s.box.ly);

    SceneParams periodic;
    periodic.type = SceneType::Periodic;
    periodic.packing.n = 3;
    EXPECT_NO_THROW(checkCheckpointFitsScene(r, periodic, path));
    SceneParams free = periodic;
    free.type = SceneType::Free;
    free.particles.x = {0, 0, 0};
    EXPECT_THROW(checkCheckpointFitsScene(r, free, path), h5::H5Error);
    periodic.packing.n = 4;
    EXPECT_THROW(checkCheckpointFitsScene(r, periodic, path), h5::H5Error);
}

TEST(PeriodicCheckpoint, OldCheckpointsWithoutABoxReadAsNoBox) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("periodic_checkpoint_old") + "/c.h5";
    {
        h5::Handle f = h5::createFile(path);
        writeCheckpoint(f, smallState(true));
        h5::Handle g = h5::openGroup(f, newestCheckpoint(f));
        for (const char* a : {"box_periodic", "box_x_lo", "box_y_lo", "box_lx", "box_ly"}) h5::removeAttr(g, a);
    }
    h5::Handle f = h5::openFile(path, false);
    const State r = readCheckpoint(f);
    EXPECT_FALSE(r.box.periodic);
    EXPECT_EQ(r.box.lx, Box{}.lx);
}

TEST(PeriodicCheckpoint, ABadBoxIsRefused) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("periodic_checkpoint_bad") + "/c.h5";
    State s = smallState(true);
    s.box.ly = -1;
    {
        h5::Handle f = h5::createFile(path);
        writeCheckpoint(f, s);
    }
    h5::Handle f = h5::openFile(path, false);
    try {
        readCheckpoint(f);
        FAIL() << "no error";
    } catch (const h5::H5Error& e) {
        expectMentions(e.what(), {"inconsistent", "periodic box", "ly = -1"});
    }
}

TEST(PeriodicSnapshot, CarriesTheBox) {
    h5::silenceErrors();
    const std::string path = test::scratchDir("periodic_snapshot") + "/s.h5";
    SnapshotData d;
    d.step = 12;
    d.x = {0, 0};
    d.v = {0, 0};
    d.theta = {0};
    d.omega = {0};
    d.r = {0.1};
    d.walls = {0, 1, 0, 1};
    d.periodic = true;
    d.box[0] = 0.25, d.box[1] = -0.5, d.box[2] = 0.75, d.box[3] = 0.5;
    SnapshotData old = d;
    old.step = 13;
    old.periodic = false;
    {
        h5::Handle f = h5::createFile(path);
        h5::Handle g = h5::openOrCreateGroup(f, "snapshots");
        writeSnapshotData(g, d);
        writeSnapshotData(g, old);
    }
    h5::Handle f = h5::openFile(path, false);
    const SnapshotData r = readSnapshotData(h5::openGroup(f, "snapshots/" + snapshotName(12)));
    EXPECT_TRUE(r.periodic);
    EXPECT_EQ(r.box[0], 0.25);
    EXPECT_EQ(r.box[1], -0.5);
    EXPECT_EQ(r.box[2], 0.75);
    EXPECT_EQ(r.box[3], 0.5);
    EXPECT_FALSE(h5::exists(f, "snapshots/" + snapshotName(13) + "/box"));
    const SnapshotData o = readSnapshotData(h5::openGroup(f, "snapshots/" + snapshotName(13)));
    EXPECT_FALSE(o.periodic);
}

// `info` on the run file of a periodic scene: a free run's file given a periodic /scene
// and a box in its checkpoint (the engine's periodic kernel is not needed for the reader).
TEST(PeriodicInfo, SummarisesWithoutWallQuantities) {
    h5::silenceErrors();
    const std::string dir = test::scratchDir("periodic_info");
    const std::string file = dir + "/r.h5";
    const auto r = test::runCommand(test::grainscope() + " run " + test::sourceDir() +
                                    "/scenes/pair_head_on.toml -o " + file + " --quiet");
    ASSERT_EQ(r.code, 0) << r.output;
    writeFile(dir + "/pk.data", dataText({{1, 0.02, 1.0, 0.0}, {2, 0.02, 1.5, 0.0}}));
    // These disks are lighter than kAtoms': dt = 1e-3 would be beyond their contact's
    // stability limit (refused by the scene reader, docs/stability.md).
    writeFile(dir + "/scene.toml", replaced(kPeriodicScene, "dt = 1e-3", "dt = 1e-4"));
    const std::string text = sceneToToml(loadScene(dir + "/scene.toml"));
    {
        h5::Handle f = h5::openFile(file, true);
        h5::remove(f, "scene");
        h5::writeString(f, "scene", text);
        h5::setAttr(f, "scene_fnv1a", static_cast<std::int64_t>(fnv1a(text)));
        h5::Handle g = h5::openGroup(f, newestCheckpoint(f));
        h5::setAttr(g, "box_periodic", std::int64_t(1));
        h5::setAttr(g, "box_lx", 2.0);
        h5::setAttr(g, "box_ly", 1.75);
    }
    const std::string summary = runSummary(file, false);
    expectMentions(summary, {"periodic", "N = 2", "periodic box at the checkpoint = 2 x 1.75", "erate_y = -0.003",
                             "steps run"});
    EXPECT_EQ(summary.find("f/f0"), std::string::npos) << summary;
    EXPECT_EQ(summary.find("preparation"), std::string::npos) << summary;
    const std::string json = runSummary(file, true);
    expectMentions(json, {"\"type\": \"periodic\"", "\"n\": 2", "\"box_ly\": 1.75"});
    // resume checks the checkpoint against the scene: the box matches, the number of disks too.
    h5::Handle f = h5::openFile(file, false);
    State st = readCheckpoint(f);
    EXPECT_TRUE(st.box.periodic);
    EXPECT_NO_THROW(checkCheckpointFitsScene(st, parseScene(readSceneText(f, file), "s"), file));
}

} // namespace
} // namespace gs
