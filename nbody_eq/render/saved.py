"""A saved solve document (``nbody-eq solve --format json``) read back as a
:class:`~nbody_eq.equilibria.enumerate.SolveResult` for ``--from``, trusting nothing in it.

The file is read with the limits of a configuration file (:func:`nbody_eq.config.read_bounded_text`:
a regular file, at most MAX_SAVED_BYTES) and must be strict JSON (no NaN or Infinity, every number
finite).  It is reused only for the system it was computed for (its fingerprint), and every listed
equilibrium is checked against that system before anything is done with it:

- its id is a canonical id (``E0018``), listed once;
- each rotation is a rotation: orthonormal with det +1 to ROTATION_TOL;
- it is an equilibrium: the residual of (2.3-1) and the off-diagonality of the system inertia
  (recomputed, never read) are below RESIDUAL_TOL;
- its families are those its geometry allows, its multiplicity the system's;
- its verdict and its interference pairs are recomputed, and must be the saved ones.

What the document says about the search itself (the branch summary, continua, completeness) cannot be
checked without solving again; it is checked for consistency only (a document that claims to be
complete has every branch complete).  Every refusal is one :class:`~nbody_eq.errors.ConfigError`
naming the file, the equilibrium and why (exit 2).
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

import numpy as np

from nbody_eq.equilibria.enumerate import (
    BranchSummary,
    Continuum,
    Equilibrium,
    FamilyScope,
    SolveResult,
    attach_interference,
    attach_stability,
)
from nbody_eq.errors import ConfigError
from nbody_eq.model import System
from nbody_eq.render.documents import SOLVE_SCHEMA, fingerprint
from nbody_eq.tolerances import RESIDUAL_TOL, ROTATION_TOL

MAX_SAVED_BYTES = 256 * 2**20  # a solve document of MAX_EQUILIBRIA classes of a few bodies fits
_CANONICAL_ID = re.compile(r"E\d{4,}")


class _Refusal(Exception):
    """Internal: why one part of the document is refused (becomes a ConfigError naming the file)."""


def _finite_float(text: str) -> float:
    x = float(text)
    if not math.isfinite(x):
        raise _Refusal(f"number {text[:40]} is out of range (not a finite double)")
    return x


def _no_constants(name: str) -> float:
    raise _Refusal(f"{name} is not a number (a saved document has only finite numbers)")


def _parse(text: str) -> Any:
    try:
        return json.loads(text, parse_float=_finite_float, parse_constant=_no_constants)
    except json.JSONDecodeError as exc:
        raise _Refusal(f"not a JSON document (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    except RecursionError:
        raise _Refusal("not a solve document (nested too deeply)") from None
    except ValueError as exc:  # an integer of more than 4300 digits
        raise _Refusal(f"not a solve document ({str(exc)[:80]})") from None


def read_saved(path: str, system: System) -> SolveResult:
    """The solve result saved in ``path`` for ``system``, every equilibrium verified (module
    docstring); raises :class:`~nbody_eq.errors.ConfigError` naming the file and the problem."""
    from nbody_eq.config import read_bounded_text

    text = read_bounded_text(path, limit=MAX_SAVED_BYTES, what="JSON document")
    try:
        doc = _parse(text)
    except _Refusal as exc:
        raise ConfigError(str(exc), file=path) from None
    if not isinstance(doc, dict) or doc.get("schema") != SOLVE_SCHEMA:
        found = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise ConfigError(f"expected a '{SOLVE_SCHEMA}' document (from 'nbody-eq solve FILE --format json'); "
                          f"found {str(found)[:60]!r}", file=path)
    saved_system = doc.get("system") if isinstance(doc.get("system"), dict) else {}
    saved = saved_system.get("fingerprint")
    if saved != fingerprint(system):
        here = system.config.source if system.config else system.name
        name = str(saved_system.get("name"))[:60]
        raise ConfigError(f"the saved result belongs to another system ('{name}', fingerprint "
                          f"{str(saved)[:20]}) than {here} (fingerprint {fingerprint(system)}); "
                          "solve it again", file=path, field="system")
    field = "equilibria"
    try:
        listed = _list(doc, "equilibria")
        equilibria, verdicts, pairs = [], [], []
        ids: set[str] = set()
        for k, e in enumerate(listed):
            field = f"equilibria[{k}]"
            eq, verdict, pair = _equilibrium(system, e)
            if eq.id in ids:
                raise _Refusal(f"equilibrium {eq.id}: listed twice")
            ids.add(eq.id)
            equilibria.append(eq)
            verdicts.append(verdict)
            pairs.append(pair)
        field = "summary"
        summary = tuple(BranchSummary(str(s["family"]), str(s["branch"]), int(s["tuples"]), str(s["method"]),
                                      _bool(s["complete"]), s.get("certificate"), int(s.get("continua", 0)))
                        for s in _list(doc, "summary"))
        field = "continua"
        continua = tuple(Continuum(str(c["family"]), str(c["branch"]), str(c["kind"]), str(c["description"]),
                                   {k: v for k, v in c.items() if k not in ("family", "branch", "kind",
                                                                            "description")})
                         for c in _list(doc, "continua"))
        field = "scope"
        scope = tuple(FamilyScope(str(s["family"]), _bool(s["searched"]), s.get("reason"))
                      for s in _list(doc, "scope"))
        field = "complete"
        complete = _bool(doc["complete"])
        if complete and not all(s.complete for s in summary):
            raise _Refusal("true, but the summary has a branch that is not complete")
        field = "diagnostics"
        diagnostics = tuple(str(d) for d in _list(doc, "diagnostics"))
        field = "notes"
        notes = tuple(str(d) for d in _list(doc, "notes"))
        field = "total"
        total = doc.get("total")
        if total is not None and (not isinstance(total, int) or total < len(equilibria)):
            raise _Refusal(f"expected a count of at least {len(equilibria)} (the listed equilibria); "
                           f"found {str(total)[:40]}")
        seed = doc.get("seed", 0)
        result = SolveResult(system, tuple(equilibria), continua, summary, complete, diagnostics, notes,
                             scope, int(seed) if isinstance(seed, int) else 0,
                             None if total == len(equilibria) else total)
    except _Refusal as exc:
        raise ConfigError(str(exc), file=path, field=field) from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        what = f"missing key {exc}" if isinstance(exc, KeyError) else f"{exc.__class__.__name__}: {exc}"
        raise ConfigError(f"damaged solve document ({what[:120]})", file=path, field=field) from None
    return _recomputed(path, result, verdicts, pairs)


def _list(doc: dict, key: str) -> list:
    value = doc[key]
    if not isinstance(value, list):
        raise _Refusal(f"expected a list; found {type(value).__name__}")
    return value


def _bool(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _Refusal(f"expected true or false; found {str(value)[:40]!r}")
    return value


def _equilibrium(system: System, e: Any) -> tuple[Equilibrium, str | None, frozenset | None]:
    """One listed equilibrium, checked against ``system`` (its saved verdict and interference pairs
    are returned to be compared with the recomputed ones)."""
    from nbody_eq.equilibria import FAMILIES, GEOMETRIC_FAMILIES
    from nbody_eq.equilibria.enumerate import geometric_families
    from nbody_eq.equilibria.equivalence import multiplicity
    from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual

    if not isinstance(e, dict):
        raise _Refusal(f"expected an equilibrium (a mapping); found {type(e).__name__}")
    eid = e["id"]
    if not isinstance(eid, str) or not _CANONICAL_ID.fullmatch(eid):
        raise _Refusal(f"id {str(eid)[:40]!r} is not an equilibrium id (E0001, E0002, ...)")
    where = f"equilibrium {eid}"
    rotations = np.asarray(e["rotations"], dtype=float)
    if rotations.shape != (system.n, 3, 3):
        raise _Refusal(f"{where}: expected {system.n} rotations of 3x3; found shape {rotations.shape}")
    if not np.isfinite(rotations).all():
        raise _Refusal(f"{where}: its rotations are not all finite numbers")
    names = [b.name for b in system.bodies]
    gram = np.abs(np.einsum("nki,nkj->nij", rotations, rotations) - np.eye(3)).max(axis=(1, 2))
    det = np.abs(np.linalg.det(rotations) - 1.0)
    for i in range(system.n):
        if gram[i] > ROTATION_TOL:
            raise _Refusal(f"{where}: the rotation of body '{names[i]}' is not orthonormal "
                           f"(|RᵀR − E| = {gram[i]:.2e} > {ROTATION_TOL:g})")
        if det[i] > ROTATION_TOL:
            raise _Refusal(f"{where}: the rotation of body '{names[i]}' has determinant "
                           f"{np.linalg.det(rotations[i]):.12g}, not +1")
    residual = float(relative_residual(system, rotations))
    off = float(inertia_off_diagonality(system, rotations))
    if not residual < RESIDUAL_TOL:
        raise _Refusal(f"{where}: not an equilibrium of this system (relative residual of the equilibrium "
                       f"conditions {residual:.2e} > {RESIDUAL_TOL:g})")
    if not off < RESIDUAL_TOL:
        raise _Refusal(f"{where}: not an equilibrium of this system (the system inertia is not diagonal in "
                       f"orbit axes: {off:.2e} > {RESIDUAL_TOL:g})")
    families = e["families"]
    if not isinstance(families, list) or not families or any(f not in FAMILIES for f in families):
        raise _Refusal(f"{where}: families {str(families)[:80]} are not a list of {', '.join(FAMILIES)}")
    # the geometry allows the families without the bodies' normals (the same for every tuple of a class)
    # and the representative meets those with the normals (the class meets at least these)
    def met(with_normals: bool) -> set[str]:
        member = geometric_families(system, rotations, with_normals=with_normals)[0]
        return {f for f, m in zip(GEOMETRIC_FAMILIES, member, strict=True) if m}

    plain, restricted = met(False), met(True)
    allowed = plain | ({"spatial"} if not plain else set())
    if not (restricted <= set(families) <= allowed) or not plain and "spatial" not in families:
        raise _Refusal(f"{where}: families {', '.join(families)} are not those of its attitude "
                       f"({', '.join(sorted(allowed, key=FAMILIES.index)) or 'none'})")
    mult = multiplicity(system)
    if e["multiplicity"] != mult:
        raise _Refusal(f"{where}: multiplicity {str(e['multiplicity'])[:40]} is not the system's ({mult})")
    verdict = e.get("verdict")
    if verdict is not None and not isinstance(verdict, str):
        raise _Refusal(f"{where}: verdict {str(verdict)[:40]!r} is not a verdict")
    inter = e.get("interference")
    pairs = None if inter is None else frozenset(tuple(str(x) for x in p) for p in inter)
    rotations.setflags(write=False)
    return (Equilibrium(id=eid, rotations=rotations, families=tuple(f for f in FAMILIES if f in families),
                        multiplicity=mult, residual=residual, off_diagonality=off, branch=str(e["branch"])),
            verdict, pairs)


def _recomputed(path: str, result: SolveResult, verdicts: list, pairs: list) -> SolveResult:
    """``result`` with its verdicts and interference pairs recomputed; a saved one that differs is
    refused, naming the equilibrium."""
    if not result.equilibria:
        return result
    result = attach_stability(result)
    if any(b.shape is not None for b in result.system.bodies):
        result = attach_interference(result)
    for k, (e, verdict, pair) in enumerate(zip(result.equilibria, verdicts, pairs, strict=True)):
        field = f"equilibria[{k}]"
        if verdict is not None and verdict != e.verdict.value:
            raise ConfigError(f"equilibrium {e.id}: the saved verdict '{verdict[:40]}' is not the verdict of "
                              f"its attitude, recomputed: '{e.verdict.value}'", file=path, field=field)
        have = frozenset(e.interference or ())
        if pair is not None and pair != have:
            raise ConfigError(f"equilibrium {e.id}: the saved interference pairs are not those of its "
                              f"attitude ({', '.join('+'.join(p) for p in sorted(have)) or 'none'})",
                              file=path, field=field)
    return result
