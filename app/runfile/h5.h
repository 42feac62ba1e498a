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
    // io: a system call failed (a full disk, an I/O error), not the file's content.
    explicit H5Error(const std::string& what, bool io = false) : std::runtime_error(what), io_(io) {}
    bool ioError() const { return io_; }

private:
    bool io_ = false;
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
// The most useful line of HDF5's current error stack (a system call's message such as
// "No space left on device", or the innermost description); "" when it is empty.
// Every H5Error thrown by this layer carries it in parentheses.
std::string errorCause(bool* from_system_call = nullptr);

Handle createFile(const std::string& path);   // truncates
Handle openFile(const std::string& path, bool writable);
Handle openOrCreateGroup(hid_t loc, const std::string& name);
Handle openGroup(hid_t loc, const std::string& name);
void flush(hid_t file); // everything written so far reaches the file (throws on a write error)
bool exists(hid_t loc, const std::string& path); // path may have several components
void remove(hid_t loc, const std::string& name);
std::vector<std::string> children(hid_t group); // link names, in name order
void removeAttr(hid_t obj, const std::string& name);

void setAttr(hid_t obj, const std::string& name, double v);
void setAttr(hid_t obj, const std::string& name, std::int64_t v);
void setAttr(hid_t obj, const std::string& name, const std::string& v);
double getAttrDouble(hid_t obj, const std::string& name);
std::int64_t getAttrInt(hid_t obj, const std::string& name);
std::string getAttrString(hid_t obj, const std::string& name);
bool hasAttr(hid_t obj, const std::string& name);

// How a chunked dataset is stored. Every chunk carries a Fletcher-32 checksum, the last
// filter of the pipeline, so it covers the bytes as stored. Compressed: HDF5's byte shuffle
// and deflate (zlib, kDeflateLevel) before it, which every HDF5 reader undoes by itself (the
// snapshots: bench/results/2026-12-25-snapshot-compression.txt).
enum class Storage { Plain, Compressed };
inline constexpr unsigned kDeflateLevel = 1;

// Writes (creating or resizing) a chunked, extendible dataset of shape {rows, cols}
// (cols = 0: one-dimensional). Used for snapshots (compressed) and the checkpoint (plain).
// `storage` applies when the dataset is created; a resized one keeps its own.
void writeDoubles(hid_t loc, const std::string& name, const std::vector<double>& data, std::size_t cols = 0,
                  Storage storage = Storage::Plain);
void writeInts(hid_t loc, const std::string& name, const std::vector<std::int64_t>& data, std::size_t cols = 0,
               Storage storage = Storage::Plain);
void writeString(hid_t loc, const std::string& name, const std::string& text);
// A one-dimensional dataset of variable-length strings (h5py reads it as an array of bytes
// objects, pandas/numpy as object arrays).
void writeStrings(hid_t loc, const std::string& name, const std::vector<std::string>& texts);

// What the datasets under `loc` (a group, walked to the bottom; or one dataset) take in the
// file: `stored` the bytes of their chunks (H5Dget_storage_size: compressed where they are),
// `raw` the bytes of their values uncompressed (elements x the size of the stored type).
// Metadata (object headers, chunk indexes) is in neither. Throws naming the first object
// that cannot be opened.
struct StorageSize {
    std::uint64_t stored = 0, raw = 0;
    std::size_t datasets = 0;
    StorageSize& operator+=(const StorageSize& o) {
        stored += o.stored;
        raw += o.raw;
        datasets += o.datasets;
        return *this;
    }
};
StorageSize storageSize(hid_t loc, const std::string& path);

std::vector<double> readDoubles(hid_t loc, const std::string& name);
std::vector<std::int64_t> readInts(hid_t loc, const std::string& name);
std::string readString(hid_t loc, const std::string& name);
std::vector<std::string> readStrings(hid_t loc, const std::string& name); // writeStrings' datasets

// Rows per chunk of a /series column (each chunk carries its own checksum).
constexpr hsize_t kSeriesChunk = 512;

// /series: one extendible float64 dataset per column, all of equal length.
class Series {
public:
    // Opens the columns under `group`, creating missing ones; an existing series
    // must have exactly these columns and equal lengths.
    // With cut_to, every column is cut back to that many rows (resume after a kill, when
    // columns may be one row apart); each must hold at least that many.
    static constexpr std::size_t kKeepRows = static_cast<std::size_t>(-1);
    Series(hid_t group, const std::vector<std::string>& names, std::size_t cut_to = kKeepRows);
    void append(const std::vector<double>& row);
    std::size_t rows() const { return rows_; }

private:
    std::vector<Handle> sets_;
    std::vector<std::string> names_;
    std::size_t rows_ = 0;
};

} // namespace gs::h5
