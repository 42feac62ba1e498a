// A journaling HDF5 file driver: every H5Fflush becomes one atomic commit of the run file.
//
// HDF5 updates its file in place and in no particular order, so a process killed inside a
// flush (or stopped by a full disk) can leave a file whose structure is broken: the fault
// injection of tests/test_crash.cpp found unreadable heaps, duplicate attributes and files
// shorter than their superblock says. This driver keeps every write in memory until the
// flush, then
//   1. writes all of them, with the new file length and a checksum, to FILE.journal,
//   2. (durable mode: fdatasync the journal)
//   3. applies them to FILE, sets its length
//   4. (durable mode: fdatasync the file).
// A kill during 1 leaves a journal whose checksum fails: it is ignored and FILE is exactly
// as after the previous commit. A kill during 3 leaves a complete journal, which the next
// open applies again (replaying it is idempotent). So FILE always reads as of one whole
// commit. Opened read-only, the driver reads through a complete journal without changing
// anything. A clean close removes the journal; the file itself is a plain HDF5 file that
// any HDF5 program reads without this driver.
//
// Without durable mode a commit survives any kill of the process but not a power cut;
// durable mode (two fdatasync per commit) survives both.
#pragma once

#include <hdf5.h>

#include <string>

namespace gs::h5 {

// Makes `fapl` use the journaling driver.
void useJournal(hid_t fapl);
// fdatasync the journal and the file at every commit (default off).
void setDurableCommits(bool on);
// After a write error: no further commit reaches any file, so that HDF5's state after the
// failure (which it may no longer track exactly) is never written; the file stays as of its
// last whole commit, plus a complete journal if the failure came while applying one.
void stopCommits();
bool commitsStopped();
// FILE.journal
std::string journalPath(const std::string& path);

} // namespace gs::h5
