#!/usr/bin/env bash
# The main job: the Poiseuille example on 2 MPI ranks and its validation
# report against the analytic solution. Run through `make demo`, which sets up first.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
# the short form of the resolution study: N = 10, 20, 40 with Wendland C2, and LAMMPS's own
# SPH and RHEO packages on the same flow; to steady state (t nu/L^2 = 1)
exec "$top/.venv/bin/sphgrid-study" --quick --np 2 "$@"
