"""nbody-eq: gravity-gradient equilibria of multibody satellites, and balls in rotating shells.

Data flow, one sub-package per stage::

    config (YAML -> validated dataclasses)
      -> model        (System: topology, barycentres, B_ik, K(i), A of (2.1-4))
      -> equilibria   (residual of (2.3-1), families, equivalence, canonical ids; homotopy solver)
      -> stability    (linearisation (4.1-4), verdicts, joint mechanisms, joint forces)
      -> render       (JSON / JSON lines / CSV / tables / figures)
      -> cli          (thin commands)

    shell             (a ball in a rotating shell of revolution; independent of the above)

The public API is what ``__all__`` lists; it is imported lazily, so ``import nbody_eq`` stays cheap::

    import nbody_eq as nq
    system = nq.load_system("configs/paper-3.3.yaml")
    result = nq.solve(system)                 # SolveResult: .equilibria, .complete, .summary, ...
    e = result.find("E0005")
    report = nq.analyse(system, e)            # eigenvalues, frequencies, joint forces, ...
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.2.0"

_EXPORTS = {
    # config -> model
    "load_system": "nbody_eq.api",
    "System": "nbody_eq.model",
    "Body": "nbody_eq.model",
    "Joint": "nbody_eq.model",
    # equilibria
    "solve": "nbody_eq.equilibria.enumerate",
    "SolveResult": "nbody_eq.equilibria.enumerate",
    "Equilibrium": "nbody_eq.equilibria.enumerate",
    "BranchSummary": "nbody_eq.equilibria.enumerate",
    "Continuum": "nbody_eq.equilibria.enumerate",
    "FamilyScope": "nbody_eq.equilibria.enumerate",
    "Family": "nbody_eq.equilibria",
    "FAMILIES": "nbody_eq.equilibria",
    # stability
    "Verdict": "nbody_eq.stability",
    "StabilityVerdict": "nbody_eq.stability",
    "Mechanism": "nbody_eq.stability",
    "analyse": "nbody_eq.api",
    "StabilityReport": "nbody_eq.api",
    "linearise": "nbody_eq.stability",
    # errors
    "NbodyEqError": "nbody_eq.errors",
    "ConfigError": "nbody_eq.errors",
    "UsageError": "nbody_eq.errors",
}

__all__ = [
    "__version__",
    "load_system",
    "System",
    "Body",
    "Joint",
    "solve",
    "SolveResult",
    "Equilibrium",
    "BranchSummary",
    "Continuum",
    "FamilyScope",
    "Family",
    "FAMILIES",
    "Verdict",
    "StabilityVerdict",
    "Mechanism",
    "analyse",
    "StabilityReport",
    "linearise",
    "NbodyEqError",
    "ConfigError",
    "UsageError",
    "shell",
]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    if name == "shell":
        return import_module("nbody_eq.shell")
    raise AttributeError(f"module 'nbody_eq' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from nbody_eq import shell
    from nbody_eq.api import StabilityReport, analyse, load_system
    from nbody_eq.equilibria import FAMILIES, Family
    from nbody_eq.equilibria.enumerate import (
        BranchSummary,
        Continuum,
        Equilibrium,
        FamilyScope,
        SolveResult,
        solve,
    )
    from nbody_eq.errors import ConfigError, NbodyEqError, UsageError
    from nbody_eq.model import Body, Joint, System
    from nbody_eq.stability import Mechanism, StabilityVerdict, Verdict, linearise
