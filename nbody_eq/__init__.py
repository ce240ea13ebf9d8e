"""nbody-eq: gravity-gradient equilibria of multibody satellites, and balls in rotating shells.

Data flow, one module per stage::

    config (YAML -> validated dataclasses)  ->  model (System: topology, barycentres, B, K, A)
    -> verify (residual of (2.3-1), system inertia)  ->  equilibria/* (families)
    -> stability  ->  report (table / JSON / CSV)  ->  cli
"""

__version__ = "0.1.0"
