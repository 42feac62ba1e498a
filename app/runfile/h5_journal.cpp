#include "h5_journal.h"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fcntl.h>
#include <map>
#include <random>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace gs::h5 {

namespace {

using Bytes = std::vector<unsigned char>;

constexpr char kMagic[8] = {'G', 'S', 'J', 'O', 'U', 'R', 'N', 'L'};
// The first bytes of the 512-byte HDF5 user block of a run file (HDF5 never touches it):
// this tag, a random file id and the number of the last commit. A journal names the file id
// and the commit it follows, so that it is never applied to another file put in its place.
constexpr char kTag[16] = "GRAINSCOPE RUN\n";
constexpr std::size_t kTagBytes = 64;
constexpr haddr_t kMaxAddr = (static_cast<haddr_t>(1) << (8 * sizeof(off_t) - 1)) - 1;
bool g_durable = false;
bool g_stopped = false; // after a write error: nothing more reaches any file

// Record layout (little-endian u64): magic, total length, new file length, extent count,
// file id (16 bytes), the commit it follows, then per extent: address, length, bytes; last
// the checksum of everything before it.
constexpr std::size_t kHeadBytes = 56, kMinRecord = kHeadBytes + 8;
std::uint64_t checksum(const unsigned char* p, std::size_t n) {
    std::uint64_t h = 1469598103934665603ull;
    std::size_t k = 0;
    for (; k + 8 <= n; k += 8) { // FNV-1a over 64-bit words, then the tail bytes
        std::uint64_t w;
        std::memcpy(&w, p + k, 8);
        h = (h ^ w) * 1099511628211ull;
    }
    for (; k < n; ++k) h = (h ^ p[k]) * 1099511628211ull;
    return h;
}

void putU64(Bytes& b, std::uint64_t v) {
    unsigned char c[8];
    std::memcpy(c, &v, 8);
    b.insert(b.end(), c, c + 8);
}

std::uint64_t getU64(const unsigned char* p) {
    std::uint64_t v;
    std::memcpy(&v, p, 8);
    return v;
}

struct JournalFile {
    H5FD_t pub; // first: HDF5 sees only this part
    int fd = -1;
    std::string path, journal;
    bool writable = false;
    haddr_t eoa = 0;
    haddr_t eof_disk = 0; // length of FILE on disk
    haddr_t eof = 0;      // length after the pending commit
    std::map<haddr_t, Bytes> dirty; // pending writes: disjoint, non-adjacent extents
    bool tagged = false;            // the file carries grainscope's user-block tag
    bool fresh = false;             // created by this open: tag it at the first commit
    unsigned char id[16] = {};
    std::uint64_t commits = 0;      // number of the last commit in the file
    dev_t dev = 0;
    ino_t ino = 0;
};

herr_t fail(const char* func, hid_t minor, const std::string& what, int err) {
    H5Epush2(H5E_DEFAULT, __FILE__, func, __LINE__, H5E_ERR_CLS, H5E_VFL, minor, "%s: errno = %d, error message = '%s'",
             what.c_str(), err, std::strerror(err));
    return -1;
}

bool writeAll(int fd, const unsigned char* p, std::size_t n, off_t off) {
    while (n > 0) {
        const ssize_t w = ::pwrite(fd, p, n, off);
        if (w < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        p += w;
        n -= static_cast<std::size_t>(w);
        off += w;
    }
    return true;
}

bool readAll(int fd, unsigned char* p, std::size_t n, off_t off) {
    while (n > 0) {
        const ssize_t r = ::pread(fd, p, n, off);
        if (r < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        if (r == 0) { // past the end: zeros
            std::memset(p, 0, n);
            return true;
        }
        p += r;
        n -= static_cast<std::size_t>(r);
        off += r;
    }
    return true;
}

void addWrite(JournalFile& f, haddr_t addr, const unsigned char* p, std::size_t n) {
    haddr_t lo = addr, hi = addr + n;
    // Merge every extent that overlaps or touches [lo, hi).
    auto it = f.dirty.upper_bound(lo);
    if (it != f.dirty.begin()) {
        auto prev = std::prev(it);
        if (prev->first + prev->second.size() >= lo) it = prev;
    }
    std::vector<std::map<haddr_t, Bytes>::iterator> merged;
    for (auto j = it; j != f.dirty.end() && j->first <= hi; ++j) {
        merged.push_back(j);
        lo = std::min(lo, j->first);
        hi = std::max<haddr_t>(hi, j->first + j->second.size());
    }
    if (merged.size() == 1 && merged[0]->first == lo && merged[0]->second.size() == hi - lo) {
        std::memcpy(merged[0]->second.data() + (addr - lo), p, n); // inside one extent
    } else {
        Bytes out(hi - lo);
        for (auto j : merged) std::memcpy(out.data() + (j->first - lo), j->second.data(), j->second.size());
        std::memcpy(out.data() + (addr - lo), p, n);
        for (auto j : merged) f.dirty.erase(j);
        f.dirty.emplace(lo, std::move(out));
    }
    f.eof = std::max<haddr_t>(f.eof, addr + n);
}

struct Journal {
    std::map<haddr_t, Bytes> extents;
    haddr_t eof = 0;
    unsigned char id[16] = {};
    std::uint64_t from = 0; // the commit it follows
};

// Reads FILE.journal; true when it holds a whole record.
bool loadJournal(const std::string& journal, Journal& j) {
    const int jfd = ::open(journal.c_str(), O_RDONLY | O_CLOEXEC);
    if (jfd < 0) return false;
    struct stat st {};
    bool ok = ::fstat(jfd, &st) == 0 && static_cast<std::size_t>(st.st_size) >= kMinRecord;
    Bytes rec;
    if (ok) {
        unsigned char head[16];
        ok = readAll(jfd, head, 16, 0) && std::memcmp(head, kMagic, 8) == 0;
        const std::uint64_t total = ok ? getU64(head + 8) : 0;
        ok = ok && total >= kMinRecord && total <= static_cast<std::uint64_t>(st.st_size);
        if (ok) {
            rec.resize(total);
            ok = readAll(jfd, rec.data(), total, 0) && checksum(rec.data(), total - 8) == getU64(rec.data() + total - 8);
        }
    }
    ::close(jfd);
    if (!ok) return false;
    j.eof = getU64(rec.data() + 16);
    const std::uint64_t count = getU64(rec.data() + 24);
    std::memcpy(j.id, rec.data() + 32, 16);
    j.from = getU64(rec.data() + 48);
    std::size_t pos = kHeadBytes;
    for (std::uint64_t k = 0; k < count; ++k) {
        if (pos + 16 > rec.size() - 8) return false;
        const haddr_t addr = getU64(rec.data() + pos), len = getU64(rec.data() + pos + 8);
        pos += 16;
        if (len > rec.size() - 8 - pos) return false;
        j.extents.emplace(addr, Bytes(rec.begin() + static_cast<long>(pos), rec.begin() + static_cast<long>(pos + len)));
        pos += len;
    }
    return true;
}

Bytes tagBytes(const JournalFile& f, std::uint64_t commits) {
    Bytes b(kTagBytes, 0);
    std::memcpy(b.data(), kTag, 16);
    std::memcpy(b.data() + 16, f.id, 16);
    std::memcpy(b.data() + 32, &commits, 8);
    const char note[] = "HDF5 from byte 512";
    std::memcpy(b.data() + 40, note, sizeof note - 1);
    return b;
}

void readTag(JournalFile& f) {
    unsigned char b[kTagBytes];
    if (f.eof_disk < kTagBytes || !readAll(f.fd, b, kTagBytes, 0) || std::memcmp(b, kTag, 16) != 0) return;
    f.tagged = true;
    std::memcpy(f.id, b + 16, 16);
    std::memcpy(&f.commits, b + 32, 8);
}

// Applies extents and the length to FILE.
bool apply(JournalFile& f, const std::map<haddr_t, Bytes>& extents, haddr_t eof) {
    for (const auto& [addr, bytes] : extents)
        if (!writeAll(f.fd, bytes.data(), bytes.size(), static_cast<off_t>(addr))) return false;
    if (eof != f.eof_disk && ::ftruncate(f.fd, static_cast<off_t>(eof)) != 0) return false;
    f.eof_disk = eof;
    return true;
}

herr_t commit(JournalFile& f) {
    if (!f.writable || (f.dirty.empty() && f.eof == f.eof_disk)) return 0;
    if (g_stopped) { // dropped, silently: the error that stopped writing was reported already,
        f.dirty.clear(); // and failing here would leave HDF5 unable to close the file
        f.eof = f.eof_disk;
        return 0;
    }
    if (f.fresh) { // a new file is ours when HDF5 left the user block alone (superblock at 512)
        f.fresh = false;
        f.tagged = f.dirty.empty() || f.dirty.begin()->first >= 512;
    }
    const std::uint64_t from = f.commits;
    if (f.tagged) {
        const Bytes tag = tagBytes(f, from + 1);
        addWrite(f, 0, tag.data(), tag.size());
    }
    std::size_t bytes = kMinRecord;
    for (const auto& [addr, b] : f.dirty) bytes += 16 + b.size();
    Bytes rec;
    rec.reserve(bytes);
    rec.insert(rec.end(), kMagic, kMagic + 8);
    putU64(rec, bytes);
    putU64(rec, f.eof);
    putU64(rec, f.dirty.size());
    rec.insert(rec.end(), f.id, f.id + 16);
    putU64(rec, from);
    for (const auto& [addr, b] : f.dirty) {
        putU64(rec, addr);
        putU64(rec, b.size());
        rec.insert(rec.end(), b.begin(), b.end());
    }
    putU64(rec, checksum(rec.data(), rec.size()));
    const int jfd = ::open(f.journal.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (jfd < 0) return fail("commit", H5E_WRITEERROR, "cannot open the journal " + f.journal, errno);
    const bool written = writeAll(jfd, rec.data(), rec.size(), 0) && (!g_durable || ::fdatasync(jfd) == 0);
    const int err = errno;
    ::close(jfd);
    if (!written) return fail("commit", H5E_WRITEERROR, "cannot write the journal " + f.journal, err);
    if (!apply(f, f.dirty, f.eof)) return fail("commit", H5E_WRITEERROR, "cannot write " + f.path, errno);
    if (g_durable && ::fdatasync(f.fd) != 0) return fail("commit", H5E_WRITEERROR, "cannot sync " + f.path, errno);
    f.dirty.clear();
    f.commits = from + 1;
    return 0;
}

// ---- the driver's callbacks ----

H5FD_t* jOpen(const char* name, unsigned flags, hid_t, haddr_t maxaddr) {
    if (!name || !*name || maxaddr == 0 || maxaddr > kMaxAddr) return nullptr;
    int o = (flags & H5F_ACC_RDWR) ? O_RDWR : O_RDONLY;
    if (flags & H5F_ACC_TRUNC) o |= O_TRUNC;
    if (flags & H5F_ACC_CREAT) o |= O_CREAT;
    if (flags & H5F_ACC_EXCL) o |= O_EXCL;
    const int fd = ::open(name, o | O_CLOEXEC, 0644);
    if (fd < 0) {
        fail("open", H5E_CANTOPENFILE, std::string("cannot open ") + name, errno);
        return nullptr;
    }
    auto* f = new JournalFile();
    f->fd = fd;
    f->path = name;
    f->journal = journalPath(name);
    f->writable = (flags & H5F_ACC_RDWR) != 0;
    struct stat st {};
    ::fstat(fd, &st);
    f->dev = st.st_dev;
    f->ino = st.st_ino;
    f->eof_disk = f->eof = static_cast<haddr_t>(st.st_size);
    if (flags & H5F_ACC_TRUNC) {
        ::unlink(f->journal.c_str()); // a new file: an old journal belongs to what was there
        f->fresh = true;
        std::random_device rd;
        for (auto& c : f->id) c = static_cast<unsigned char>(rd());
    } else {
        readTag(*f);
        Journal j;
        // Only a whole journal of this very file, written after its current commit or
        // while that commit was being applied, belongs here.
        const bool ours = loadJournal(f->journal, j) && f->tagged && std::memcmp(j.id, f->id, 16) == 0 &&
                          (f->commits == j.from || f->commits == j.from + 1);
        if (ours && f->writable) { // finish the commit a kill interrupted
            if (!apply(*f, j.extents, j.eof) || (g_durable && ::fdatasync(fd) != 0)) {
                fail("open", H5E_CANTOPENFILE, "cannot apply the journal " + f->journal + " to " + f->path, errno);
                ::close(fd);
                delete f;
                return nullptr;
            }
            f->eof = f->eof_disk;
            f->commits = j.from + 1;
        } else if (ours) { // read through it, change nothing
            for (auto& [addr, b] : j.extents) addWrite(*f, addr, b.data(), b.size());
            f->eof = j.eof;
        } else if (f->writable) {
            ::unlink(f->journal.c_str()); // torn, or left by another file: of no use
        }
    }
    return &f->pub;
}

herr_t jClose(H5FD_t* file) {
    auto* f = reinterpret_cast<JournalFile*>(file);
    if (f->fd < 0) { // a second call after a failed close
        delete f;
        return 0;
    }
    // After stopCommits() the pending writes are dropped: the file keeps its last commit.
    herr_t r = commit(*f);
    if (r == 0 && f->writable && !g_stopped) ::unlink(f->journal.c_str()); // everything is in the file
    const int closed = ::close(f->fd);
    f->fd = -1;
    if (r != 0) return r; // HDF5 may call again; the memory goes then (or never: a small leak)
    if (closed != 0) r = fail("close", H5E_CANTCLOSEFILE, "cannot close " + f->path, errno);
    delete f;
    return r;
}

int jCmp(const H5FD_t* a, const H5FD_t* b) {
    const auto* x = reinterpret_cast<const JournalFile*>(a);
    const auto* y = reinterpret_cast<const JournalFile*>(b);
    if (x->dev != y->dev) return x->dev < y->dev ? -1 : 1;
    if (x->ino != y->ino) return x->ino < y->ino ? -1 : 1;
    return 0;
}

herr_t jQuery(const H5FD_t*, unsigned long* flags) {
    if (flags)
        *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
                 H5FD_FEAT_AGGREGATE_SMALLDATA;
    return 0;
}

haddr_t jGetEoa(const H5FD_t* file, H5FD_mem_t) { return reinterpret_cast<const JournalFile*>(file)->eoa; }

herr_t jSetEoa(H5FD_t* file, H5FD_mem_t, haddr_t addr) {
    reinterpret_cast<JournalFile*>(file)->eoa = addr;
    return 0;
}

haddr_t jGetEof(const H5FD_t* file, H5FD_mem_t) { return reinterpret_cast<const JournalFile*>(file)->eof; }

herr_t jGetHandle(H5FD_t* file, hid_t, void** handle) {
    *handle = &reinterpret_cast<JournalFile*>(file)->fd;
    return 0;
}

herr_t jRead(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
    auto* f = reinterpret_cast<JournalFile*>(file);
    auto* out = static_cast<unsigned char*>(buf);
    const haddr_t end = addr + size;
    if (addr < f->eof_disk) {
        const std::size_t n = static_cast<std::size_t>(std::min<haddr_t>(end, f->eof_disk) - addr);
        if (!readAll(f->fd, out, n, static_cast<off_t>(addr))) return fail("read", H5E_READERROR, "cannot read " + f->path, errno);
        std::memset(out + n, 0, size - n);
    } else {
        std::memset(out, 0, size);
    }
    auto it = f->dirty.upper_bound(addr);
    if (it != f->dirty.begin()) --it;
    for (; it != f->dirty.end() && it->first < end; ++it) {
        const haddr_t lo = std::max(addr, it->first), hi = std::min<haddr_t>(end, it->first + it->second.size());
        if (lo < hi) std::memcpy(out + (lo - addr), it->second.data() + (lo - it->first), hi - lo);
    }
    return 0;
}

herr_t jWrite(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
    auto* f = reinterpret_cast<JournalFile*>(file);
    if (!f->writable) return fail("write", H5E_WRITEERROR, f->path + " is open read-only", EBADF);
    if (size > 0) addWrite(*f, addr, static_cast<const unsigned char*>(buf), size);
    return 0;
}

herr_t jFlush(H5FD_t* file, hid_t, hbool_t) { return commit(*reinterpret_cast<JournalFile*>(file)); }

herr_t jTruncate(H5FD_t* file, hid_t, hbool_t) {
    auto* f = reinterpret_cast<JournalFile*>(file);
    if (f->writable && f->eoa != f->eof) {
        f->eof = f->eoa; // takes effect with the next commit
        for (auto it = f->dirty.begin(); it != f->dirty.end();) { // drop writes beyond the new end
            if (it->first >= f->eof) {
                it = f->dirty.erase(it);
            } else {
                if (it->first + it->second.size() > f->eof) it->second.resize(f->eof - it->first);
                ++it;
            }
        }
    }
    return 0;
}

H5FD_class_t makeClass() {
    H5FD_class_t c{};
    c.name = "grainscope-journal";
    c.maxaddr = kMaxAddr;
    c.fc_degree = H5F_CLOSE_WEAK;
    c.open = jOpen;
    c.close = jClose;
    c.cmp = jCmp;
    c.query = jQuery;
    c.get_eoa = jGetEoa;
    c.set_eoa = jSetEoa;
    c.get_eof = jGetEof;
    c.get_handle = jGetHandle;
    c.read = jRead;
    c.write = jWrite;
    c.flush = jFlush;
    c.truncate = jTruncate;
    for (int k = 0; k < H5FD_MEM_NTYPES; ++k) c.fl_map[k] = H5FD_MEM_DEFAULT; // one free list, as sec2
    return c;
}

const H5FD_class_t kClass = makeClass();

} // namespace

std::string journalPath(const std::string& path) { return path + ".journal"; }

void setDurableCommits(bool on) { g_durable = on; }

void stopCommits() { g_stopped = true; }
bool commitsStopped() { return g_stopped; }

void useJournal(hid_t fapl) {
    static hid_t id = H5FDregister(&kClass);
    H5Pset_driver(fapl, id, nullptr);
}

} // namespace gs::h5
