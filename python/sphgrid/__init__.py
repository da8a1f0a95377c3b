"""Python tools of the USER-SPHGRID LAMMPS plugin.

- :mod:`sphgrid.analytic`: transient Poiseuille and start-up Couette flows,
  and a Crank-Nicolson reference solver of the same 1D diffusion problems.
- :mod:`sphgrid.runner`: the one place that runs ``lmp`` (its command line,
  under ``mpirun`` for several ranks, the environment, time bounds).
- :mod:`sphgrid.logs`: the one reader of LAMMPS's logs (thermo tables, loop
  times, timer breakdown, memory, neighbours, messages, pair sphgrid's
  statistics lines).
- :mod:`sphgrid.kernels`: the smoothing kernels in NumPy (checked against the
  plugin by unittest/lammps/test_kernels.py).
- :mod:`sphgrid.validate`: runs an example deck with ``lmp`` (optionally under
  ``mpirun``) and reports its error against the analytic flow;
  :mod:`sphgrid.study`: the resolution study built on it.
- :mod:`sphgrid.stability`: the stability suite (its case catalogue is the
  data file sphgrid/stability/cases.json).
- :mod:`sphgrid.fuzz`: the fuzzer of the example decks.
"""

__version__ = "0.1.0"
