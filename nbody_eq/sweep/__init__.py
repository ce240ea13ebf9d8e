"""Design maps (``nbody-eq sweep``, docs/sweep.md): how the equilibria and their stability change with
one or two design parameters — per-sample counts, branches followed by certified continuation, events
(folds, pitchforks, stability changes) located by bisection, on this machine or a Dask cluster.

>>> from nbody_eq.sweep import Settings, make_sweep, run_sweep                 # doctest: +SKIP
>>> result = run_sweep(make_sweep("configs/paper-3.3.yaml", ["bodies.box2.mass=2:40:20"], Settings()))
>>> [(e.kind, e.parameter) for e in result.events]                              # doctest: +SKIP
[('pitchfork', 10.66...)]
"""

from nbody_eq.sweep.executors import DaskExecutor, Executor, ProcessExecutor, make_executor
from nbody_eq.sweep.parameters import Parameter, parse_vary
from nbody_eq.sweep.records import Counts, Event, Point, SampleRecord
from nbody_eq.sweep.run import Settings, Sweep, SweepResult, make_sweep, run_sweep
from nbody_eq.sweep.track import Coordinate

__all__ = [
    "Coordinate",
    "Counts",
    "DaskExecutor",
    "Event",
    "Executor",
    "Parameter",
    "Point",
    "ProcessExecutor",
    "SampleRecord",
    "Settings",
    "Sweep",
    "SweepResult",
    "make_executor",
    "make_sweep",
    "parse_vary",
    "run_sweep",
]
