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

# Every dependency comes from Debian packages (see README.md).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)

# Version and commit recorded in every run file.
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE GRAINSCOPE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT GRAINSCOPE_GIT_COMMIT)
  set(GRAINSCOPE_GIT_COMMIT "unknown")
endif()

add_subdirectory(engine)
add_subdirectory(app)

if(GRAINSCOPE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
