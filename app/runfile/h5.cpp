#include "h5.h"

#include "h5_journal.h"

#include <fmt/format.h>

#include <type_traits>

namespace gs::h5 {

namespace {

[[noreturn]] void fail(const std::string& what) {
    bool io = false;
    const std::string cause = errorCause(&io);
    throw H5Error(cause.empty() ? what : what + " (" + cause + ")", io);
}

void check(herr_t e, const std::string& what) {
    if (e < 0) fail("HDF5: " + what);
}

hid_t checkId(hid_t id, const std::string& what) {
    if (id < 0) fail("HDF5: " + what);
    return id;
}

// Chunked datasets carry a Fletcher-32 checksum per chunk: a damaged chunk is an error
// when it is read, not a silently wrong number. Filters run in the order they are set and
// are undone in reverse: the checksum comes last, over the stored (compressed) bytes, so a
// damaged chunk fails its checksum before zlib ever sees it.
Handle chunkedCreatePlist(int rank, const hsize_t* chunk, const std::string& name, Storage storage = Storage::Plain) {
    Handle plist(checkId(H5Pcreate(H5P_DATASET_CREATE), "plist"));
    check(H5Pset_chunk(plist, rank, chunk), "chunk " + name);
    if (storage == Storage::Compressed) {
        check(H5Pset_shuffle(plist), "shuffle filter " + name);
        check(H5Pset_deflate(plist, kDeflateLevel), "deflate filter " + name);
    }
    check(H5Pset_fletcher32(plist), "checksum filter " + name);
    return plist;
}

template <class T>
hid_t memType();
template <>
hid_t memType<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t memType<std::int64_t>() { return H5T_NATIVE_INT64; }

template <class T>
void writeArray(hid_t loc, const std::string& name, const std::vector<T>& data, std::size_t cols, hid_t fileType,
                Storage storage) {
    const int rank = cols ? 2 : 1;
    const hsize_t rows = cols ? data.size() / cols : data.size();
    hsize_t dims[2] = {rows, cols};
    Handle set;
    if (exists(loc, name)) {
        set = Handle(checkId(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open " + name));
        check(H5Dset_extent(set, dims), "resize " + name);
    } else {
        hsize_t maxdims[2] = {H5S_UNLIMITED, cols};
        hsize_t chunk[2] = {std::max<hsize_t>(1, std::min<hsize_t>(rows, 16384)), std::max<hsize_t>(cols, 1)};
        Handle space(checkId(H5Screate_simple(rank, dims, maxdims), "dataspace"));
        Handle plist = chunkedCreatePlist(rank, chunk, name, storage);
        set = Handle(checkId(H5Dcreate2(loc, name.c_str(), fileType, space, H5P_DEFAULT, plist, H5P_DEFAULT),
                             "create " + name));
    }
    if (rows == 0) return;
    check(H5Dwrite(set, memType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + name);
}

const char* typeClassName(H5T_class_t c) {
    switch (c) {
    case H5T_INTEGER: return "integers";
    case H5T_FLOAT: return "floating-point numbers";
    case H5T_STRING: return "a string";
    case H5T_COMPOUND: return "a compound type";
    default: return "another type";
    }
}

template <class T>
std::vector<T> readArray(hid_t loc, const std::string& name) {
    Handle set(checkId(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name));
    Handle type(checkId(H5Dget_type(set), "type " + name));
    const H5T_class_t want = std::is_floating_point_v<T> ? H5T_FLOAT : H5T_INTEGER;
    if (H5Tget_class(type) != want)
        throw H5Error(fmt::format("{} has the wrong type: expected {}, found {}", name,
                                  want == H5T_FLOAT ? "float64" : "int64", typeClassName(H5Tget_class(type))));
    Handle space(checkId(H5Dget_space(set), "space " + name));
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    std::vector<T> out(static_cast<std::size_t>(n));
    if (n > 0 && H5Dread(set, memType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
        // The dataset's whole path (a snapshot's "x" alone names no snapshot), and the cause
        // (taken first: the next call clears HDF5's error stack).
        bool io = false;
        const std::string cause = errorCause(&io);
        char full[512] = {};
        const ssize_t len = H5Iget_name(set, full, sizeof full);
        const std::string what = fmt::format("{} cannot be read", len > 0 ? std::string(full) : name);
        throw H5Error(cause.empty() ? what : what + " (" + cause + ")", io);
    }
    return out;
}

Handle stringType() {
    Handle t(checkId(H5Tcopy(H5T_C_S1), "string type"));
    check(H5Tset_size(t, H5T_VARIABLE), "string size");
    check(H5Tset_cset(t, H5T_CSET_UTF8), "string cset");
    return t;
}

} // namespace

Handle& Handle::operator=(Handle&& o) noexcept {
    if (this != &o) {
        reset();
        id_ = o.id_;
        o.id_ = -1;
    }
    return *this;
}

void Handle::reset() {
    if (id_ < 0) return;
    switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
    }
    id_ = -1;
}

void silenceErrors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

namespace {
herr_t collectError(unsigned n, const H5E_error2_t* e, void* data) {
    auto* out = static_cast<std::vector<std::string>*>(data);
    (void)n;
    if (e->desc) out->emplace_back(e->desc);
    return 0;
}
} // namespace

std::string errorCause(bool* from_system_call) {
    std::vector<std::string> descs; // innermost first
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collectError, &descs);
    if (from_system_call) *from_system_call = false;
    // The filters' own words, said plainly: a chunk whose stored bytes changed (grainscope's
    // checksum is checked before zlib sees them), and zlib refusing a chunk's bytes (in a file
    // whose pipeline puts the checksum first, or none).
    for (const auto& d : descs) {
        if (d.find("Fletcher32 checksum") != std::string::npos) return "the stored bytes fail their Fletcher-32 checksum";
        if (d.find("inflate() failed") != std::string::npos) return "the compressed bytes cannot be decompressed";
    }
    for (const auto& d : descs) { // a system call's own message is the most useful one
        const auto k = d.find("error message = '");
        if (k != std::string::npos) {
            if (from_system_call) *from_system_call = true;
            const auto start = k + 17, end = d.find('\'', start);
            return d.substr(start, end == std::string::npos ? std::string::npos : end - start);
        }
    }
    return descs.empty() ? std::string() : descs.front();
}

namespace {
// Run files use the HDF5 1.10 object formats, whose metadata all carries checksums, the
// journaling driver, and no HDF5 file lock: grainscope takes its own (FileLock) so that
// readers never block a writer.
Handle fileAccessPlist() {
    Handle fapl(checkId(H5Pcreate(H5P_FILE_ACCESS), "file access plist"));
    check(H5Pset_file_locking(fapl, 0, 1), "file locking");
    check(H5Pset_libver_bounds(fapl, H5F_LIBVER_V110, H5F_LIBVER_V110), "file format bounds");
    useJournal(fapl); // every flush one atomic commit (h5_journal.h)
    return fapl;
}
} // namespace

Handle createFile(const std::string& path) {
    Handle fapl = fileAccessPlist();
    Handle fcpl(checkId(H5Pcreate(H5P_FILE_CREATE), "file creation plist"));
    check(H5Pset_userblock(fcpl, 512), "user block"); // the journal's tag lives there (h5_journal.h)
    return Handle(checkId(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl), "cannot create " + path));
}

Handle openFile(const std::string& path, bool writable) {
    Handle fapl = fileAccessPlist();
    const hid_t id = H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl);
    if (id < 0) fail("cannot open " + path + (writable ? " for writing" : ""));
    return Handle(id);
}

void flush(hid_t file) { check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush"); }

bool exists(hid_t loc, const std::string& path) {
    std::size_t pos = 0;
    while (true) {
        const std::size_t next = path.find('/', pos);
        const std::string part = path.substr(0, next);
        if (!part.empty()) {
            const htri_t r = H5Lexists(loc, part.c_str(), H5P_DEFAULT);
            if (r < 0) fail("HDF5: look up " + part); // unreadable is not "missing": the file is damaged
            if (r == 0) return false;
        }
        if (next == std::string::npos) return true;
        pos = next + 1;
    }
}

Handle openOrCreateGroup(hid_t loc, const std::string& name) {
    if (exists(loc, name)) return openGroup(loc, name);
    // Attributes stay in the object header (which carries a checksum) up to 64 of them;
    // HDF5's dense storage beyond its default of 8 keeps values in a heap without one. The
    // same for links (a group's members): dense link storage keeps them in a fractal heap
    // whose blocks have no checksum, and a flipped byte there made HDF5 free a wild pointer
    // while `info --verify` walked the file (BadFiles.FlippedBytes under ASan, 2026-12-25).
    // Compact, they stay in the checksummed object header, up to HDF5's limit of 65535.
    Handle gcpl(checkId(H5Pcreate(H5P_GROUP_CREATE), "group plist"));
    check(H5Pset_attr_phase_change(gcpl, 64, 48), "attribute storage " + name);
    check(H5Pset_link_phase_change(gcpl, 65535, 65534), "link storage " + name);
    return Handle(checkId(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), "create group " + name));
}

Handle openGroup(hid_t loc, const std::string& name) {
    return Handle(checkId(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), "no group " + name));
}

void remove(hid_t loc, const std::string& name) {
    if (exists(loc, name)) check(H5Ldelete(loc, name.c_str(), H5P_DEFAULT), "delete " + name);
}

namespace {
herr_t collectName(hid_t, const char* name, const H5L_info_t*, void* data) {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
}
} // namespace

std::vector<std::string> children(hid_t group) {
    std::vector<std::string> out;
    check(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, nullptr, collectName, &out), "list group");
    return out;
}

void removeAttr(hid_t obj, const std::string& name) {
    if (hasAttr(obj, name)) check(H5Adelete(obj, name.c_str()), "delete attribute " + name);
}

bool hasAttr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

namespace {
template <class T>
void setScalarAttr(hid_t obj, const std::string& name, hid_t type, const T* v) {
    if (hasAttr(obj, name)) H5Adelete(obj, name.c_str());
    Handle space(checkId(H5Screate(H5S_SCALAR), "scalar space"));
    Handle a(checkId(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name));
    check(H5Awrite(a, type, v), "write attribute " + name);
}
} // namespace

void setAttr(hid_t obj, const std::string& name, double v) { setScalarAttr(obj, name, H5T_NATIVE_DOUBLE, &v); }
void setAttr(hid_t obj, const std::string& name, std::int64_t v) { setScalarAttr(obj, name, H5T_NATIVE_INT64, &v); }
void setAttr(hid_t obj, const std::string& name, const std::string& v) {
    Handle t = stringType();
    const char* c = v.c_str();
    setScalarAttr(obj, name, t.get(), &c);
}

double getAttrDouble(hid_t obj, const std::string& name) {
    Handle a(checkId(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "no attribute " + name));
    double v = 0;
    check(H5Aread(a, H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
    return v;
}

std::int64_t getAttrInt(hid_t obj, const std::string& name) {
    Handle a(checkId(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "no attribute " + name));
    std::int64_t v = 0;
    check(H5Aread(a, H5T_NATIVE_INT64, &v), "read attribute " + name);
    return v;
}

std::string getAttrString(hid_t obj, const std::string& name) {
    Handle a(checkId(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "no attribute " + name));
    Handle t = stringType();
    char* c = nullptr;
    check(H5Aread(a, t, &c), "read attribute " + name);
    std::string s = c ? c : "";
    H5free_memory(c);
    return s;
}

void writeDoubles(hid_t loc, const std::string& name, const std::vector<double>& data, std::size_t cols,
                  Storage storage) {
    writeArray(loc, name, data, cols, H5T_IEEE_F64LE, storage);
}

void writeInts(hid_t loc, const std::string& name, const std::vector<std::int64_t>& data, std::size_t cols,
               Storage storage) {
    writeArray(loc, name, data, cols, H5T_STD_I64LE, storage);
}

namespace {
struct SizeWalk {
    StorageSize total;
    std::string bad;
};

bool addDataset(hid_t set, StorageSize& to) {
    Handle type(H5Dget_type(set)), space(H5Dget_space(set));
    if (!type.valid() || !space.valid()) return false;
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n < 0) return false;
    // H5Dget_storage_size answers 0, or the chunks it could count, when a chunk index fails
    // its checksum: only HDF5's error stack tells.
    H5Eclear2(H5E_DEFAULT);
    const hsize_t stored = H5Dget_storage_size(set);
    if (H5Eget_num(H5E_DEFAULT) > 0) return false;
    to.stored += stored;
    to.raw += static_cast<std::uint64_t>(n) * H5Tget_size(type);
    ++to.datasets;
    return true;
}

herr_t sizeOfObject(hid_t loc, const char* name, const H5O_info_t* info, void* data) {
    auto* w = static_cast<SizeWalk*>(data);
    if (info->type != H5O_TYPE_DATASET) return 0;
    Handle set(H5Dopen2(loc, name, H5P_DEFAULT));
    if (!set.valid() || !addDataset(set, w->total)) {
        w->bad = name;
        return 1; // stops the walk
    }
    return 0;
}
} // namespace

StorageSize storageSize(hid_t loc, const std::string& path) {
    Handle obj(checkId(H5Oopen(loc, path.c_str(), H5P_DEFAULT), "open " + path));
    H5O_info_t info;
    check(H5Oget_info2(obj, &info, H5O_INFO_BASIC), "look at " + path);
    SizeWalk w;
    if (info.type == H5O_TYPE_DATASET) {
        if (!addDataset(obj, w.total)) fail("HDF5: the size of " + path);
        return w.total;
    }
    const herr_t r = H5Ovisit2(obj, H5_INDEX_NAME, H5_ITER_INC, sizeOfObject, &w, H5O_INFO_BASIC);
    if (!w.bad.empty()) fail("HDF5: the size of " + path + "/" + w.bad);
    if (r < 0) fail("HDF5: walk " + path);
    return w.total;
}

void writeString(hid_t loc, const std::string& name, const std::string& text) {
    remove(loc, name);
    Handle t = stringType();
    Handle space(checkId(H5Screate(H5S_SCALAR), "scalar space"));
    Handle set(checkId(H5Dcreate2(loc, name.c_str(), t, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create " + name));
    const char* c = text.c_str();
    check(H5Dwrite(set, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &c), "write " + name);
}

void writeStrings(hid_t loc, const std::string& name, const std::vector<std::string>& texts) {
    remove(loc, name);
    Handle t = stringType();
    hsize_t dims[1] = {texts.size()};
    Handle space(checkId(H5Screate_simple(1, dims, nullptr), "space " + name));
    Handle set(checkId(H5Dcreate2(loc, name.c_str(), t, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create " + name));
    std::vector<const char*> c;
    for (const auto& s : texts) c.push_back(s.c_str());
    if (!c.empty()) check(H5Dwrite(set, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.data()), "write " + name);
}

std::vector<std::string> readStrings(hid_t loc, const std::string& name) {
    Handle set(checkId(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name));
    Handle space(checkId(H5Dget_space(set), "space " + name));
    {
        Handle type(checkId(H5Dget_type(set), "type " + name));
        if (H5Tget_class(type) != H5T_STRING || !H5Tis_variable_str(type) || H5Sget_simple_extent_ndims(space) != 1)
            throw H5Error(fmt::format("{} has the wrong type: expected a list of strings", name));
    }
    hsize_t n = 0;
    H5Sget_simple_extent_dims(space, &n, nullptr);
    std::vector<char*> c(n, nullptr);
    Handle t = stringType();
    if (n) check(H5Dread(set, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.data()), "read " + name);
    std::vector<std::string> out;
    for (char* p : c) {
        out.emplace_back(p ? p : "");
        H5free_memory(p);
    }
    return out;
}

std::vector<double> readDoubles(hid_t loc, const std::string& name) { return readArray<double>(loc, name); }
std::vector<std::int64_t> readInts(hid_t loc, const std::string& name) { return readArray<std::int64_t>(loc, name); }

std::string readString(hid_t loc, const std::string& name) {
    Handle set(checkId(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name));
    {
        Handle type(checkId(H5Dget_type(set), "type " + name));
        if (H5Tget_class(type) != H5T_STRING || !H5Tis_variable_str(type))
            throw H5Error(fmt::format("{} has the wrong type: expected a string, found {}", name,
                                      typeClassName(H5Tget_class(type))));
        Handle space(checkId(H5Dget_space(set), "space " + name));
        if (H5Sget_simple_extent_type(space) != H5S_SCALAR)
            throw H5Error(fmt::format("{} has the wrong shape: expected one string", name));
    }
    Handle t = stringType();
    char* c = nullptr;
    check(H5Dread(set, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &c), "read " + name);
    std::string s = c ? c : "";
    H5free_memory(c);
    return s;
}

Series::Series(hid_t group, const std::vector<std::string>& names, std::size_t cut_to) : names_(names) {
    bool first = true;
    for (const auto& name : names) {
        if (exists(group, name)) {
            sets_.emplace_back(checkId(H5Dopen2(group, name.c_str(), H5P_DEFAULT), "open series " + name));
        } else {
            hsize_t dims[1] = {0}, maxdims[1] = {H5S_UNLIMITED}, chunk[1] = {kSeriesChunk};
            Handle space(checkId(H5Screate_simple(1, dims, maxdims), "dataspace"));
            Handle plist = chunkedCreatePlist(1, chunk, name);
            sets_.emplace_back(checkId(
                H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, plist, H5P_DEFAULT), "create series " + name));
        }
        Handle space(checkId(H5Dget_space(sets_.back()), "space"));
        const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
        if (cut_to != kKeepRows) {
            // A kill can leave columns one row apart; all of them hold at least the rows
            // of the checkpoint, and those rows are final.
            if (n < cut_to)
                throw H5Error(fmt::format("/series/{} has {} rows, fewer than the {} its checkpoint recorded", name, n,
                                          cut_to));
            if (n > cut_to) {
                hsize_t dims[1] = {cut_to};
                check(H5Dset_extent(sets_.back(), dims), "cut series " + name);
            }
            rows_ = cut_to;
        } else if (first) {
            rows_ = n;
        } else if (n != rows_) {
            throw H5Error(fmt::format("/series/{} has {} rows, but /series/{} has {}", name, n, names.front(), rows_));
        }
        first = false;
    }
}

void Series::append(const std::vector<double>& row) {
    if (row.size() != sets_.size()) throw H5Error("HDF5: series row of the wrong width");
    hsize_t dims[1] = {rows_ + 1}, start[1] = {rows_}, count[1] = {1};
    Handle mem(checkId(H5Screate_simple(1, count, nullptr), "memspace"));
    for (std::size_t k = 0; k < sets_.size(); ++k) {
        check(H5Dset_extent(sets_[k], dims), "extend series " + names_[k]);
        Handle space(checkId(H5Dget_space(sets_[k]), "space"));
        check(H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr), "select");
        check(H5Dwrite(sets_[k], H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &row[k]), "append " + names_[k]);
    }
    ++rows_;
}

} // namespace gs::h5
