#!/usr/bin/env bash
# Build and install LAMMPS 4 Feb 2025 into a cache directory keyed by the
# version and the build options, so that a second call returns at once and a
# changed option rebuilds. Prints nothing but progress; the prefix is written
# to $SPHGRID_CACHE/current-lammps.
#
#   LAMMPS_SOURCE_DIR   use this LAMMPS source tree instead of the pinned one
#   SPHGRID_CACHE       cache root (default ~/.cache/sphgrid)
set -euo pipefail

cache=${SPHGRID_CACHE:-$HOME/.cache/sphgrid}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$cache"

if [ -n "${LAMMPS_SOURCE_DIR:-}" ]; then
  src=$(cd "$LAMMPS_SOURCE_DIR" && pwd)
  # accept the tree or its src/ folder (what the plugin's CMake calls LAMMPS_SOURCE_DIR)
  if [ -f "$src/lammps.h" ] && [ -f "$src/../cmake/CMakeLists.txt" ]; then src=$(cd "$src/.." && pwd); fi
  if [ ! -f "$src/src/lammps.h" ] || [ ! -f "$src/cmake/CMakeLists.txt" ]; then
    echo "build-lammps: LAMMPS_SOURCE_DIR=$LAMMPS_SOURCE_DIR is not a LAMMPS source tree (no src/lammps.h or cmake/CMakeLists.txt)." >&2
    exit 1
  fi
else
  src=$cache/lammps-src-20250204
  "$here/fetch-lammps.sh" "$src"
fi

# The reference packages (SPH, RHEO with BPM) are built for the benchmarks and
# the validation only; the plugin needs none of them.
options=(
  -DCMAKE_BUILD_TYPE=Release
  -DBUILD_MPI=yes -DBUILD_OMP=yes -DBUILD_SHARED_LIBS=yes
  -DPKG_PLUGIN=yes -DPKG_SPH=yes -DPKG_RHEO=yes -DPKG_BPM=yes -DPKG_OPENMP=yes
  -DLAMMPS_SIZES=smallbig
  "-DCMAKE_CXX_STANDARD_LIBRARIES=-llapack -lblas"
  -DCMAKE_INSTALL_RPATH_USE_LINK_PATH=yes
)
version=$(sed -n 's/^#define LAMMPS_VERSION "\(.*\)"/\1/p' "$src/src/version.h" | tr -d ' ')
key=$( { echo "$version"; echo "$src"; printf '%s\n' "${options[@]}"; mpicxx --showme:version 2>&1 || true; g++ -dumpfullversion; } | sha256sum | cut -c1-12)
prefix=$cache/lammps-$version-$key

if [ -x "$prefix/bin/lmp" ] && [ -f "$prefix/.sphgrid-complete" ]; then
  echo "$prefix" > "$cache/current-lammps"
  exit 0
fi

build=$cache/build-lammps-$key
echo "build-lammps: building LAMMPS $version into $prefix (about 10 minutes on 2 cores)"
rm -rf "$prefix"
cmake -S "$src/cmake" -B "$build" -G Ninja "${options[@]}" \
  -DCMAKE_INSTALL_PREFIX="$prefix" -DCMAKE_INSTALL_RPATH="$prefix/lib" > "$build.configure.log" 2>&1 || {
  tail -40 "$build.configure.log" >&2; echo "build-lammps: configure failed, log in $build.configure.log" >&2; exit 1; }
cmake --build "$build" -j "$(nproc)" > "$build.build.log" 2>&1 || {
  tail -40 "$build.build.log" >&2; echo "build-lammps: build failed, log in $build.build.log" >&2; exit 1; }
cmake --install "$build" > "$build.install.log" 2>&1
# What the plugin build needs: the source tree and the build's settings.
{ echo "LAMMPS_SOURCE_DIR=$src/src"; echo "LAMMPS_BUILD_DIR=$build"; echo "LAMMPS_VERSION=$version"; } > "$prefix/sphgrid-lammps.env"
touch "$prefix/.sphgrid-complete"
echo "$prefix" > "$cache/current-lammps"
echo "build-lammps: done"
