// A thin layer over the HDF5 C API: owned handles, typed reads and writes, and an
// extendible time series. Errors come back as H5Error naming the object.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gs::h5 {

class H5Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Owns an hid_t and closes it with the right H5?close.
class Handle {
public:
    Handle() = default;
    explicit Handle(hid_t id) : id_(id) {}
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
    Handle& operator=(Handle&& o) noexcept;
    ~Handle() { reset(); }
    hid_t get() const { return id_; }
    operator hid_t() const { return id_; }
    bool valid() const { return id_ >= 0; }
    void reset();

private:
    hid_t id_ = -1;
};

void silenceErrors(); // HDF5 prints its own error stacks otherwise

Handle createFile(const std::string& path);   // truncates
Handle openFile(const std::string& path, bool writable);
Handle openOrCreateGroup(hid_t loc, const std::string& name);
Handle openGroup(hid_t loc, const std::string& name);
bool exists(hid_t loc, const std::string& path); // path may have several components
void remove(hid_t loc, const std::string& name);

void setAttr(hid_t obj, const std::string& name, double v);
void setAttr(hid_t obj, const std::string& name, std::int64_t v);
void setAttr(hid_t obj, const std::string& name, const std::string& v);
double getAttrDouble(hid_t obj, const std::string& name);
std::int64_t getAttrInt(hid_t obj, const std::string& name);
std::string getAttrString(hid_t obj, const std::string& name);
bool hasAttr(hid_t obj, const std::string& name);

// Writes (creating or resizing) a chunked, extendible dataset of shape {rows, cols}
// (cols = 0: one-dimensional). Used for snapshots and the checkpoint.
void writeDoubles(hid_t loc, const std::string& name, const std::vector<double>& data, std::size_t cols = 0);
void writeInts(hid_t loc, const std::string& name, const std::vector<std::int64_t>& data, std::size_t cols = 0);
void writeString(hid_t loc, const std::string& name, const std::string& text);

std::vector<double> readDoubles(hid_t loc, const std::string& name);
std::vector<std::int64_t> readInts(hid_t loc, const std::string& name);
std::string readString(hid_t loc, const std::string& name);

// /series: one extendible float64 dataset per column, all of equal length.
class Series {
public:
    // Opens the columns under `group`, creating missing ones; an existing series
    // must have exactly these columns and equal lengths.
    Series(hid_t group, const std::vector<std::string>& names);
    void append(const std::vector<double>& row);
    std::size_t rows() const { return rows_; }

private:
    std::vector<Handle> sets_;
    std::vector<std::string> names_;
    std::size_t rows_ = 0;
};

} // namespace gs::h5
