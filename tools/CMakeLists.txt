# Probes kept for the analyses they back (docs/analyses.md), built with everything else so
# that they keep compiling.
add_executable(grainscope_modes_probe modes_probe.cpp)
set_target_properties(grainscope_modes_probe PROPERTIES OUTPUT_NAME modes_probe)
target_link_libraries(grainscope_modes_probe PRIVATE grainscope_runfile fmt::fmt)
