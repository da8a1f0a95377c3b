# USER-SPHGRID entry points. Each target does all the set-up it needs
# (Debian packages, LAMMPS, .venv, the plugin) and reuses caches when present.
#   make demo    Poiseuille demo on 2 MPI ranks with its validation report
#   make test    the whole test suite (ctest)
.PHONY: all setup demo test test-unit test-mpi clean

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

clean:
	rm -rf build
