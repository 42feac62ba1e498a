// Forced into the fuzz targets' copy of app/scene/scene_file.cpp (tests/fuzz/CMakeLists.txt),
// where toml++ is compiled header-only and instrumented.
//
// toml++'s internal assertions off, as in Debian's libtomlplusplus.so that grainscope links
// (built by gcc, where they expand to nothing). The sanitizer builds compile with -UNDEBUG,
// which would turn them on, and toml++ 3.3 has one that bad input trips: "[#" makes
// parse_table_header() call parse_key() on '#', whose TOML_ASSERT_ASSUME fails
// (parser.inl:3037) although the parser then reports a clean parse error. Defining
// TOML_ASSERT here also keeps TOML_ASSERT_ASSUME from becoming clang's __builtin_assume.
#pragma once
#define TOML_ASSERT(expr) static_cast<void>(0)
