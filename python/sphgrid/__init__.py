"""Python tools of the USER-SPHGRID LAMMPS plugin.

- :mod:`sphgrid.runtime`: where the plugin, ``lmp`` and the example decks are;
  a LAMMPS instance with the plugin loaded; per-atom data gathered by atom ID.
- :mod:`sphgrid.analytic`: transient Poiseuille and start-up Couette flows.
"""

__version__ = "0.1.0"
