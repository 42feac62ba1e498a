# The `grainscope` command and the pieces the tests share with it.
add_library(grainscope_app STATIC
  scene_file.cpp
  scene_reader.cpp
  scene_writer.cpp
  h5.cpp
  h5_journal.cpp
  checkpoint.cpp
  file_lock.cpp
  recorder.cpp
  progress.cpp
  commands.cpp
  run_info.cpp
  events_command.cpp
  run_file.cpp
  modes.cpp
  plot.cpp
  export_csv.cpp
  frames.cpp
  render_observer.cpp
  render_commands.cpp
  snapshot_state.cpp
  lammps_data.cpp
  analysis_commands.cpp
  param_changes.cpp
  tradeoff.cpp
  tradeoff_cases.cpp
  tradeoff_report.cpp
  console/expression.cpp
  console/session.cpp
  console/session_look.cpp
  console/session_pictures.cpp
  console/session_travel.cpp
  console/step_command.cpp
)
target_include_directories(grainscope_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/console)
target_link_libraries(grainscope_app PUBLIC grainscope_engine grainscope_render tomlplusplus::tomlplusplus fmt::fmt
                      hdf5::hdf5 nlohmann_json::nlohmann_json PkgConfig::LIBEDIT)
target_compile_definitions(grainscope_app PRIVATE GRAINSCOPE_VERSION="${PROJECT_VERSION}")
target_sources(grainscope_app PRIVATE ${GS_GIT_COMMIT_CPP})
add_dependencies(grainscope_app gs_git_commit)

# The browser workbench (app/workbench/, docs/workbench.md): ImGui panels over the console's
# Session, a cpp-httplib server (Debian's, a compiled library), JPEG frames (libjpeg-turbo).
pkg_check_modules(WB_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(WB_IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(JPEG REQUIRED)
set(GS_PAGE_CPP ${CMAKE_CURRENT_BINARY_DIR}/workbench_page_html.cpp)
add_custom_command(
  OUTPUT ${GS_PAGE_CPP}
  COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/workbench/page.html -DOUT=${GS_PAGE_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/workbench/embed_page.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/workbench/page.html ${CMAKE_CURRENT_SOURCE_DIR}/workbench/embed_page.cmake
  COMMENT "Embedding the workbench page")
add_library(grainscope_workbench STATIC
  workbench/workbench.cpp
  workbench/panels.cpp
  workbench/server.cpp
  workbench/token.cpp
  workbench/jpeg.cpp
  ${GS_PAGE_CPP}
)
target_include_directories(grainscope_workbench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/workbench)
target_link_libraries(grainscope_workbench PUBLIC grainscope_app PRIVATE PkgConfig::WB_HTTPLIB PkgConfig::WB_IMGUI
                      JPEG::JPEG)

add_executable(grainscope main.cpp)
target_link_libraries(grainscope PRIVATE grainscope_app grainscope_workbench CLI11::CLI11)

# Micro-benchmark: cost of each analysis per evaluation relative to one engine step (bench/results/*-observables-cost.txt).
add_executable(grainscope_bench_observables ${CMAKE_SOURCE_DIR}/bench/observables_cost.cpp)
target_link_libraries(grainscope_bench_observables PRIVATE grainscope_app)
# Micro-benchmark: time per stage of the step on a recorded state (bench/step_stages.cpp).
add_executable(grainscope_bench_step ${CMAKE_SOURCE_DIR}/bench/step_stages.cpp)
target_link_libraries(grainscope_bench_step PRIVATE grainscope_app)
# The machine's arithmetic peak and triad bandwidths, for the limit estimate of bench/performance.sh.
find_package(Threads REQUIRED)
add_executable(grainscope_bench_limits ${CMAKE_SOURCE_DIR}/bench/machine_limits.cpp)
target_link_libraries(grainscope_bench_limits PRIVATE Threads::Threads)
# The largest stable time step of each scheme (bench/stability_limits.sh, docs/stability.md).
add_executable(grainscope_bench_stability ${CMAKE_SOURCE_DIR}/bench/stability_limits.cpp)
target_link_libraries(grainscope_bench_stability PRIVATE grainscope_app)
target_compile_definitions(grainscope_bench_stability PRIVATE GRAINSCOPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
