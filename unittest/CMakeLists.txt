# USER-SPHGRID test suite: one CTest run of
#   (a) GoogleTest unit tests of the kernels (no LAMMPS needed),
#   (b) LAMMPS-driven tests with the plugin loaded (pytest, the `lammps` module and `lmp`),
#   (c) pytest of the Python package in python/,
#   (d) the tests of parallel code again under mpirun -np 2, 3 and 4,
#   (e) with GCC, a check that every pair loop is vectorised.
# Labels: unit, lammps, python, mpi.

find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(test_kernel test_kernel.cpp ${SPHGRID_DIR}/sphgrid_kernel.cpp)
target_include_directories(test_kernel PRIVATE ${SPHGRID_DIR})
target_link_libraries(test_kernel PRIVATE GTest::gtest_main)
gtest_discover_tests(test_kernel PROPERTIES LABELS unit)

# A plugin that believes it was built for another LAMMPS: it must refuse to load.
sphgrid_plugin(sphgrid_wrongversion_plugin)
target_compile_definitions(sphgrid_wrongversion_plugin PRIVATE
  "SPHGRID_EXPECTED_LAMMPS_VERSION=\"1 Jan 2000\"")

set(SPHGRID_PYTHON "" CACHE FILEPATH "Python with the lammps module, numpy and pytest")
set(SPHGRID_LMP "" CACHE FILEPATH "The lmp executable of the LAMMPS the plugin is built for")
if(NOT SPHGRID_PYTHON OR NOT SPHGRID_LMP)
  message(WARNING "SPHGRID_PYTHON or SPHGRID_LMP not set: only the GoogleTest tests are registered "
    "(scripts/setup.sh sets both)")
  return()
endif()

find_program(MPIEXEC_EXECUTABLE NAMES mpirun mpiexec REQUIRED)
set(SPHGRID_TEST_ENV
  "SPHGRID_PLUGIN=$<TARGET_FILE:sphgridplugin>"
  "SPHGRID_WRONGVERSION_PLUGIN=$<TARGET_FILE:sphgrid_wrongversion_plugin>"
  "SPHGRID_LMP=${SPHGRID_LMP}"
  "SPHGRID_MPIEXEC=${MPIEXEC_EXECUTABLE}"
  "SPHGRID_EXAMPLES=${CMAKE_SOURCE_DIR}/examples"
  "OMPI_ALLOW_RUN_AS_ROOT=1" "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"
  "OMPI_MCA_rmaps_base_oversubscribe=1" "OMP_NUM_THREADS=1")

set(PYTEST ${SPHGRID_PYTHON} -m pytest -q -p no:cacheprovider)

add_test(NAME lammps COMMAND ${PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/lammps)
set_tests_properties(lammps PROPERTIES LABELS lammps ENVIRONMENT "${SPHGRID_TEST_ENV};SPHGRID_NP=1")

foreach(np 2 3 4)
  add_test(NAME lammps_mpi_np${np} COMMAND ${PYTEST} -m mpi ${CMAKE_CURRENT_SOURCE_DIR}/lammps)
  set_tests_properties(lammps_mpi_np${np} PROPERTIES LABELS "lammps;mpi"
    ENVIRONMENT "${SPHGRID_TEST_ENV};SPHGRID_NP=${np}")
endforeach()

# every pair loop vectorised at full width (GCC's vectoriser report), for a
# build for this CPU where -march=native has AVX-512 (the gathered blocks'
# scatter stores need it), and for the portable AVX2 build (-march=x86-64-v3,
# compiled here whatever the CPU: the window loops in 32-byte vectors, the
# blocks scalar); sanitizers change what the vectoriser can do
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -march=native)
check_cxx_source_compiles("#ifndef __AVX512F__\n#error no AVX-512\n#endif\nint main() { return 0; }"
  SPHGRID_NATIVE_AVX512)
unset(CMAKE_REQUIRED_FLAGS)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND SPHGRID_NATIVE AND SPHGRID_NATIVE_AVX512 AND NOT SPHGRID_SANITIZE)
  add_test(NAME vectorised COMMAND ${SPHGRID_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_vectorised.py
    --min-bytes 32 ${CMAKE_BINARY_DIR}/compile_commands.json ${SPHGRID_DIR}/sphgrid_loops.cpp)
  set_tests_properties(vectorised PROPERTIES LABELS unit)
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 11 AND NOT SPHGRID_SANITIZE)
  add_test(NAME vectorised_avx2 COMMAND ${SPHGRID_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_vectorised.py
    --march x86-64-v3 --min-bytes 32 ${CMAKE_BINARY_DIR}/compile_commands.json ${SPHGRID_DIR}/sphgrid_loops.cpp)
  set_tests_properties(vectorised_avx2 PROPERTIES LABELS unit)
endif()

add_test(NAME python COMMAND ${PYTEST} ${CMAKE_SOURCE_DIR}/python/tests)
set_tests_properties(python PROPERTIES LABELS python ENVIRONMENT "${SPHGRID_TEST_ENV}")
