# The simulation library: Eigen and the standard library only. It must never link
# render/ or app/ (checked below).
add_library(grainscope_engine STATIC
  state.cpp
  setup.cpp
  neighbor.cpp
  simulation.cpp
  observables.cpp
  analysis.cpp
  stiffness.cpp
  precursors.cpp
  runner.cpp
)
target_include_directories(grainscope_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(grainscope_engine PUBLIC Eigen3::Eigen)

# Enforce the layering: the engine's link interface holds nothing but Eigen.
get_target_property(_engine_links grainscope_engine LINK_LIBRARIES)
foreach(_lib IN LISTS _engine_links)
  if(NOT _lib STREQUAL "Eigen3::Eigen")
    message(FATAL_ERROR "engine/ may depend on Eigen and the standard library only, not ${_lib}")
  endif()
endforeach()
