#!/usr/bin/env bash
# The test suite against a plugin built with AddressSanitizer and
# UndefinedBehaviorSanitizer (build-sanitize/). LAMMPS itself is not
# instrumented, so the sanitizer runtimes are preloaded into lmp and Python;
# leak detection is off (LAMMPS and MPI keep memory until exit by design).
# Run through `make test-sanitize`, which sets up first.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
set -a; . build/sphgrid.env; set +a
if [ ! -f build-sanitize/CMakeCache.txt ]; then
  cmake -S . -B build-sanitize -G Ninja -D LAMMPS_SOURCE_DIR="$LAMMPS_SOURCE_DIR" -D SPHGRID_SANITIZE=ON \
        -D CMAKE_BUILD_TYPE=RelWithDebInfo -D SPHGRID_PYTHON="$SPHGRID_PYTHON" -D SPHGRID_LMP="$SPHGRID_LMP" > /dev/null
fi
cmake --build build-sanitize -j "$(nproc)" > /dev/null
export SPHGRID_PLUGIN=$top/build-sanitize/sphgridplugin.so
export SPHGRID_WRONGVERSION_PLUGIN=$top/build-sanitize/unittest/sphgrid_wrongversion_plugin.so
export SPHGRID_MPIEXEC=mpirun SPHGRID_EXAMPLES=$top/examples OMP_NUM_THREADS=1
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)"
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
build-sanitize/unittest/test_kernel --gtest_brief=1
for np in 1 2; do
  SPHGRID_NP=$np "$SPHGRID_PYTHON" -m pytest -q -p no:cacheprovider unittest/lammps $([ $np -gt 1 ] && echo "-m mpi")
done
