"""What a stability request may ask, checked against the system before any (possibly long) solve:
joints rebuilt (``--joint``), the joint of the smallest stabilising spring (``--min-stiffness``), the
equilibria to explain (``--equilibrium``).  Each bad request is a :class:`~nbody_eq.errors.UsageError`
naming the option."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from nbody_eq.errors import UsageError
from nbody_eq.model import Mechanism, System

if TYPE_CHECKING:
    from nbody_eq.equilibria.enumerate import Equilibrium, SolveResult


def parse_joint_spec(spec: str, system: System) -> tuple[int, Mechanism]:
    """One ``--joint`` rebuild, checked by the config layer exactly as a joint in a file.

    Parameters
    ----------
    spec : str
        ``NAME=hinge,axis=0:0:1,k=2,c=0.1`` (:data:`nbody_eq.config.JOINT_SPEC`).
    system : System
        The system whose joint NAME is rebuilt.

    Returns
    -------
    tuple of (int, Mechanism)
        The joint's index and how it is built instead.
    """
    from nbody_eq.config import parse_joint_spec as parse

    index, (jtype, axes, stiffness, damping) = parse(spec, [j.name for j in system.joints])
    return index, Mechanism(jtype, axes, stiffness, damping)


def joint_overrides(system: System, joint_specs: Sequence[str],
                    min_joint: str | None) -> dict[int, Mechanism]:
    """The joints rebuilt by ``--joint`` (each joint at most once), with ``--min-stiffness``'s joint
    checked to exist.

    Parameters
    ----------
    system : System
        The loaded system.
    joint_specs : sequence of str
        The ``--joint`` values (:func:`parse_joint_spec`).
    min_joint : str or None
        The ``--min-stiffness`` joint, if asked for.

    Returns
    -------
    dict
        Joint index -> :class:`~nbody_eq.model.Mechanism` (empty: every joint as configured).
    """
    overrides: dict[int, Mechanism] = {}
    for spec in joint_specs:
        index, mechanism = parse_joint_spec(spec, system)
        if index in overrides:
            raise UsageError(f"--joint: joint '{system.joints[index].name}' is given twice")
        overrides[index] = mechanism
    names = [j.name for j in system.joints]
    if min_joint is not None and min_joint not in names:
        raise UsageError(f"--min-stiffness: unknown joint '{min_joint}' "
                         f"(joints: {', '.join(names) or 'none'})")
    return overrides


def chosen_equilibria(result: SolveResult, ids: Sequence[str], path: str) -> list[Equilibrium]:
    """The equilibria ``--equilibrium`` names, each once however it is named (e18, E0018), in the
    order first named; every equilibrium when none is named.

    Parameters
    ----------
    result : SolveResult
        The file's equilibria.
    ids : sequence of str
        The ids asked for.
    path : str
        The file, for the message when an id is not listed.

    Returns
    -------
    list of Equilibrium
        The equilibria to explain.
    """
    from nbody_eq.equilibria.enumerate import id_of

    chosen = []
    for eid in dict.fromkeys(id_of(x) or x for x in ids):  # each once, however it is named (e18, E0018)
        e = result.find(eid)
        if e is None:
            have = [x.id for x in result.equilibria]
            raise UsageError(f"--equilibrium: unknown equilibrium '{eid}' for {path} ({len(have)} listed: "
                             f"{', '.join(have[:5])}{', ...' if len(have) > 5 else ''})")
        chosen.append(e)
    return chosen or list(result.equilibria)
