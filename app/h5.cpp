#include "h5.h"

#include <fmt/format.h>

namespace gs::h5 {

namespace {

void check(herr_t e, const std::string& what) {
    if (e < 0) throw H5Error("HDF5: " + what);
}

hid_t checkId(hid_t id, const std::string& what) {
    if (id < 0) throw H5Error("HDF5: " + what);
    return id;
}

template <class T>
hid_t memType();
template <>
hid_t memType<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t memType<std::int64_t>() { return H5T_NATIVE_INT64; }

template <class T>
void writeArray(hid_t loc, const std::string& name, const std::vector<T>& data, std::size_t cols, hid_t fileType) {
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
        Handle plist(checkId(H5Pcreate(H5P_DATASET_CREATE), "plist"));
        check(H5Pset_chunk(plist, rank, chunk), "chunk " + name);
        set = Handle(checkId(H5Dcreate2(loc, name.c_str(), fileType, space, H5P_DEFAULT, plist, H5P_DEFAULT),
                             "create " + name));
    }
    if (rows == 0) return;
    check(H5Dwrite(set, memType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + name);
}

template <class T>
std::vector<T> readArray(hid_t loc, const std::string& name) {
    Handle set(checkId(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name));
    Handle space(checkId(H5Dget_space(set), "space " + name));
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    std::vector<T> out(static_cast<std::size_t>(n));
    if (n > 0) check(H5Dread(set, memType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + name);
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

Handle createFile(const std::string& path) {
    return Handle(checkId(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "cannot create " + path));
}

Handle openFile(const std::string& path, bool writable) {
    // Read-only opens skip HDF5's file lock, so that `info` (or a test) can read the rows a
    // running grainscope has flushed; writers keep the lock (one writer at a time).
    Handle fapl(checkId(H5Pcreate(H5P_FILE_ACCESS), "file access plist"));
    if (!writable) check(H5Pset_file_locking(fapl, 0, 1), "file locking");
    const hid_t id = H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl);
    if (id < 0)
        throw H5Error("cannot open " + path +
                      (writable ? " for writing (not an HDF5 file, or another grainscope is writing it)"
                                : " (not an HDF5 file, or not readable)"));
    return Handle(id);
}

bool exists(hid_t loc, const std::string& path) {
    std::size_t pos = 0;
    while (true) {
        const std::size_t next = path.find('/', pos);
        const std::string part = path.substr(0, next);
        if (!part.empty() && H5Lexists(loc, part.c_str(), H5P_DEFAULT) <= 0) return false;
        if (next == std::string::npos) return true;
        pos = next + 1;
    }
}

Handle openOrCreateGroup(hid_t loc, const std::string& name) {
    if (exists(loc, name)) return openGroup(loc, name);
    return Handle(checkId(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name));
}

Handle openGroup(hid_t loc, const std::string& name) {
    return Handle(checkId(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), "no group " + name));
}

void remove(hid_t loc, const std::string& name) {
    if (exists(loc, name)) check(H5Ldelete(loc, name.c_str(), H5P_DEFAULT), "delete " + name);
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

void writeDoubles(hid_t loc, const std::string& name, const std::vector<double>& data, std::size_t cols) {
    writeArray(loc, name, data, cols, H5T_IEEE_F64LE);
}

void writeInts(hid_t loc, const std::string& name, const std::vector<std::int64_t>& data, std::size_t cols) {
    writeArray(loc, name, data, cols, H5T_STD_I64LE);
}

void writeString(hid_t loc, const std::string& name, const std::string& text) {
    remove(loc, name);
    Handle t = stringType();
    Handle space(checkId(H5Screate(H5S_SCALAR), "scalar space"));
    Handle set(checkId(H5Dcreate2(loc, name.c_str(), t, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create " + name));
    const char* c = text.c_str();
    check(H5Dwrite(set, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &c), "write " + name);
}

std::vector<double> readDoubles(hid_t loc, const std::string& name) { return readArray<double>(loc, name); }
std::vector<std::int64_t> readInts(hid_t loc, const std::string& name) { return readArray<std::int64_t>(loc, name); }

std::string readString(hid_t loc, const std::string& name) {
    Handle set(checkId(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name));
    Handle t = stringType();
    char* c = nullptr;
    check(H5Dread(set, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &c), "read " + name);
    std::string s = c ? c : "";
    H5free_memory(c);
    return s;
}

Series::Series(hid_t group, const std::vector<std::string>& names) : names_(names) {
    bool first = true;
    for (const auto& name : names) {
        if (exists(group, name)) {
            sets_.emplace_back(checkId(H5Dopen2(group, name.c_str(), H5P_DEFAULT), "open series " + name));
        } else {
            hsize_t dims[1] = {0}, maxdims[1] = {H5S_UNLIMITED}, chunk[1] = {1024};
            Handle space(checkId(H5Screate_simple(1, dims, maxdims), "dataspace"));
            Handle plist(checkId(H5Pcreate(H5P_DATASET_CREATE), "plist"));
            check(H5Pset_chunk(plist, 1, chunk), "chunk");
            sets_.emplace_back(checkId(
                H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, plist, H5P_DEFAULT), "create series " + name));
        }
        Handle space(checkId(H5Dget_space(sets_.back()), "space"));
        const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
        if (first) rows_ = n;
        else if (n != rows_) throw H5Error(fmt::format("HDF5: /series/{} has {} rows, expected {}", name, n, rows_));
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
