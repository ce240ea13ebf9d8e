"""The ``nbody-eq/stability/3`` document (docs/schema.md): each chosen equilibrium of one file with its
stability report (:func:`nbody_eq.api.analyse`), the batch document around several files, and the CSV
rows of ``stability --format csv``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from nbody_eq.equilibria.enumerate import Equilibrium, SolveResult
    from nbody_eq.model import Mechanism, System

SCHEMA = "nbody-eq/stability/3"
BATCH_SCHEMA = "nbody-eq/stability-batch/3"
STABILITY_CSV = ["id", "families", "branch", "verdict", "negative_modes", "min_gamma_eigenvalue",
                 "inertia_criterion", "max_growth_rate", "frequencies"]


def stability_document(system: System, result: SolveResult, chosen: Sequence[Equilibrium], *, modes: bool,
                       mechanisms: list[Mechanism] | None, min_stiffness: str | None, per_axis: bool) -> dict:
    """The ``nbody-eq/stability/3`` document of one file.

    Parameters
    ----------
    system : System
        The file's system.
    result : SolveResult
        Its equilibria (completeness and diagnostics are the document's).
    chosen : sequence of Equilibrium
        The equilibria explained.
    modes : bool
        Whether the mode shapes are included.
    mechanisms : list of Mechanism or None
        How every joint is built (None: as configured).
    min_stiffness : str or None
        The joint whose smallest stabilising spring is reported, if any.
    per_axis : bool
        With ``min_stiffness``: one free axis at a time.

    Returns
    -------
    dict
        The document, cleaned for JSON (:func:`nbody_eq.render.documents.clean`).
    """
    from nbody_eq.api import analyse
    from nbody_eq.render.documents import clean, system_dict

    equilibria = []
    for eq in chosen:
        report = analyse(system, eq, modes=modes, mechanisms=mechanisms, min_stiffness=min_stiffness,
                         per_axis=per_axis)
        equilibria.append({"id": eq.id, "families": list(eq.families), "branch": eq.branch,
                           "multiplicity": eq.multiplicity, "rotations": np.asarray(eq.rotations),
                           **report.as_dict()})
    return clean({"schema": SCHEMA, "system": system_dict(system), "mean_motion": system.mean_motion,
                  "units": {"gamma": "mass·length²", "frequencies": "omega0 (rad per radian of orbit)",
                            "stiffness": "N·m/rad" if system.mean_motion else "omega0²·mass·length²",
                            **({"as_built": "each equilibrium's as_built.units"} if system.as_built else {})},
                  "complete": bool(result.complete), "complete_searched": bool(result.complete_searched),
                  "incompleteness": result.incompleteness, "diagnostics": list(result.diagnostics),
                  "equilibria": equilibria})


def stability_rows(doc: dict) -> list[list]:
    """The CSV rows (columns :data:`STABILITY_CSV`) of one file's stability document."""
    return [[e["id"], ";".join(e["families"]), e["branch"], e["stability"]["verdict"],
             e["stability"]["negative_modes"], e["stability"]["min_gamma_eigenvalue"],
             e["inertia"]["criterion"], max(e["pencil"]["growth_rates"], default=0.0),
             ";".join(f"{f:.6g}" for f in e["pencil"]["frequencies"])] for e in doc["equilibria"]]
