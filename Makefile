# USER-SPHGRID entry points. Each target does all the set-up it needs
# (Debian packages, LAMMPS, .venv, the plugin) and reuses caches when present.
#   make setup   only the set-up; then `source .venv/bin/activate` puts lmp on PATH and
#                the plugin on LAMMPS_PLUGIN_PATH for the examples' commands
#   make demo    Poiseuille demo on 2 MPI ranks with its validation report
#   make test    the whole test suite (ctest)
#   make test-sanitize   the suite against an ASan/UBSan build of the plugin
#   make bench   rerun every benchmark into bench/results (not a test; ~40 min)
.PHONY: all setup demo test test-unit test-mpi test-sanitize bench clean

all: setup

setup:
	@scripts/setup.sh

demo: setup
	@scripts/demo.sh

test: setup
	@cd build && ctest --output-on-failure $(CTEST_ARGS)

test-unit: setup
	@cd build && ctest --output-on-failure -L unit

test-mpi: setup
	@cd build && ctest --output-on-failure -L mpi

# the suite against an AddressSanitizer + UBSan build of the plugin (not part of `make test`)
test-sanitize: setup
	@scripts/test-sanitize.sh

bench: setup
	@bench/run_all.sh

clean:
	rm -rf build
