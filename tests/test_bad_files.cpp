// Readers against bad run files: truncated at many offsets, single bytes flipped, wrong
// dataset types, missing groups, inconsistent checkpoints, files that are not run files.
// Every reader (info, resume) must exit 2 with a message that names the problem, or read the
// file correctly (a flip in bytes the reader does not use); never crash, never abort inside
// HDF5, never print HDF5's own error stack.
#include "runfile/checkpoint.h"
#include "runfile/h5.h"
#include "helpers.h"
#include "run_compare.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace gs {
namespace {

namespace fs = std::filesystem;

const std::string kGs = test::grainscope();
const std::string kScene = test::sourceDir() +
                           "/scenes/biaxial_tiny.toml --set prepare.global_damping_time=0.3 "
                           "--set prepare.particle_damping_time=0.3 --set load.max_time=0.6 "
                           "--set output.snapshot_interval=0.3";

std::string readAll(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeAll(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

class BadFiles : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        h5::silenceErrors();
        dir_ = new std::string(test::scratchDir("bad_files"));
        // Stopped by --until so that resume has something to continue (and refuses only bad files).
        const auto r = test::runCommand(kGs + " run " + kScene + " -o " + good() + " --quiet --until 0.9");
        ASSERT_EQ(r.code, 0) << r.output;
        bytes_ = new std::string(readAll(good()));
    }
    static void TearDownTestSuite() {
        delete dir_;
        delete bytes_;
    }
    static std::string good() { return *dir_ + "/good.h5"; }
    // The good file resumed to t = 0.95, made once.
    static std::string resumedGood() {
        const std::string path = *dir_ + "/good_resumed.h5";
        if (!fs::exists(path)) {
            fs::copy_file(good(), path);
            EXPECT_EQ(test::runCommand(kGs + " resume " + path + " --quiet --until 0.95").code, 0);
        }
        return path;
    }
    static std::string* dir_;
    static std::string* bytes_;
};
std::string* BadFiles::dir_ = nullptr;
std::string* BadFiles::bytes_ = nullptr;

// Runs a reader; checks that it either succeeded or refused cleanly. Returns what it printed
// and its exit code (readerOutcome: the code).
test::CommandResult readerRun(const std::string& cmd, const std::string& file, const std::string& what) {
    auto r = test::runCommand(cmd);
    EXPECT_TRUE(r.code == 0 || r.code == 2) << what << ": exit " << r.code << "\n" << r.output;
    EXPECT_EQ(r.output.find("HDF5-DIAG"), std::string::npos) << what << ": HDF5's error stack leaked\n" << r.output;
    if (r.code == 2) {
        EXPECT_NE(r.output.find(file), std::string::npos) << what << ": the message does not name the file\n"
                                                          << r.output;
        EXPECT_NE(r.output.find("grainscope: "), std::string::npos) << what << ": no message\n" << r.output;
    }
    return r;
}

int readerOutcome(const std::string& cmd, const std::string& file, const std::string& what) {
    return readerRun(cmd, file, what).code;
}

TEST_F(BadFiles, TruncatedAtManyOffsetsIsRefusedByEveryReader) {
    const std::size_t size = bytes_->size();
    std::vector<std::size_t> cuts = {0, 1, 7, 8, 9, 48, 100, 511, 512, 2048, size / 2, size - 4096, size - 1};
    for (int k = 1; k < 24; ++k) cuts.push_back(size * k / 24);
    const std::string file = *dir_ + "/cut.h5";
    int refused = 0;
    for (std::size_t cut : cuts) {
        writeAll(file, bytes_->substr(0, cut));
        const std::string what = fmt::format("cut at {} of {}", cut, size);
        const int info = readerOutcome(kGs + " info " + file, file, what + " (info)");
        writeAll(file, bytes_->substr(0, cut)); // resume may not change a file it refuses, but be sure
        const int resume = readerOutcome(kGs + " resume " + file + " --quiet --until 0.95", file, what + " (resume)");
        EXPECT_EQ(info, 2) << what;
        EXPECT_EQ(resume, 2) << what;
        refused += info == 2 && resume == 2;
    }
    std::printf("truncation sweep: %zu cuts, %d refused by info and resume\n", cuts.size(), refused);
    writeAll(file, bytes_->substr(0, 300));
    const auto r = test::runCommand(kGs + " info " + file);
    EXPECT_NE(r.output.find("truncated"), std::string::npos) << r.output;
}

TEST_F(BadFiles, FlippedBytesAreRefusedOrReadCorrectly) {
    const std::size_t size = bytes_->size();
    const std::string file = *dir_ + "/flip.h5";
    const auto good_info = test::runCommand(kGs + " info " + good() + " --json");
    ASSERT_EQ(good_info.code, 0);
    int refused_info = 0, refused_verify = 0, refused_resume = 0, carried = 0, flips = 0;
    const char* env = std::getenv("GS_FLIPS"); // the long sweep of the closing note: more flips
    const std::size_t total = env ? std::max(60, std::atoi(env)) : 160;
    for (std::size_t k = 0; k < total; ++k) {
        // Dense at the start (user block, superblock, root group), then spread over the file.
        const std::size_t at = k < 40 ? k * 3 : 120 + (size - 121) * (k - 40) / (total - 40);
        std::string b = *bytes_;
        b[at] = static_cast<char>(b[at] ^ 0x5a);
        writeAll(file, b);
        const std::string what = fmt::format("byte {} of {} flipped", at, size);
        const auto r = readerRun(kGs + " info " + file + " --json", file, what + " (info)");
        const int info = r.code;
        // info either refuses or prints what the good file gives (the flip was in bytes it
        // does not read): a flip must never change the numbers silently.
        if (info == 0) {
            std::string out = r.output, ref = good_info.output;
            out.erase(0, out.find("\"scene\""));
            ref.erase(0, ref.find("\"scene\""));
            EXPECT_EQ(out, ref) << what;
        }
        const auto v = readerRun(kGs + " info --verify " + file, file, what + " (info --verify)");
        const int verify = v.code;
        EXPECT_TRUE(verify == 2 || info == 0) << what << ": info refused, info --verify did not";
        // The verdict comes first: "verified: ..." or "damaged: <object>: <what>", or the
        // refusal of a file it cannot open at all (then there is no summary either).
        const std::string first = v.output.substr(0, v.output.find('\n'));
        if (verify == 0)
            EXPECT_EQ(first, "verified: every dataset and checksum read back") << what;
        else
            EXPECT_TRUE(first.rfind("damaged: /", 0) == 0 || first.rfind("grainscope: ", 0) == 0)
                << what << ": the verdict is not the first line\n" << v.output;
        writeAll(file, b);
        const int resume = readerOutcome(kGs + " resume " + file + " --quiet --until 0.95", file, what + " (resume)");
        // A resume that accepted the flipped file gives what the good file gives, but for
        // damage it did not read (resume leaves earlier snapshots alone), which still fails
        // its checksum for any reader.
        if (resume == 0) {
            const auto diffs = test::runFileDifferences(resumedGood(), file);
            if (!diffs.empty()) {
                ++carried;
                EXPECT_EQ(test::runCommand(kGs + " info --verify " + file).code, 2)
                    << what << ": resumed silently into different data: " << diffs.front();
            }
        }
        ++flips;
        refused_info += info == 2;
        refused_verify += verify == 2;
        refused_resume += resume == 2;
    }
    std::printf("byte-flip sweep: %d flips, refused by info %d, by info --verify %d, by resume %d; %d resumed with "
                "the damage left in a snapshot, where --verify still finds it; the rest read exactly as the good file\n",
                flips, refused_info, refused_verify, refused_resume, carried);
}

// A byte flipped inside a snapshot's compressed data: info --verify says first which dataset
// is damaged and why, in words (the chunk's Fletcher-32 checksum, checked before zlib reads
// it), then the summary (the rest of the file is fine), and exits 2; reading that snapshot
// (render) names it too. The good file's verdict is "verified".
TEST_F(BadFiles, AFlipInsideCompressedSnapshotDataIsNamedFirstByVerify) {
    const auto ok = test::runCommand(kGs + " info --verify " + good());
    ASSERT_EQ(ok.code, 0) << ok.output;
    EXPECT_EQ(ok.output.rfind("verified: every dataset and checksum read back\n" + good() + " (", 0), 0u) << ok.output;

    // The chunk of x of the third snapshot: its address (relative to the HDF5 part, which
    // begins after the 512-byte user block) and stored size.
    std::string name;
    haddr_t addr = 0;
    hsize_t size = 0;
    {
        h5::Handle f = h5::openFile(good(), false);
        h5::Handle snaps = h5::openGroup(f, "snapshots");
        const auto names = h5::children(snaps);
        ASSERT_GE(names.size(), 3u);
        name = names[2];
        h5::Handle x(H5Dopen2(snaps, (name + "/x").c_str(), H5P_DEFAULT));
        h5::Handle dcpl(H5Dget_create_plist(x));
        ASSERT_EQ(H5Pget_nfilters(dcpl), 3) << "shuffle, deflate, Fletcher-32";
        hsize_t offset[2] = {0, 0};
        unsigned mask = 0;
        ASSERT_GE(H5Dget_chunk_info_by_coord(x, offset, &mask, &addr, &size), 0);
        hsize_t base = 0;
        h5::Handle fcpl(H5Fget_create_plist(f));
        ASSERT_GE(H5Pget_userblock(fcpl, &base), 0);
        addr += base;
        ASSERT_GT(size, 16u);
        ASSERT_LT(addr + size, bytes_->size());
    }
    const std::string file = *dir_ + "/flip_snapshot.h5";
    for (const hsize_t at : {hsize_t(0), size / 2, size - 1}) { // zlib's header, the data, the checksum
        std::string b = *bytes_;
        b[addr + at] = static_cast<char>(b[addr + at] ^ 0x5a);
        writeAll(file, b);
        const std::string what = fmt::format("byte {} of the chunk of /snapshots/{}/x flipped", at, name);
        const auto r = readerRun(kGs + " info --verify " + file, file, what);
        EXPECT_EQ(r.code, 2) << what << "\n" << r.output;
        const std::string verdict = "damaged: /snapshots/" + name +
                                    "/x: its values cannot be read (the stored bytes fail their Fletcher-32 checksum)";
        EXPECT_EQ(r.output.rfind(verdict + "\n" + file + " (", 0), 0u) << what << "\n" << r.output;
        EXPECT_EQ(r.output.find("HDF5:"), std::string::npos) << what << ": the HDF5 layer's words\n" << r.output;
        const auto j = test::runCommand(kGs + " info --verify --json " + file);
        EXPECT_EQ(j.code, 2);
        EXPECT_NE(j.output.find("\"verify\": {\"damaged\": true, \"object\": \"/snapshots/" + name + "/x\""),
                  std::string::npos)
            << j.output;
        const auto render = readerRun(kGs + " render " + file + " --view ke --step " + name + " -o " + *dir_ + "/f.png",
                                      file, what + " (render)");
        EXPECT_EQ(render.code, 2) << render.output;
        EXPECT_NE(render.output.find("the stored bytes fail their Fletcher-32 checksum"), std::string::npos)
            << render.output;
    }
}

// Copies the good file and changes it through HDF5.
template <class F>
std::string variant(const std::string& dir, const std::string& name, const std::string& good, F&& change) {
    const std::string path = dir + "/" + name + ".h5";
    fs::copy_file(good, path, fs::copy_options::overwrite_existing);
    h5::Handle f = h5::openFile(path, true);
    change(f.get());
    return path;
}

TEST_F(BadFiles, WrongTypesMissingGroupsAndInconsistentCheckpointsAreNamed) {
    struct Case {
        std::string path, info_says, resume_says; // "" = that reader reads it fine
    };
    std::vector<Case> cases;
    const std::string& d = *dir_;
    cases.push_back({variant(d, "no_scene", good(), [](hid_t f) { h5::remove(f, "scene"); }),
                     "not a grainscope run file: /scene missing", "not a grainscope run file: /scene missing"});
    cases.push_back({variant(d, "no_series", good(), [](hid_t f) { h5::remove(f, "series"); }),
                     "not a grainscope run file: /series missing", "not a grainscope run file: /series missing"});
    cases.push_back({variant(d, "no_column", good(), [](hid_t f) { h5::remove(f, "series/ekin"); }),
                     "/series/ekin missing", "/series/ekin"});
    cases.push_back({variant(d, "int_t", good(),
                             [](hid_t f) {
                                 const auto t = h5::readDoubles(f, "series/t");
                                 h5::remove(f, "series/t");
                                 h5::writeInts(f, "series/t", std::vector<std::int64_t>(t.size(), 1));
                             }),
                     "series/t has the wrong type: expected float64, found integers", "/series/t"});
    cases.push_back({variant(d, "scene_number", good(),
                             [](hid_t f) {
                                 h5::remove(f, "scene");
                                 h5::writeDoubles(f, "scene", {1.0, 2.0});
                             }),
                     "scene has the wrong type: expected a string", "scene has the wrong type: expected a string"});
    cases.push_back({variant(d, "scene_edited", good(),
                             [](hid_t f) {
                                 std::string s = h5::readString(f, "scene");
                                 s.replace(s.find("n = 256"), 7, "n = 257");
                                 h5::writeString(f, "scene", s);
                             }),
                     "/scene does not match its checksum", "/scene does not match its checksum"});
    cases.push_back({variant(d, "no_checkpoint", good(), [](hid_t f) { h5::remove(f, "checkpoint"); }), "",
                     "holds no complete checkpoint"});
    cases.push_back({variant(d, "old_layout", good(),
                             [](hid_t f) { // grainscope before two slots: datasets right in /checkpoint
                                 h5::remove(f, "checkpoint");
                                 h5::Handle g = h5::openOrCreateGroup(f, "checkpoint");
                                 h5::setAttr(g, "complete", std::int64_t(1));
                                 h5::writeDoubles(g, "x", {0.1, 0.2});
                             }),
                     "", "the layout of grainscope before two-slot checkpoints"});
    cases.push_back({variant(d, "torn_checkpoint", good(),
                             [](hid_t f) {
                                 for (const char* s : {"checkpoint/a", "checkpoint/b"})
                                     if (h5::exists(f, s)) h5::setAttr(h5::openGroup(f, s), "complete", std::int64_t(0));
                             }),
                     "", "holds no complete checkpoint"});
    cases.push_back({variant(d, "short_x", good(),
                             [](hid_t f) {
                                 const std::string slot = newestCheckpoint(f);
                                 h5::writeDoubles(f, slot + "/x", std::vector<double>(10, 0.5));
                             }),
                     "", "/x has 10 values, but"});
    cases.push_back({variant(d, "bad_pair", good(),
                             [](hid_t f) {
                                 const std::string slot = newestCheckpoint(f);
                                 auto j = h5::readInts(f, slot + "/pair_j");
                                 j[0] = 99999;
                                 h5::writeInts(f, slot + "/pair_j", j);
                             }),
                     "", "is inconsistent: pair 0 joins slots"});
    cases.push_back({variant(d, "bad_ids", good(),
                             [](hid_t f) {
                                 const std::string slot = newestCheckpoint(f);
                                 auto id = h5::readInts(f, slot + "/id");
                                 id[1] = id[0];
                                 h5::writeInts(f, slot + "/id", id);
                             }),
                     "", "id is not a permutation"});
    const std::string text = d + "/text.h5";
    writeAll(text, "[scene]\ntype = \"biaxial\"\n");
    cases.push_back({text, "not a grainscope run file: it is not an HDF5 file",
                     "not a grainscope run file: it is not an HDF5 file"});
    const std::string empty = d + "/empty.h5";
    writeAll(empty, "");
    cases.push_back({empty, "is empty (0 bytes), not an HDF5 file", "is empty (0 bytes), not an HDF5 file"});
    const std::string folder = d + "/folder.h5";
    fs::create_directories(folder);
    cases.push_back({folder, "is a directory", "is a directory"});
    cases.push_back({d + "/missing.h5", "does not exist", "does not exist"});

    for (const Case& c : cases) {
        const auto info = test::runCommand(kGs + " info " + c.path);
        const auto resume = test::runCommand(kGs + " resume " + c.path + " --quiet --until 0.95");
        std::printf("%s\n  info:   %s  resume: %s", fs::path(c.path).filename().c_str(),
                    info.output.substr(0, info.output.find('\n') + 1).c_str(), resume.output.c_str());
        if (c.info_says.empty()) {
            EXPECT_EQ(info.code, 0) << c.path << "\n" << info.output;
        } else {
            EXPECT_EQ(info.code, 2) << c.path << "\n" << info.output;
            EXPECT_NE(info.output.find(c.info_says), std::string::npos) << c.path << "\n" << info.output;
        }
        EXPECT_EQ(resume.code, 2) << c.path << "\n" << resume.output;
        EXPECT_NE(resume.output.find(c.resume_says), std::string::npos) << c.path << "\n" << resume.output;
        for (const auto* out : {&info.output, &resume.output})
            EXPECT_EQ(out->find("HDF5-DIAG"), std::string::npos) << *out;
    }
}

} // namespace
} // namespace gs
