#!/usr/bin/env bash
# One set-up for every entry point (make demo, make test): installs what is
# missing and reuses every cache that is there.
#   1. Debian packages (compiler, Open MPI, LAPACK, GoogleTest, Ninja)
#   2. LAMMPS 4 Feb 2025 built from source into ~/.cache/sphgrid (scripts/build-lammps.sh)
#   3. .venv with the pinned Python packages and LAMMPS's own `lammps` module
#   4. the plugin, build/sphgridplugin.so
#   5. `lmp` in .venv/bin and the plugin on LAMMPS_PLUGIN_PATH in .venv/bin/activate,
#      so that the READMEs' `mpirun -np 2 lmp -in in.poiseuille` runs as typed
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

# 5. what the READMEs type: `source .venv/bin/activate`, then `lmp` and `import lammps`
#    with the plugin loaded at start-up. build/plugins holds only the real plugin
#    (LAMMPS loads every *plugin.so of a LAMMPS_PLUGIN_PATH folder, and build/ also
#    has the test plugin that must refuse to load).
mkdir -p build/plugins
find build/plugins -mindepth 1 -maxdepth 1 ! -name sphgridplugin.so -exec rm -f {} +
ln -sfn ../sphgridplugin.so build/plugins/sphgridplugin.so

# shell-quote one word with single quotes
q() { printf "'%s'" "$(printf %s "$1" | sed "s/'/'\\\\''/g")"; }

# .venv/bin/lmp: the cached LAMMPS's lmp, looked up at each call in current-lammps
# (a LAMMPS rebuilt in the cache is picked up without rerunning this script)
cat > "$venv/bin/lmp.tmp" <<WRAP
#!/bin/sh
# lmp of the LAMMPS that USER-SPHGRID's scripts/setup.sh built (written by it)
prefix=\$(cat $(q "$cache/current-lammps") 2>/dev/null)
if [ ! -x "\$prefix/bin/lmp" ]; then
  echo "lmp: no LAMMPS build found through $cache/current-lammps; run 'make setup' in $top" >&2
  exit 127
fi
exec "\$prefix/bin/lmp" "\$@"
WRAP
chmod +x "$venv/bin/lmp.tmp"
mv -f "$venv/bin/lmp.tmp" "$venv/bin/lmp"

# .venv/bin/activate: LAMMPS_PLUGIN_PATH (build/plugins prepended), Open MPI's
# oversubscription and, in a root shell, its permission to run; deactivate
# restores what was there before. The two blocks are rewritten on every run.
activate=$venv/bin/activate
if ! grep -q '^deactivate () {$' "$activate"; then
  echo "setup: $activate has no 'deactivate () {' line; LAMMPS_PLUGIN_PATH not added" >&2
  exit 1
fi
sphgrid_vars="LAMMPS_PLUGIN_PATH OMPI_ALLOW_RUN_AS_ROOT OMPI_ALLOW_RUN_AS_ROOT_CONFIRM OMPI_MCA_rmaps_base_oversubscribe"
restore=$(cat <<BLOCK
    # >>> USER-SPHGRID (scripts/setup.sh): restore the variables set below >>>
    if [ -n "\${_SPHGRID_SAVED:-}" ] ; then
        for _sphgrid_v in $sphgrid_vars ; do
            eval "if [ -n \"\\\${_SPHGRID_OLD_\$_sphgrid_v+x}\" ] ; then \$_sphgrid_v=\"\\\$_SPHGRID_OLD_\$_sphgrid_v\"; export \$_sphgrid_v; unset _SPHGRID_OLD_\$_sphgrid_v; else unset \$_sphgrid_v; fi"
        done
        unset _SPHGRID_SAVED _sphgrid_v
    fi
    # <<< USER-SPHGRID <<<
BLOCK
)
setvars=$(cat <<BLOCK
# >>> USER-SPHGRID (scripts/setup.sh) >>>
# the plugin for every lmp and \`import lammps\` of this shell (LAMMPS loads the
# *plugin.so files of the LAMMPS_PLUGIN_PATH folders at start-up); as root, Open
# MPI's permission to run; mpirun may start more ranks than there are cores
for _sphgrid_v in $sphgrid_vars ; do
    eval "if [ -n \"\\\${\$_sphgrid_v+x}\" ] ; then _SPHGRID_OLD_\$_sphgrid_v=\"\\\$\$_sphgrid_v\"; fi"
done
unset _sphgrid_v
_SPHGRID_SAVED=1
LAMMPS_PLUGIN_PATH=$(q "$top/build/plugins")"\${LAMMPS_PLUGIN_PATH:+:\$LAMMPS_PLUGIN_PATH}"
export LAMMPS_PLUGIN_PATH
if [ "\$(id -u)" = 0 ] ; then
    OMPI_ALLOW_RUN_AS_ROOT=1
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    export OMPI_ALLOW_RUN_AS_ROOT OMPI_ALLOW_RUN_AS_ROOT_CONFIRM
fi
OMPI_MCA_rmaps_base_oversubscribe=1
export OMPI_MCA_rmaps_base_oversubscribe
# <<< USER-SPHGRID <<<
BLOCK
)
sed '/^ *# >>> USER-SPHGRID/,/^ *# <<< USER-SPHGRID/d' "$activate" |
  RESTORE=$restore awk '{ print } /^deactivate \(\) \{$/ { print ENVIRON["RESTORE"] }' > "$activate.tmp"
printf '%s\n' "$setvars" >> "$activate.tmp"
mv -f "$activate.tmp" "$activate"

cat > build/sphgrid.env <<ENV
SPHGRID_LMP=$prefix/bin/lmp
SPHGRID_PLUGIN=$top/build/sphgridplugin.so
SPHGRID_PYTHON=$venv/bin/python
LAMMPS_PREFIX=$prefix
LAMMPS_SOURCE_DIR=$LAMMPS_SOURCE_DIR
ENV
say "ready: LAMMPS $prefix/bin/lmp, plugin build/sphgridplugin.so, Python .venv"
say "for the READMEs' commands (lmp, python with the plugin loaded): source .venv/bin/activate"
