# The simulation library: Eigen and the standard library only. It must never link
# render/ or app/ (checked below).
add_library(grainscope_engine STATIC
  state.cpp
  setup.cpp
  neighbor.cpp
  simulation.cpp
  stability.cpp
  kernels.cpp
  pair_pass.cpp
  parallel.cpp
  simulation_params.cpp
  simulation_gear.cpp
  simulation_checks.cpp
  simulation_forces.cpp
  observables.cpp
  analysis.cpp
  stiffness.cpp
  precursors.cpp
  precursor_watch.cpp
  event_states.cpp
  event_measures.cpp
  event_stats.cpp
  params_check.cpp
  runner.cpp
)
gs_part_headers(grainscope_engine engine ${CMAKE_CURRENT_SOURCE_DIR})
# The kernels vectorise (sqrt without errno, selects that may evaluate both sides, 512-bit
# vectors where the CPU has them) and round exactly as scalar code would (no contraction
# into FMA, set for every target): results are the same for every instruction set.
target_compile_options(grainscope_engine PRIVATE -fno-math-errno -fno-trapping-math -mprefer-vector-width=512)
# The force passes (pair_pass.cpp) with or without gathers (GRAINSCOPE_GATHERS, top level).
if(NOT GRAINSCOPE_GATHERS_USED AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(pair_pass.cpp PROPERTIES COMPILE_OPTIONS "-mtune-ctrl=^use_gather")
endif()
target_link_libraries(grainscope_engine PUBLIC Eigen3::Eigen)
find_package(Threads REQUIRED)
target_link_libraries(grainscope_engine PRIVATE Threads::Threads)

# Enforce the layering: the engine's link interface holds nothing but Eigen.
get_target_property(_engine_links grainscope_engine LINK_LIBRARIES)
foreach(_lib IN LISTS _engine_links)
  if(NOT _lib STREQUAL "Eigen3::Eigen" AND NOT _lib MATCHES "Threads::Threads")
    message(FATAL_ERROR "engine/ may depend on Eigen and the standard library only, not ${_lib}")
  endif()
endforeach()
