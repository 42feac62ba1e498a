cmake_minimum_required(VERSION 3.25)
project(grainscope VERSION 0.1.0 LANGUAGES C CXX) # C: FindHDF5 probes with a C compile

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GRAINSCOPE_BUILD_TESTS "Build the GoogleTest suite" ON)

add_compile_options(-Wall -Wextra)
# GCC 12 warns inside its own AVX-512 headers when Eigen uses them (-march=native here).
add_compile_options($<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>>:-Wno-maybe-uninitialized>)

# Instruction set (README "Building"): "native" (default) builds for this machine's CPU
# (AVX-512 here); "portable" for any x86-64; any other value is passed to -march=.
# The engine's results do not depend on it: it compiles without floating-point
# contraction (no FMA), so vectorised and scalar code round alike.
set(GRAINSCOPE_ARCH "native" CACHE STRING "Target instruction set: native, portable or a -march= value")
if(GRAINSCOPE_ARCH STREQUAL "portable")
  set(GRAINSCOPE_ARCH_FLAGS -march=x86-64 -mtune=generic)
elseif(GRAINSCOPE_ARCH)
  set(GRAINSCOPE_ARCH_FLAGS -march=${GRAINSCOPE_ARCH})
endif()
# No contraction into FMA anywhere: with -march=native GCC would otherwise fuse a*b + c
# in some places and not in others, and results would depend on the instruction set.
add_compile_options(${GRAINSCOPE_ARCH_FLAGS} -ffp-contract=off)
message(STATUS "grainscope: instruction set ${GRAINSCOPE_ARCH} (${GRAINSCOPE_ARCH_FLAGS})")

# Gathers in the force pass (engine/pair_pass.cpp): "on" lets GCC use AVX-512 gathers for the
# two disks of each pair, "off" has it load them one by one (-mtune-ctrl=^use_gather), "auto"
# (default) turns them off for a native build on an AMD CPU, where they measured slower than
# the loads (docs/performance.md), and leaves them on elsewhere. The results are the same.
set(GRAINSCOPE_GATHERS "auto" CACHE STRING "Gathers in the force pass: auto, on or off")
set_property(CACHE GRAINSCOPE_GATHERS PROPERTY STRINGS auto on off)
if(GRAINSCOPE_GATHERS STREQUAL "auto")
  set(_gs_gathers ON)
  if(GRAINSCOPE_ARCH STREQUAL "native" AND EXISTS /proc/cpuinfo)
    file(STRINGS /proc/cpuinfo _gs_vendor REGEX "^vendor_id" LIMIT_COUNT 1)
    if(_gs_vendor MATCHES "AuthenticAMD")
      set(_gs_gathers OFF)
    endif()
  endif()
elseif(GRAINSCOPE_GATHERS STREQUAL "on")
  set(_gs_gathers ON)
elseif(GRAINSCOPE_GATHERS STREQUAL "off")
  set(_gs_gathers OFF)
else()
  message(FATAL_ERROR "GRAINSCOPE_GATHERS=${GRAINSCOPE_GATHERS}: expected auto, on or off")
endif()
set(GRAINSCOPE_GATHERS_USED ${_gs_gathers} CACHE INTERNAL "Whether the force pass uses gathers (from GRAINSCOPE_GATHERS)")
message(STATUS "grainscope: gathers in the force pass ${GRAINSCOPE_GATHERS_USED} (GRAINSCOPE_GATHERS=${GRAINSCOPE_GATHERS})")

# Checking builds (README "Sanitizers and fuzzing"), each in its own build directory:
#   -DGRAINSCOPE_SANITIZE=address  AddressSanitizer + UndefinedBehaviorSanitizer (UB aborts)
#   -DGRAINSCOPE_SANITIZE=thread   ThreadSanitizer
#   -DGRAINSCOPE_FUZZ=ON           libFuzzer targets in tests/fuzz/ (clang, ASan + UBSan)
# They apply to every target and compile at -O1 with line tables (-g1: reports name the file and
# line; GRAINSCOPE_SANITIZE_DEBUG=-g for full debug information, about 30 % longer to compile),
# frame pointers, assertions on.
set(GRAINSCOPE_SANITIZE "" CACHE STRING "Sanitizer build: empty (off), address (ASan + UBSan) or thread (TSan)")
set_property(CACHE GRAINSCOPE_SANITIZE PROPERTY STRINGS "" address thread)
set(GRAINSCOPE_SANITIZE_DEBUG "-g1" CACHE STRING "Debug information of the sanitizer builds (-g1 line tables, -g full)")
option(GRAINSCOPE_FUZZ "Build the libFuzzer targets in tests/fuzz/ (clang only; implies ASan + UBSan)" OFF)
if(GRAINSCOPE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GRAINSCOPE_FUZZ=ON needs clang with libFuzzer, not ${CMAKE_CXX_COMPILER_ID}: configure a "
                        "fresh build directory with CC=clang-14 CXX=clang++-14 (Debian packages clang-14, libclang-rt-14-dev; "
                        "tools/install-deps installs them), or run tools/sanitize fuzz")
  endif()
  if(GRAINSCOPE_SANITIZE AND NOT GRAINSCOPE_SANITIZE STREQUAL "address")
    message(FATAL_ERROR "GRAINSCOPE_FUZZ=ON builds with ASan + UBSan; it cannot be combined with "
                        "GRAINSCOPE_SANITIZE=${GRAINSCOPE_SANITIZE}")
  endif()
  set(GRAINSCOPE_SANITIZE address)
endif()
if(GRAINSCOPE_SANITIZE STREQUAL "address")
  # float-cast-overflow by name: gcc leaves it out of -fsanitize=undefined (clang has it).
  set(_gs_sanitize -fsanitize=address,undefined,float-cast-overflow
                   -fno-sanitize-recover=undefined,float-cast-overflow)
elseif(GRAINSCOPE_SANITIZE STREQUAL "thread")
  set(_gs_sanitize -fsanitize=thread)
elseif(GRAINSCOPE_SANITIZE)
  message(FATAL_ERROR "GRAINSCOPE_SANITIZE=${GRAINSCOPE_SANITIZE}: expected empty (off), address or thread")
endif()
if(GRAINSCOPE_SANITIZE)
  # After the build type's flags on the command line, so -O1 and -UNDEBUG win.
  add_compile_options(${_gs_sanitize} -O1 ${GRAINSCOPE_SANITIZE_DEBUG} -fno-omit-frame-pointer -UNDEBUG)
  add_link_options(${_gs_sanitize})
  if(GRAINSCOPE_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link) # coverage for libFuzzer in every target
  endif()
  message(STATUS "grainscope: sanitizer build (${GRAINSCOPE_SANITIZE})")
  if(GRAINSCOPE_SANITIZE STREQUAL "address" AND NOT GRAINSCOPE_ARCH STREQUAL "portable")
    message(WARNING "AddressSanitizer with GRAINSCOPE_ARCH=${GRAINSCOPE_ARCH}: "
                    "where AVX-512 is on, 64-byte aligned moves of stack arrays fault on the frames of ASan's fake "
                    "stack (detect_stack_use_after_return=1); configure with -DGRAINSCOPE_ARCH=portable, as "
                    "tools/sanitize does")
  endif()
endif()

# Every dependency comes from Debian packages (see README.md).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
# grainscope step: JSON results (Debian nlohmann-json3-dev) and the prompt's line editing (libedit-dev).
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBEDIT REQUIRED IMPORTED_TARGET libedit)
# Spectra (Debian libspectra-dev) is header-only: `grainscope modes` needs it.
find_path(GS_SPECTRA_INCLUDE Spectra/SymEigsShiftSolver.h REQUIRED
          DOC "Spectra headers (Debian package libspectra-dev; tools/install-deps installs it)")

# Version and commit recorded in every run file: the commit is taken at every build
# (cmake/git_commit.cmake writes generated/git_commit.cpp only when it changes).
set(GS_GIT_COMMIT_CPP ${CMAKE_BINARY_DIR}/generated/git_commit.cpp)
execute_process(COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${GS_GIT_COMMIT_CPP}
                -P ${CMAKE_SOURCE_DIR}/cmake/git_commit.cmake)
add_custom_target(gs_git_commit
                  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${GS_GIT_COMMIT_CPP}
                          -P ${CMAKE_SOURCE_DIR}/cmake/git_commit.cmake
                  BYPRODUCTS ${GS_GIT_COMMIT_CPP}
                  COMMENT "grainscope: the commit of the source tree")

include(cmake/parts.cmake)
add_subdirectory(engine)
add_subdirectory(app)
add_subdirectory(render)
add_subdirectory(tools)

if(GRAINSCOPE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAINSCOPE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
