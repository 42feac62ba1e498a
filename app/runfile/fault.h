// Named moments of the run file's life (a checkpoint begins, a snapshot ends, ...) for the
// fault-injection tests. faultPoint() calls gs_fault_point() when a test has preloaded
// tests/fault/fault_inject.c, which logs the moment so that the test can kill the process
// exactly there; otherwise the weak symbol is null and the call does nothing.
#pragma once

extern "C" void gs_fault_point(const char* name) __attribute__((weak));

namespace gs {

inline void faultPoint(const char* name) {
    if (gs_fault_point) gs_fault_point(name);
}

} // namespace gs
