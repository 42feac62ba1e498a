find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(grainscope_tests
  test_contact_law.cpp
  test_render.cpp
  test_collisions.cpp
  test_neighbor.cpp
  test_free.cpp
  test_walls.cpp
  test_scene_file.cpp
  test_h5.cpp
  test_resume.cpp
  test_biaxial.cpp
  test_cli.cpp
  test_fuzz_corpus.cpp
  test_crash.cpp
  test_bad_files.cpp
  test_analysis.cpp
  test_stiffness.cpp
  test_precursors.cpp
  test_modes.cpp
  test_plot.cpp
  test_events_info.cpp
  test_render_cli.cpp
  test_observables.cpp
  test_snapshot_state.cpp
  test_lammps_data.cpp
  test_kernels.cpp
  test_schemes.cpp
  test_tradeoff.cpp
  test_console.cpp
  test_extremes.cpp
  test_workbench.cpp
  helpers.cpp
  run_compare.cpp
)
pkg_check_modules(TEST_STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(TEST_IMGUI REQUIRED IMPORTED_TARGET imgui)
target_link_libraries(grainscope_tests PRIVATE grainscope_app grainscope_render grainscope_workbench GTest::gtest_main
                      PkgConfig::TEST_STB PkgConfig::TEST_IMGUI)
target_include_directories(grainscope_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(grainscope_tests PRIVATE
  GRAINSCOPE_BIN="$<TARGET_FILE:grainscope>"
  GRAINSCOPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(grainscope_tests grainscope gs_fault_inject)

# The LD_PRELOAD library of the crash-consistency tests (kills a process at a chosen write).
add_library(gs_fault_inject MODULE fault/fault_inject.c)
target_link_libraries(gs_fault_inject PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(grainscope_tests PRIVATE GS_FAULT_LIB="$<TARGET_FILE:gs_fault_inject>")
gtest_discover_tests(grainscope_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The workbench through HTTP and in headless Chromium (Python; Debian's python3, with
# python3-selenium for the browser). The browser test exits 77, a skip, only where Chromium,
# chromium-driver or Selenium is missing, and says so.
find_program(GS_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME WorkbenchHttp
         COMMAND ${GS_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_workbench_http.py
                 --grainscope $<TARGET_FILE:grainscope> --source ${CMAKE_SOURCE_DIR})
add_test(NAME WorkbenchBrowser
         COMMAND ${GS_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_workbench_browser.py
                 --grainscope $<TARGET_FILE:grainscope> --source ${CMAKE_SOURCE_DIR})
set_tests_properties(WorkbenchHttp PROPERTIES TIMEOUT 900)
set_tests_properties(WorkbenchBrowser PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
if(GRAINSCOPE_SANITIZE STREQUAL "address")
  # As test_render.cpp does for the suite's processes: llvmpipe's JIT deadlocks under ASan's slow unwinder.
  set_tests_properties(WorkbenchHttp WorkbenchBrowser PROPERTIES ENVIRONMENT "GALLIUM_DRIVER=softpipe")
endif()
