# The `grainscope` command in parts, each a library with its own include prefix; the walls
# between them (who may include whom) are enforced by cmake/parts.cmake and drawn in
# docs/architecture.md. From the bottom up: scene -> runfile -> film -> commands -> studies,
# console -> workbench -> main.cpp.

# Scene files: reading (checked TOML), writing, LAMMPS data import, mid-run parameter changes.
# It links render for the views' registry only (render/views.h: the names a scene may film).
add_library(grainscope_scene STATIC
  scene/scene_file.cpp
  scene/scene_reader.cpp
  scene/scene_writer.cpp
  scene/lammps_data.cpp
  scene/param_changes.cpp
)
gs_part_headers(grainscope_scene scene ${CMAKE_CURRENT_SOURCE_DIR}/scene)
target_link_libraries(grainscope_scene PUBLIC grainscope_engine grainscope_render tomlplusplus::tomlplusplus fmt::fmt)
gs_part_walls(grainscope_scene grainscope_engine grainscope_render)

# The run file: the HDF5 wrapper and its journal, the lock, the checkpoint, the snapshots, the
# recorder, the safe readers; the version and commit recorded in every file.
add_library(grainscope_runfile STATIC
  runfile/h5.cpp
  runfile/h5_journal.cpp
  runfile/file_lock.cpp
  runfile/checkpoint.cpp
  runfile/recorder.cpp
  runfile/run_file.cpp
  runfile/run_reader.cpp
  runfile/run_edits.cpp
  runfile/snapshot.cpp
  runfile/snapshot_state.cpp
  runfile/event_catalogue.cpp
  runfile/study_file.cpp
)
gs_part_headers(grainscope_runfile runfile ${CMAKE_CURRENT_SOURCE_DIR}/runfile)
target_link_libraries(grainscope_runfile PUBLIC grainscope_scene grainscope_engine hdf5::hdf5 fmt::fmt)
target_compile_definitions(grainscope_runfile PRIVATE GRAINSCOPE_VERSION="${PROJECT_VERSION}")
target_sources(grainscope_runfile PRIVATE ${GS_GIT_COMMIT_CPP})
add_dependencies(grainscope_runfile gs_git_commit)
gs_part_walls(grainscope_runfile grainscope_scene grainscope_engine grainscope_render)

# Filming: frames from a live state or a recorded snapshot, the render observer.
add_library(grainscope_film STATIC
  film/frames.cpp
  film/render_observer.cpp
)
gs_part_headers(grainscope_film film ${CMAKE_CURRENT_SOURCE_DIR}/film)
target_link_libraries(grainscope_film PUBLIC grainscope_runfile grainscope_scene grainscope_engine grainscope_render
                      fmt::fmt)
gs_part_walls(grainscope_film grainscope_runfile grainscope_scene grainscope_engine grainscope_render)

# The subcommands on a run file: run, resume, info, events, render, movie, plot, export, modes.
add_library(grainscope_commands STATIC
  commands/commands.cpp
  commands/run_info.cpp
  commands/progress.cpp
  commands/events_command.cpp
  commands/event_stats_command.cpp
  commands/modes.cpp
  commands/plot.cpp
  commands/export_csv.cpp
  commands/export_files.cpp
  commands/render_commands.cpp
  commands/event_film.cpp
  commands/analysis_commands.cpp
  commands/output_rule.cpp
  commands/report.cpp
)
gs_part_headers(grainscope_commands commands ${CMAKE_CURRENT_SOURCE_DIR}/commands)
find_package(ZLIB REQUIRED) # export --vtk: vtkZLibDataCompressor's blocks
target_link_libraries(grainscope_commands PUBLIC grainscope_film grainscope_runfile grainscope_scene grainscope_engine
                      grainscope_render fmt::fmt nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
gs_part_walls(grainscope_commands grainscope_film grainscope_runfile grainscope_scene grainscope_engine
              grainscope_render)

# Studies: the case runner (child processes here, MPI ranks there), ensembles (`study`), the
# trade study. MPI (Debian's libopenmpi-dev) when it is there and GRAINSCOPE_MPI is on; without
# it the studies run on this machine only.
add_library(grainscope_studies STATIC
  studies/case_runner.cpp
  studies/study.cpp
  studies/study_report.cpp
  studies/study_plot.cpp
  studies/tradeoff.cpp
  studies/tradeoff_cases.cpp
  studies/tradeoff_report.cpp
)
option(GRAINSCOPE_MPI "Share studies among MPI ranks when Open MPI is installed" ON)
set(GS_HAVE_MPI OFF)
# FindMPI fails the configuration when the wrapper compiler is there without its headers
# (openmpi-bin without libopenmpi-dev): look for mpi.h through the wrapper first.
find_program(GS_MPICXX NAMES mpicxx mpic++)
set(GS_MPI_HEADERS OFF)
if(GS_MPICXX)
  execute_process(COMMAND ${GS_MPICXX} --showme:incdirs OUTPUT_VARIABLE _gs_mpi_inc ERROR_QUIET
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  separate_arguments(_gs_mpi_inc)
  foreach(_d IN LISTS _gs_mpi_inc)
    if(EXISTS "${_d}/mpi.h")
      set(GS_MPI_HEADERS ON)
    endif()
  endforeach()
endif()
if(GRAINSCOPE_MPI AND GS_MPI_HEADERS)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    set(GS_HAVE_MPI ON)
    target_link_libraries(grainscope_studies PRIVATE MPI::MPI_CXX)
    target_compile_definitions(grainscope_studies PRIVATE GS_HAVE_MPI=1)
  endif()
endif()
set(GS_HAVE_MPI ${GS_HAVE_MPI} PARENT_SCOPE)
message(STATUS "grainscope: studies over MPI: ${GS_HAVE_MPI}")
gs_part_headers(grainscope_studies studies ${CMAKE_CURRENT_SOURCE_DIR}/studies)
target_link_libraries(grainscope_studies PUBLIC grainscope_commands grainscope_runfile grainscope_scene
                      grainscope_engine fmt::fmt nlohmann_json::nlohmann_json)
gs_part_walls(grainscope_studies grainscope_commands grainscope_runfile grainscope_scene grainscope_engine
              grainscope_render)

# The console (`grainscope step`): a Session over a live simulation, its expressions, the prompt.
add_library(grainscope_console STATIC
  console/expression.cpp
  console/session.cpp
  console/session_look.cpp
  console/session_pictures.cpp
  console/session_travel.cpp
  console/step_command.cpp
)
gs_part_headers(grainscope_console console ${CMAKE_CURRENT_SOURCE_DIR}/console)
target_link_libraries(grainscope_console PUBLIC grainscope_commands grainscope_film grainscope_runfile
                      grainscope_scene grainscope_engine grainscope_render fmt::fmt nlohmann_json::nlohmann_json
                      PRIVATE PkgConfig::LIBEDIT)
gs_part_walls(grainscope_console grainscope_commands grainscope_film grainscope_runfile grainscope_scene
              grainscope_engine grainscope_render)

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
gs_part_headers(grainscope_workbench workbench ${CMAKE_CURRENT_SOURCE_DIR}/workbench)
target_link_libraries(grainscope_workbench PUBLIC grainscope_console grainscope_commands grainscope_render
                      nlohmann_json::nlohmann_json PRIVATE PkgConfig::WB_HTTPLIB PkgConfig::WB_IMGUI
                      JPEG::JPEG)
gs_part_walls(grainscope_workbench grainscope_console grainscope_commands grainscope_film grainscope_runfile
              grainscope_scene grainscope_engine grainscope_render)

# main.cpp alone picks the front end: the command line, the console or the workbench.
add_executable(grainscope main.cpp)
target_link_libraries(grainscope PRIVATE grainscope_commands grainscope_studies grainscope_console grainscope_workbench
                      CLI11::CLI11)

# Micro-benchmark: cost of each analysis per evaluation relative to one engine step (bench/results/*-observables-cost.txt).
add_executable(grainscope_bench_observables ${CMAKE_SOURCE_DIR}/bench/observables_cost.cpp)
target_link_libraries(grainscope_bench_observables PRIVATE grainscope_commands)
# Micro-benchmark: time per stage of the step on a recorded state (bench/step_stages.cpp).
add_executable(grainscope_bench_step ${CMAKE_SOURCE_DIR}/bench/step_stages.cpp)
target_link_libraries(grainscope_bench_step PRIVATE grainscope_runfile)
# Micro-benchmark: a snapshot's write and commit, plain or compressed (bench/snapshot_compression.sh).
add_executable(grainscope_bench_snapshot_write ${CMAKE_SOURCE_DIR}/bench/snapshot_write.cpp)
target_link_libraries(grainscope_bench_snapshot_write PRIVATE grainscope_runfile)
# The machine's arithmetic peak and triad bandwidths, for the limit estimate of bench/performance.sh.
find_package(Threads REQUIRED)
add_executable(grainscope_bench_limits ${CMAKE_SOURCE_DIR}/bench/machine_limits.cpp)
target_link_libraries(grainscope_bench_limits PRIVATE Threads::Threads)
# The largest stable time step of each scheme (bench/stability_limits.sh, docs/stability.md).
add_executable(grainscope_bench_stability ${CMAKE_SOURCE_DIR}/bench/stability_limits.cpp)
target_link_libraries(grainscope_bench_stability PRIVATE grainscope_runfile)
target_compile_definitions(grainscope_bench_stability PRIVATE GRAINSCOPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
