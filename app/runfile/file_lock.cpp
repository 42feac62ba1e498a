#include "file_lock.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace gs {

FileLock FileLock::acquire(const std::string& path, bool create) {
    const int fd = ::open(path.c_str(), create ? O_RDWR | O_CREAT | O_CLOEXEC : O_RDWR | O_CLOEXEC, 0644);
    if (fd < 0) throw LockError(fmt::format("{}: cannot open it for writing ({})", path, std::strerror(errno)));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int e = errno;
        ::close(fd);
        if (e == EWOULDBLOCK)
            throw LockError(fmt::format("{}: another process is writing this run file (it holds the file's lock: "
                                        "a grainscope run or resume, or a program that opened it with HDF5's file "
                                        "locking, such as h5py); wait for it to finish or stop it first. "
                                        "`grainscope info` can read the file meanwhile",
                                        path));
        throw LockError(fmt::format("{}: cannot lock it ({})", path, std::strerror(e)));
    }
    return FileLock(fd);
}

FileLock& FileLock::operator=(FileLock&& o) noexcept {
    if (this != &o) {
        release();
        fd_ = o.fd_;
        o.fd_ = -1;
    }
    return *this;
}

void FileLock::release() {
    if (fd_ < 0) return;
    ::close(fd_); // closing the descriptor drops the lock
    fd_ = -1;
}

} // namespace gs
