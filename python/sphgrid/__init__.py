"""Python tools of the USER-SPHGRID LAMMPS plugin.

- :mod:`sphgrid.analytic`: transient Poiseuille and start-up Couette flows,
  and a Crank-Nicolson reference solver of the same 1D diffusion problems.
- :mod:`sphgrid.validate`: runs an example deck with ``lmp`` (optionally under
  ``mpirun``) and reports its error against the analytic flow.
"""

__version__ = "0.1.0"
