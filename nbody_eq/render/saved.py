"""A saved solve document (``nbody-eq solve --format json``) read back as a
:class:`~nbody_eq.equilibria.enumerate.SolveResult` for ``--from``, trusting nothing in it (a solve/5
document's table of equilibria is first unpacked into the solve/4 objects: :func:`documents.unpack`).

The file is read with the limits of a configuration file (:func:`nbody_eq.config.read_bounded_text`:
a regular file, at most MAX_SAVED_BYTES) and must be strict JSON (no NaN or Infinity, every number
finite).  It is reused only for the system it was computed for (its fingerprint), and every listed
equilibrium is checked against that system before anything is done with it:

- its id is a canonical id (``E0018``), listed once;
- each rotation is a rotation: orthonormal with det +1 to ROTATION_TOL;
- it is an equilibrium: the residual of (2.3-1) and the off-diagonality of the system inertia
  (recomputed, never read) are below RESIDUAL_TOL;
- its families are those its geometry allows, its multiplicity the system's;
- its verdict and its interference pairs are recomputed, and must be the saved ones;
- its ``certificate`` (solve/4) has the documented form (a known method, bounds null or finite and
  non-negative, a certified one with a radius, an α-certificate with α below ALPHA_0); an α-certificate of
  a fully spatial equilibrium is recomputed from the saved attitude (:func:`_reverified`) and must still
  certify it — the recomputed one is kept.  solve/3 and solve/2 documents carry none (``None``).

What the document says about the search itself (the branch summary, continua, completeness) cannot be
checked without solving again; it is checked for consistency only (a document that claims to be
complete has every branch complete).  Every refusal is one :class:`~nbody_eq.errors.ConfigError`
naming the file, the equilibrium and why (exit 2).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from nbody_eq.equilibria import FAMILIES
from nbody_eq.equilibria.enumerate import (
    BranchSummary,
    Continuum,
    Equilibrium,
    FamilyScope,
    SolveResult,
    attach_interference,
    attach_stability,
)
from nbody_eq.equilibria.equivalence import multiplicity
from nbody_eq.errors import ConfigError
from nbody_eq.model import System
from nbody_eq.render.documents import SAVED_SCHEMAS, SOLVE_SCHEMA, TableError, fingerprint, unpack
from nbody_eq.tolerances import RESIDUAL_TOL, ROTATION_TOL

MAX_SAVED_BYTES = 256 * 2**20  # a solve document of MAX_EQUILIBRIA classes of a few bodies fits
_CANONICAL_ID = re.compile(r"E\d{4,}")


class _Refusal(Exception):
    """Internal: why one part of the document is refused (becomes a ConfigError naming the file and
    ``field``, when given, else the part being read)."""

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.field = field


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
    """The solve result saved in ``path`` for ``system``, every equilibrium verified (module docstring).

    Parameters
    ----------
    path : str
        A ``solve --format json`` document (solve/5 down to solve/2).
    system : System
        The system it must belong to.

    Returns
    -------
    SolveResult
        The saved result.

    Raises
    ------
    ConfigError
        Naming the file and the problem.
    """
    from nbody_eq.config import read_bounded_text

    text = read_bounded_text(path, limit=MAX_SAVED_BYTES, what="JSON document")
    try:
        doc = _parse(text)
    except _Refusal as exc:
        raise ConfigError(str(exc), file=path) from None
    if not isinstance(doc, dict) or doc.get("schema") not in SAVED_SCHEMAS:
        found = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise ConfigError(f"expected a '{SOLVE_SCHEMA}' document (from 'nbody-eq solve FILE --format json'); "
                          f"found {str(found)[:60]!r}", file=path)
    try:
        doc = unpack(doc)  # solve/5 writes its equilibria as a table
    except TableError as exc:
        raise ConfigError(str(exc), file=path) from None
    except RecursionError:
        raise ConfigError("equilibria: not a solve document (its table is nested too deeply)", file=path) \
            from None
    saved_system = doc.get("system") if isinstance(doc.get("system"), dict) else {}
    saved = saved_system.get("fingerprint")
    if saved != fingerprint(system):
        here = system.config.source if system.config else system.name
        name = str(saved_system.get("name"))[:60]
        raise ConfigError(f"the saved result belongs to another system ('{name}', fingerprint "
                          f"{str(saved)[:20]}) than {here} (fingerprint {fingerprint(system)}); "
                          "solve it again", file=path, field="system")
    as_built = system.as_built  # its equilibria are critical points of V, not solutions of (2.3-1)
    field = "equilibria"
    try:
        listed = _list(doc, "equilibria")
        mult = None if as_built else multiplicity(system)  # as built: per class (checked with the physics)
        entries: list[_Entry] = []
        ids: set[str] = set()
        for k, e in enumerate(listed):
            field = f"equilibria[{k}]"
            entry = _entry(system, e, mult)
            if entry.id in ids:
                raise _Refusal(f"equilibrium {entry.id}: listed twice")
            ids.add(entry.id)
            entries.append(entry)
        field = "equilibria"
        equilibria = _as_built_verified(system, entries) if as_built else \
            _reverified(system, _verified(system, entries, mult))
        field = "summary"
        summary = tuple(BranchSummary(str(s["family"]), str(s["branch"]), int(s["tuples"]), str(s["method"]),
                                      _bool(s["complete"]), s.get("certificate"), int(s.get("continua", 0)),
                                      _count(s.get("certified_distinct")),
                                      _proof(s.get("proof"), _bool(s["complete"])))
                        for s in _list(doc, "summary"))
        field = "continua"
        continua = tuple(Continuum(str(c["family"]), str(c["branch"]), str(c["kind"]), str(c["description"]),
                                   {k: v for k, v in c.items() if k not in ("family", "branch", "kind",
                                                                            "description")})
                         for c in _list(doc, "continua"))
        field = "scope"
        scope = tuple(FamilyScope(str(s["family"]), _bool(s["searched"]), s.get("reason"),
                                  _proof(s.get("proof"), _bool(s["searched"])),
                                  _count(s.get("certified_distinct")))
                      for s in _list(doc, "scope"))
        # solve/2 said complete
        field = "complete" if doc["schema"] == "nbody-eq/solve/2" else "complete_searched"
        complete = _bool(doc[field])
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
        raise ConfigError(str(exc), file=path, field=exc.field or field) from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        what = f"missing key {exc}" if isinstance(exc, KeyError) else f"{exc.__class__.__name__}: {exc}"
        raise ConfigError(f"damaged solve document ({what[:120]})", file=path, field=field) from None
    return _recomputed(path, result, [e.verdict for e in entries], [e.interference for e in entries],
                       stability=not as_built)  # as built: verdicts recomputed and compared already


def _list(doc: dict, key: str) -> list:
    value = doc[key]
    if not isinstance(value, list):
        raise _Refusal(f"expected a list; found {type(value).__name__}")
    return value


def _bool(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _Refusal(f"expected true or false; found {str(value)[:40]!r}")
    return value


@dataclass(frozen=True)
class _Entry:
    """One listed equilibrium as saved, checked for form (its physics is checked by :func:`_verified`)."""

    id: str
    rotations: np.ndarray
    families: tuple[str, ...]
    branch: str
    verdict: str | None
    interference: frozenset | None
    certificate: dict | None = None
    multiplicity: int | str | None = None


def _entry(system: System, e: Any, mult: int | str) -> _Entry:
    """The form of one listed equilibrium: a canonical id, n finite 3x3 matrices, known families, the
    system's multiplicity."""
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
    families = e["families"]
    if not isinstance(families, list) or not families or any(f not in FAMILIES for f in families):
        raise _Refusal(f"{where}: families {str(families)[:80]} are not a list of {', '.join(FAMILIES)}")
    if mult is None:  # as built: a class size, or "continuous" (checked against the free spins later)
        m = e["multiplicity"]
        if m != "continuous" and (isinstance(m, bool) or not isinstance(m, int) or m < 1):
            raise _Refusal(f"{where}: multiplicity {str(m)[:40]} is not a count >= 1 or 'continuous'")
    elif e["multiplicity"] != mult:
        raise _Refusal(f"{where}: multiplicity {str(e['multiplicity'])[:40]} is not the system's ({mult})")
    verdict = e.get("verdict")
    if verdict is not None and not isinstance(verdict, str):
        raise _Refusal(f"{where}: verdict {str(verdict)[:40]!r} is not a verdict")
    inter = e.get("interference")
    pairs = None if inter is None else frozenset(tuple(str(x) for x in p) for p in inter)
    return _Entry(eid, rotations, tuple(f for f in FAMILIES if f in families), str(e["branch"]), verdict,
                  pairs, _certificate(where, e.get("certificate")), e["multiplicity"])


_PROOFS = ("proven", "accounted", "none")


def _certificate(where: str, c: Any) -> dict | None:
    """The form of a saved certificate (docs/schema.md), or None when there is none."""
    from nbody_eq.homotopy.alpha import ALPHA_0, METHODS

    if c is None:
        return None
    if not isinstance(c, dict):
        raise _Refusal(f"{where}: certificate is not a mapping; found {type(c).__name__}")
    method, real = c.get("method"), c.get("real")
    if method not in METHODS or real not in ("proven", "numerical"):
        raise _Refusal(f"{where}: certificate method {str(method)[:40]!r} / real {str(real)[:40]!r}: "
                       f"expected one of {', '.join(METHODS)} / proven or numerical")
    out = {"method": method}
    for key in ("alpha", "beta", "gamma", "radius"):
        v = c.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0):
            raise _Refusal(f"{where}: certificate {key} {str(v)[:40]!r} is not null or a number >= 0")
        out[key] = None if v is None else float(v)
    out["real"] = real
    if (method == "none") != (out["radius"] is None) or (method == "none" and real == "proven"):
        raise _Refusal(f"{where}: certificate {method!r} with radius {out['radius']} and real {real!r}: a "
                       "certified solution has a radius, an uncertified one neither a radius nor a proof")
    if method == "alpha-theory" and not (out["alpha"] is not None and out["alpha"] < ALPHA_0):
        raise _Refusal(f"{where}: α-certificate with alpha {out['alpha']}: not below {ALPHA_0:.6f}")
    return out


def _proof(value: Any, complete: bool) -> str:
    """A saved ``proof``: one of _PROOFS, "proven" only where complete (absent in solve/3: "none")."""
    if value is None:
        return "none"
    if value not in _PROOFS or (value == "proven" and not complete):
        raise _Refusal(f"proof {str(value)[:40]!r}: expected one of {', '.join(_PROOFS)} (proven only when "
                       "complete)")
    return value


def _count(value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise _Refusal(f"certified_distinct {str(value)[:40]!r}: expected null or a count >= 0")
    return value


def _reverified(system: System, equilibria: tuple[Equilibrium, ...]) -> tuple[Equilibrium, ...]:
    """The equilibria with the α-certificate of every fully spatial one recomputed from its saved
    attitude, in the spatial solver's coordinates (docs/physics.md); one that no longer certifies is
    refused.  The other certificates cannot be recomputed without the branch's own system."""
    from dataclasses import replace

    from nbody_eq.equilibria.spatial import family_of, spatial_system, unknowns
    from nbody_eq.homotopy.alpha import PointCertificates, certify_points

    picked = [k for k, e in enumerate(equilibria) if e.families == ("spatial",) and e.certificate
              and e.certificate["method"] == "alpha-theory"]
    if not picked:
        return equilibria
    try:
        order, fam = family_of(system)
    except (ValueError, AssertionError):
        raise _Refusal(f"equilibrium {equilibria[picked[0]].id}: an α-certificate of a spatial equilibrium "
                       "of a system without a spatial parameter family", field=f"equilibria[{picked[0]}]"
                       ) from None
    R = np.array([equilibria[k].rotations for k in picked])[:, order]
    fresh = PointCertificates.of_alpha(certify_points(spatial_system(fam.A_blocks()).forms, unknowns(R)))
    out = list(equilibria)
    for j, k in enumerate(picked):
        if not fresh.certified[j]:
            raise _Refusal(f"equilibrium {equilibria[k].id}: its α-certificate does not hold for its saved "
                           "attitude, recomputed", field=f"equilibria[{k}]")
        out[k] = replace(equilibria[k], certificate=fresh.record(j))
    return tuple(out)


def _verified(system: System, entries: list[_Entry], mult: int | str) -> tuple[Equilibrium, ...]:
    """The entries as equilibria, once every one is a rotation tuple that is an equilibrium of
    ``system`` in the families it claims (checked for all entries at once; the first failure in list
    order is refused, naming the entry)."""
    from nbody_eq.equilibria.enumerate import geometric_families
    from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual

    if not entries:
        return ()
    R = _rotations(system, entries)
    residual, off = relative_residual(system, R), inertia_off_diagonality(system, R)
    # the geometry allows the families without the bodies' normals (the same for every tuple of a class),
    # and the representative meets those with the normals (its class meets at least these)
    plain, restricted = geometric_families(system, R, with_normals=False), geometric_families(system, R)

    out = []
    for k, e in enumerate(entries):
        if not residual[k] < RESIDUAL_TOL:
            raise _refuse(entries, k, f"not an equilibrium of this system (relative residual of the "
                          f"equilibrium conditions {residual[k]:.2e} > {RESIDUAL_TOL:g})")
        if not off[k] < RESIDUAL_TOL:
            raise _refuse(entries, k, f"not an equilibrium of this system (the system inertia is not "
                          f"diagonal in orbit axes: {off[k]:.2e} > {RESIDUAL_TOL:g})")
        _check_families(e, k, plain[k], restricted[k])
        rotations = e.rotations.copy()
        rotations.setflags(write=False)
        out.append(Equilibrium(id=e.id, rotations=rotations, families=e.families, multiplicity=mult,
                               residual=float(residual[k]), off_diagonality=float(off[k]), branch=e.branch,
                               certificate=e.certificate))
    return tuple(out)


def _refuse(entries: list[_Entry], k: int, why: str) -> _Refusal:
    return _Refusal(f"equilibrium {entries[k].id}: {why}", field=f"equilibria[{k}]")


def _rotations(system: System, entries: list[_Entry]) -> np.ndarray:
    """The entries' rotations (m, n, 3, 3), once each is orthonormal with det +1 (to ROTATION_TOL)."""
    R = np.array([e.rotations for e in entries])  # (m, n, 3, 3)
    gram = np.abs(np.einsum("mnki,mnkj->mnij", R, R) - np.eye(3)).max(axis=(2, 3))  # (m, n)
    det = np.linalg.det(R)
    names = [b.name for b in system.bodies]
    for k in range(len(entries)):
        for i in range(system.n):
            if gram[k, i] > ROTATION_TOL:
                raise _refuse(entries, k, f"the rotation of body '{names[i]}' is not orthonormal "
                              f"(|RᵀR − E| = {gram[k, i]:.2e} > {ROTATION_TOL:g})")
            if abs(det[k, i] - 1.0) > ROTATION_TOL:
                raise _refuse(entries, k, f"the rotation of body '{names[i]}' has determinant "
                              f"{det[k, i]:.12g}, not +1")
    return R


def _check_families(e: _Entry, k: int, plain: np.ndarray, restricted: np.ndarray) -> None:
    """The saved families are those the attitude allows (``plain``: without the bodies' normals) and at
    least those it meets (``restricted``)."""
    from nbody_eq.equilibria import GEOMETRIC_FAMILIES

    allowed = {f for f, m in zip(GEOMETRIC_FAMILIES, plain, strict=True) if m} or {"spatial"}
    least = {f for f, m in zip(GEOMETRIC_FAMILIES, restricted, strict=True) if m}
    if not least <= set(e.families) <= allowed or allowed == {"spatial"} != set(e.families):
        raise _Refusal(f"equilibrium {e.id}: families {', '.join(e.families)} are not those of its "
                       f"attitude ({', '.join(sorted(allowed, key=FAMILIES.index))})",
                       field=f"equilibria[{k}]")


def _as_built_verified(system: System, entries: list[_Entry]) -> tuple[Equilibrium, ...]:
    """The entries of a mechanism as built (docs/physics.md) as equilibria, once each is a state of the
    built joints (its attitudes reachable through them), a critical point of V (the relative residual of
    ∇V below AS_BUILT_RESIDUAL_TOL), in the families its geometry allows, with the multiplicity its free
    spins give; its Krawczyk certificate, verdict and joint loads recomputed — a saved proof that no
    longer proves, or a saved verdict that differs, is refused.  The recomputed certificate is kept."""
    from dataclasses import replace

    from nbody_eq.equilibria.as_built import recheck
    from nbody_eq.equilibria.enumerate import geometric_families

    if not entries:
        return ()
    R = _rotations(system, entries)
    plain, restricted = geometric_families(system, R, with_normals=False), geometric_families(system, R)
    checked = recheck(system, R)
    if checked.unreachable is not None:
        k, error = checked.unreachable
        raise _refuse(entries, k, f"its attitudes are not reachable through the joints as built "
                      f"(|ΔR| = {error:.2e})")
    out = []
    for k, e in enumerate(entries):
        eq = checked.equilibria[k]
        if not eq.residual < checked.tolerance:
            raise _refuse(entries, k, f"not an equilibrium of the mechanism as built (relative residual of "
                          f"grad V {eq.residual:.2e} > {checked.tolerance:g})")
        _check_families(e, k, plain[k], restricted[k])
        if (e.multiplicity == "continuous") != (eq.multiplicity == "continuous"):
            raise _refuse(entries, k, f"multiplicity {e.multiplicity}: the mechanism "
                          f"{'has' if eq.multiplicity == 'continuous' else 'has no'} free spin")
        if e.certificate is not None and e.certificate["method"] != "none" \
                and eq.certificate["method"] == "none":
            raise _refuse(entries, k, f"its {e.certificate['method']} certificate does not hold for its "
                          "saved attitude, recomputed")
        if e.verdict is not None and eq.stability is not None and e.verdict != eq.stability.verdict.value:
            raise _refuse(entries, k, f"the saved verdict '{e.verdict[:40]}' is not the verdict of its "
                          f"attitude, recomputed: '{eq.stability.verdict.value}'")
        out.append(replace(eq, id=e.id, families=e.families, branch=e.branch,
                           multiplicity=e.multiplicity))
    return tuple(out)


def _recomputed(path: str, result: SolveResult, verdicts: list, pairs: list, *, stability: bool = True
                ) -> SolveResult:
    """``result`` with its verdicts (``stability``) and interference pairs recomputed; a saved one that
    differs is refused, naming the equilibrium."""
    if not result.equilibria:
        return result
    if stability:
        result = attach_stability(result)
    if any(b.shape is not None for b in result.system.bodies):
        result = attach_interference(result)
    for k, (e, verdict, pair) in enumerate(zip(result.equilibria, verdicts, pairs, strict=True)):
        field = f"equilibria[{k}]"
        if stability and verdict is not None and verdict != e.verdict.value:
            raise ConfigError(f"equilibrium {e.id}: the saved verdict '{verdict[:40]}' is not the verdict of "
                              f"its attitude, recomputed: '{e.verdict.value}'", file=path, field=field)
        have = frozenset(e.interference or ())
        if pair is not None and pair != have:
            raise ConfigError(f"equilibrium {e.id}: the saved interference pairs are not those of its "
                              f"attitude ({', '.join('+'.join(p) for p in sorted(have)) or 'none'})",
                              file=path, field=field)
    return result
