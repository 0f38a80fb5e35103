"""The simulation core: the compiled loop, its inputs and what a run gives back.

``backend`` (the compiled extension ``_core``, or the same CasADi functions in-process),
``exogenous`` (the rows of the reference and the water the loop reads), ``simulation`` (the
chunked loop, ``simulate``, ``evaluate``), ``monitor`` and ``metrics`` (the online statistics and
the summary of a run), ``results`` (the dataset), ``events`` (what ends a run).  It imports the
scenario, the plants and the signals below it, never the outputs, campaigns, tuning or commands
above it (``tests/test_architecture.py``).
"""

from ..lazy import exports

#: The modules, as attributes imported when first used (``auvsim.core.simulation``).
_LAZY = {name: f".{name}" for name in ("backend", "events", "exogenous", "metrics", "monitor", "results",
                                       "simulation")}

__getattr__, __dir__ = exports(__name__, _LAZY)
