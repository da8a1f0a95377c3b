# USER-SPHGRID: a LAMMPS plugin for smoothed particle hydrodynamics.
#
#   cmake -S . -B build -D LAMMPS_SOURCE_DIR=<lammps tree>/src
#   cmake --build build      # -> build/sphgridplugin.so
#
# LAMMPS_SOURCE_DIR must be the src/ folder of the LAMMPS source tree the
# running LAMMPS was built from (the installed headers are not enough for a
# plugin). `make` at the top level builds the pinned LAMMPS and sets it.
cmake_minimum_required(VERSION 3.16)
project(sphgrid VERSION 0.1.0 LANGUAGES CXX)

set(LAMMPS_SOURCE_DIR "" CACHE PATH "src/ folder of the LAMMPS source tree to build against")
if(NOT LAMMPS_SOURCE_DIR OR NOT EXISTS "${LAMMPS_SOURCE_DIR}/lammpsplugin.h")
  message(FATAL_ERROR "USER-SPHGRID: set LAMMPS_SOURCE_DIR to the src/ folder of a LAMMPS source "
    "tree (it must hold lammpsplugin.h), e.g. -D LAMMPS_SOURCE_DIR=$HOME/lammps/src, or run "
    "'make' in this repository, which builds the pinned LAMMPS 4 Feb 2025.")
endif()

include(CheckIncludeFileCXX)
include(${LAMMPS_SOURCE_DIR}/../cmake/Modules/LAMMPSInterfacePlugin.cmake)
# LAMMPSInterfacePlugin.cmake asks for C++11, but the LAMMPS headers need C++17
set(CMAKE_CXX_STANDARD 17)
# the exact compile commands, for unittest/check_vectorised.py
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPHGRID_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SPHGRID_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

set(SPHGRID_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/USER-SPHGRID)
set(SPHGRID_STYLE_SOURCES
  ${SPHGRID_DIR}/sphgrid_kernel.cpp
  ${SPHGRID_DIR}/sphgrid_grid.cpp
  ${SPHGRID_DIR}/sphgrid_columns.cpp
  ${SPHGRID_DIR}/sphgrid_windows.cpp
  ${SPHGRID_DIR}/sphgrid_walls.cpp
  ${SPHGRID_DIR}/sphgrid_diffusion.cpp
  ${SPHGRID_DIR}/sphgrid_shifting.cpp
  ${SPHGRID_DIR}/sphgrid_transport.cpp
  ${SPHGRID_DIR}/sphgrid_loops.cpp
  ${SPHGRID_DIR}/pair_sphgrid.cpp
  ${SPHGRID_DIR}/fix_sphgrid.cpp
  ${SPHGRID_DIR}/fix_sphgrid_move.cpp
  ${SPHGRID_DIR}/compute_sphgrid_atom.cpp)

# the styles, compiled once for every plugin variant
add_library(sphgrid_styles OBJECT ${SPHGRID_STYLE_SOURCES})
target_include_directories(sphgrid_styles PRIVATE ${SPHGRID_DIR})
target_link_libraries(sphgrid_styles PRIVATE lammps)
target_compile_options(sphgrid_styles PRIVATE -Wall -Wextra -Wno-unused-parameter
  # sqrt without errno, so that it inlines
  -fno-math-errno
  # no floating-point traps (LAMMPS enables none): GCC may then compute both
  # sides of a select, which AVX2, having no masked arithmetic, needs to
  # vectorise the pair loops ("control flow in loop" otherwise); the values
  # are those of IEEE arithmetic either way
  -fno-trapping-math
  # the pair loop's "omp simd" (no OpenMP runtime)
  -fopenmp-simd)
option(SPHGRID_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
if(SPHGRID_NATIVE)
  target_compile_options(sphgrid_styles PRIVATE -march=native)
endif()

function(sphgrid_plugin target)
  add_library(${target} MODULE ${SPHGRID_DIR}/sphgrid_plugin.cpp $<TARGET_OBJECTS:sphgrid_styles>)
  target_include_directories(${target} PRIVATE ${SPHGRID_DIR})
  target_link_libraries(${target} PRIVATE lammps)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  set_target_properties(${target} PROPERTIES PREFIX "" SUFFIX ".so" LINK_FLAGS "-rdynamic")
endfunction()

sphgrid_plugin(sphgridplugin)
install(TARGETS sphgridplugin LIBRARY DESTINATION lib/lammps/plugins)

option(SPHGRID_TESTS "Build the test suite (GoogleTest, pytest, MPI)" ON)
if(SPHGRID_TESTS)
  enable_testing()
  add_subdirectory(unittest)
endif()

# bench/floor: the memory and compute floors of a pair loop on this machine
# (a benchmark, not built by default: cmake --build build --target sphgrid_pairloop_floor)
add_executable(sphgrid_pairloop_floor EXCLUDE_FROM_ALL bench/floor/pairloop_floor.cpp)
target_include_directories(sphgrid_pairloop_floor PRIVATE ${SPHGRID_DIR})
target_compile_options(sphgrid_pairloop_floor PRIVATE -fno-math-errno -fopenmp-simd -march=native)
