#!/usr/bin/env bash
# The main job: the Poiseuille example on 2 MPI ranks and its validation
# report against the analytic solution. Run through `make demo`, which sets up first.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
exec "$top/.venv/bin/sphgrid-validate" --np 2 --N "${SPHGRID_DEMO_N:-20}" --tend "${SPHGRID_DEMO_TEND:-1.0}" "$@"
