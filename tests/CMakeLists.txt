find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(grainscope_tests
  test_contact_law.cpp
  test_collisions.cpp
  test_neighbor.cpp
  test_free.cpp
  test_walls.cpp
  test_scene_file.cpp
  test_h5.cpp
  test_resume.cpp
  test_biaxial.cpp
  test_cli.cpp
  helpers.cpp
)
target_link_libraries(grainscope_tests PRIVATE grainscope_app GTest::gtest_main)
target_include_directories(grainscope_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(grainscope_tests PRIVATE
  GRAINSCOPE_BIN="$<TARGET_FILE:grainscope>"
  GRAINSCOPE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(grainscope_tests grainscope)
gtest_discover_tests(grainscope_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
