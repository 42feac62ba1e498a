/* Fault injection for the crash-consistency tests: an LD_PRELOAD library that counts the
 * write(2)/pwrite(2) calls a process makes on one file and, at a chosen call, kills the
 * process (SIGKILL, as `kill -9` does) or fails that call and every later one with ENOSPC
 * (a full disk). Because HDF5 writes through pwrite, "the k-th write" walks every moment of
 * a run file's history, the inside of HDF5's flushes included.
 *
 * Environment (all optional):
 *   GS_FAULT_FILE=SUBSTR       count only writes to files whose path contains SUBSTR (default ".h5")
 *   GS_FAULT_KILL_AT=K         SIGKILL just before the K-th counted write (1-based)
 *   GS_FAULT_POINT=NAME:J:O    SIGKILL at the O-th counted write after the J-th gs_fault_point(NAME)
 *                              (O = 0: at the point itself), e.g. checkpoint-begin:3:5
 *   GS_FAULT_ENOSPC_AT=K       from the K-th counted write on, the disk is full: a write that
 *                              would make the file longer is cut at its current end (a short
 *                              write) and the next fails with ENOSPC; writes inside it succeed
 *   GS_FAULT_LOG=PATH          append "point NAME WRITES" for every gs_fault_point() and
 *                              "writes TOTAL" at exit: how a test finds the moments to hit
 *
 * gs_fault_point() is the hook grainscope's recorder calls (weakly) at named moments such as
 * "checkpoint-begin"; without this library it resolves to nothing.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static long g_count = 0;
static long g_kill_at = -1;
static long g_enospc_at = -1;
static char g_point[64] = "";
static long g_point_nth = 0, g_point_offset = 0, g_point_seen = 0;
static const char* g_match = ".h5";
static FILE* g_log = NULL;

static ssize_t (*real_write)(int, const void*, size_t) = NULL;
static ssize_t (*real_pwrite)(int, const void*, size_t, off_t) = NULL;
static ssize_t (*real_pwrite64)(int, const void*, size_t, off_t) = NULL;

static long envLong(const char* name) {
    const char* v = getenv(name);
    return v && *v ? atol(v) : -1;
}

__attribute__((constructor)) static void faultInit(void) {
    real_write = (ssize_t(*)(int, const void*, size_t))dlsym(RTLD_NEXT, "write");
    real_pwrite = (ssize_t(*)(int, const void*, size_t, off_t))dlsym(RTLD_NEXT, "pwrite");
    real_pwrite64 = (ssize_t(*)(int, const void*, size_t, off_t))dlsym(RTLD_NEXT, "pwrite64");
    g_kill_at = envLong("GS_FAULT_KILL_AT");
    g_enospc_at = envLong("GS_FAULT_ENOSPC_AT");
    const char* pt = getenv("GS_FAULT_POINT");
    if (pt && *pt) {
        const char* c1 = strchr(pt, ':');
        const char* c2 = c1 ? strchr(c1 + 1, ':') : NULL;
        if (c1 && c2 && (size_t)(c1 - pt) < sizeof g_point) {
            memcpy(g_point, pt, (size_t)(c1 - pt));
            g_point[c1 - pt] = '\0';
            g_point_nth = atol(c1 + 1);
            g_point_offset = atol(c2 + 1);
        }
    }
    const char* m = getenv("GS_FAULT_FILE");
    if (m && *m) g_match = m;
    const char* log = getenv("GS_FAULT_LOG");
    if (log && *log) g_log = fopen(log, "a");
}

__attribute__((destructor)) static void faultFini(void) {
    if (g_log) {
        fprintf(g_log, "writes %ld\n", g_count);
        fclose(g_log);
        g_log = NULL;
    }
}

void gs_fault_point(const char* name) {
    if (g_log) {
        fprintf(g_log, "point %s %ld\n", name, g_count);
        fflush(g_log);
    }
    if (g_point[0] && strcmp(name, g_point) == 0 && ++g_point_seen == g_point_nth) {
        if (g_point_offset <= 0) raise(SIGKILL);
        g_kill_at = g_count + g_point_offset;
    }
}

static int matches(int fd) {
    if (fd <= 2) return 0;
    char link[64], path[4096];
    snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
    const ssize_t n = readlink(link, path, sizeof path - 1);
    if (n <= 0) return 0;
    path[n] = '\0';
    return strstr(path, g_match) != NULL;
}

/* How much of a write of `count` bytes at `off` (-1: the current offset) the full disk
 * lets through: all of it when it stays inside the file, up to the end otherwise. */
static size_t roomFor(int fd, size_t count, off_t off) {
    struct stat st;
    if (fstat(fd, &st) != 0) return 0;
    if (off < 0) off = lseek(fd, 0, SEEK_CUR);
    if (off < 0 || off >= st.st_size) return 0;
    const size_t inside = (size_t)(st.st_size - off);
    return inside < count ? inside : count;
}

/* 0: go on with the real call; 1: fail it with ENOSPC; 2: write only `*room` bytes. */
static int decide(int fd, size_t count, off_t off, size_t* room) {
    if (!matches(fd)) return 0;
    ++g_count;
    if (g_kill_at > 0 && g_count >= g_kill_at) {
        if (g_log) fflush(g_log);
        raise(SIGKILL);
    }
    if (g_enospc_at > 0 && g_count >= g_enospc_at) {
        *room = roomFor(fd, count, off);
        if (*room == count) return 0;
        if (*room > 0) return 2;
        errno = ENOSPC;
        return 1;
    }
    return 0;
}

ssize_t write(int fd, const void* buf, size_t count) {
    size_t room = 0;
    switch (decide(fd, count, -1, &room)) {
    case 1: return -1;
    case 2: return real_write(fd, buf, room);
    default: return real_write(fd, buf, count);
    }
}

ssize_t pwrite(int fd, const void* buf, size_t count, off_t off) {
    size_t room = 0;
    switch (decide(fd, count, off, &room)) {
    case 1: return -1;
    case 2: return real_pwrite(fd, buf, room, off);
    default: return real_pwrite(fd, buf, count, off);
    }
}

ssize_t pwrite64(int fd, const void* buf, size_t count, off_t off) {
    size_t room = 0;
    switch (decide(fd, count, off, &room)) {
    case 1: return -1;
    case 2: return real_pwrite64(fd, buf, room, off);
    default: return real_pwrite64(fd, buf, count, off);
    }
}
