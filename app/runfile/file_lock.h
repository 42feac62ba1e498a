// One writer per run file: an exclusive advisory lock (flock) held while a run or resume
// writes it. Readers (info, render) take no lock and are never blocked.
#pragma once

#include <stdexcept>
#include <string>

namespace gs {

class LockError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class FileLock {
public:
    FileLock() = default;
    // Locks `path` (creating an empty file when `create` and it does not exist); throws
    // LockError naming the file when another process holds the lock or it cannot be opened.
    static FileLock acquire(const std::string& path, bool create);
    FileLock(const FileLock&) = delete;
    FileLock& operator=(const FileLock&) = delete;
    FileLock(FileLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
    FileLock& operator=(FileLock&& o) noexcept;
    ~FileLock() { release(); }
    void release();
    bool held() const { return fd_ >= 0; }

private:
    explicit FileLock(int fd) : fd_(fd) {}
    int fd_ = -1;
};

} // namespace gs
