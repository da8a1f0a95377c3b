"""The stability suite of USER-SPHGRID (``sphgrid-stability``): stiff and
extreme cases, each run through ``lmp`` with its expected outcome, and a
report of what happened (the command line and what it records:
:mod:`sphgrid.stability.cli`).

- :mod:`.analysis`: linear stability of kick-drift-kick on a lattice at rest
  (the critical factors of each limit of fix sphgrid);
- :mod:`.cases` and ``cases.json``: the case catalogue, as data, and its loader;
- :mod:`.outcome`: running a deck, and its outcome (stable, ERROR, FAILURE);
- :mod:`.measure`: what a run measured (density, energy, limits, neighbours);
- :mod:`.checks`: a case's expectation against its measurements;
- :mod:`.report`: report.json and report.md;
- :mod:`.cli`: the command line.
"""

from .analysis import KERNELS_2D, energy_drift_bound, expected_for_factor, lattice_margins  # noqa: F401
from .cases import CASES, CLUMP_NN, PAIRED_NN, THRESHOLDS, Case  # noqa: F401
from .checks import check_case  # noqa: F401
from .cli import main, run_one  # noqa: F401
from .measure import channel_ke_exact, compare_forces, limits_at, measure, nearest_neighbour, read_dump  # noqa: F401
from .outcome import classify, deck_params, messages, run_deck, thermo_table  # noqa: F401
from .report import write_report  # noqa: F401
