#!/usr/bin/env bash
# One set-up for every entry point (make demo, make test): installs what is
# missing and reuses every cache that is there.
#   1. Debian packages (compiler, Open MPI, LAPACK, GoogleTest, Ninja)
#   2. LAMMPS 4 Feb 2025 built from source into ~/.cache/sphgrid (scripts/build-lammps.sh)
#   3. .venv with the pinned Python packages and LAMMPS's own `lammps` module
#   4. the plugin, build/sphgridplugin.so
# Writes build/sphgrid.env with the paths the other scripts read.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
cache=${SPHGRID_CACHE:-$HOME/.cache/sphgrid}
export SPHGRID_CACHE=$cache

say() { printf 'setup: %s\n' "$*"; }

# 1. Debian packages, only when something is missing
pkgs=(build-essential cmake ninja-build curl xz-utils openmpi-bin libopenmpi-dev
      liblapack-dev libblas-dev googletest libgtest-dev python3-venv)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "setup: missing Debian packages: ${missing[*]}; install them (apt-get install) and rerun" >&2
    exit 1
  fi
  say "installing Debian packages: ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" > /dev/null
fi

# 2. LAMMPS
scripts/build-lammps.sh
prefix=$(cat "$cache/current-lammps")
# shellcheck disable=SC1091
. "$prefix/sphgrid-lammps.env"

# 3. Python environment
venv=$top/.venv
stamp=$venv/.sphgrid-$(cat python/requirements.txt python/pyproject.toml "$prefix/sphgrid-lammps.env" | sha256sum | cut -c1-12)
if [ ! -f "$stamp" ]; then
  say "creating the Python environment in .venv"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check -r python/requirements.txt
  # LAMMPS's own Python module, from the very tree LAMMPS was built from,
  # loading the liblammps.so of that build
  (cd "$LAMMPS_SOURCE_DIR/../python" && PWD=$(pwd) LAMMPS_VERSION_FILE="$LAMMPS_SOURCE_DIR/version.h" \
     "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation .)
  moddir=$("$venv/bin/python" -c 'import os, lammps; print(os.path.dirname(lammps.__file__))')
  ln -sf "$prefix/lib/liblammps.so" "$moddir/liblammps.so"
  "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation -e python
  touch "$stamp"
fi

# 4. the plugin
if [ ! -f build/CMakeCache.txt ] || ! grep -q "LAMMPS_SOURCE_DIR:PATH=$LAMMPS_SOURCE_DIR\$" build/CMakeCache.txt; then
  rm -rf build
  cmake -S . -B build -G Ninja -D LAMMPS_SOURCE_DIR="$LAMMPS_SOURCE_DIR" \
        -D SPHGRID_PYTHON="$venv/bin/python" -D SPHGRID_LMP="$prefix/bin/lmp" > build.configure.log 2>&1 || {
    cat build.configure.log >&2; exit 1; }
  rm -f build.configure.log
fi
cmake --build build -j "$(nproc)" > /dev/null || cmake --build build -j 1

cat > build/sphgrid.env <<ENV
SPHGRID_LMP=$prefix/bin/lmp
SPHGRID_PLUGIN=$top/build/sphgridplugin.so
SPHGRID_PYTHON=$venv/bin/python
LAMMPS_PREFIX=$prefix
LAMMPS_SOURCE_DIR=$LAMMPS_SOURCE_DIR
ENV
say "ready: LAMMPS $prefix/bin/lmp, plugin build/sphgridplugin.so, Python .venv"
