"""The solve pipeline: run the family enumerators, verify every candidate, merge classes of dynamical
equivalence, label families geometrically, number the classes canonically, attach verdicts.

Canonical ids.  Every class gets the id ``E<k>`` from its rank in one canonical order that depends on
the system only — not on the solver's seed, the listing filters or the job count:

1. its *primary family*: the first of :data:`~nbody_eq.equilibria.FAMILIES` whose geometric condition
   it meets (fully spatial classes last);
2. its class key: the dimensionless quantities that define the class (every body's inertia tensor and
   joint points in orbit axes, each scaled by the body's own size; :func:`equivalence.features`),
   averaged over the class and compared lexicographically after rounding to ``KEY_DECIMALS``.

Every family but ``spatial`` is always enumerated (they are cheap next to it), so the ids of the
planar, collinear and single-body classes never depend on which families are listed or whether the
spatial family was searched; spatial classes come after all of them.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from nbody_eq.equilibria import FAMILIES, GEOMETRIC_FAMILIES, Family, FamilyResult
from nbody_eq.equilibria.budget import Budget
from nbody_eq.equilibria.equivalence import equivalence_classes, features, multiplicity
from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual
from nbody_eq.homotopy.alpha import PointCertificates, proof_of
from nbody_eq.model import System
from nbody_eq.tolerances import GEOMETRY_TOL, KEY_DECIMALS, RESIDUAL_TOL, TINY

if TYPE_CHECKING:
    from nbody_eq.stability import StabilityVerdict, Verdict

SPATIAL_MAX_BODIES = 2  # searched by default up to this many bodies (n = 3 on request: minutes, see README)
_ID = re.compile(r"[Ee]?0*(\d+)")


@dataclass(frozen=True)
class Equilibrium:
    """One class of dynamically equivalent equilibrium attitude tuples (docs/physics.md §3)."""

    id: str  # canonical: the same in every command, whatever the seed, filter or job count
    rotations: np.ndarray  # (n, 3, 3): R_i = Θ(i)ᵀ maps body-i components to orbit components
    families: tuple[str, ...]  # every family whose condition the class meets, in canonical order
    multiplicity: int | str  # attitude tuples per class, or "continuous"
    residual: float  # relative residual of (2.3-1) of the representative
    off_diagonality: float  # of the system inertia in orbit axes (zero at an equilibrium, 4.3-5)
    branch: str  # the branch label of the representative
    stability: StabilityVerdict | None = None  # for the system as configured, when computed
    interference: tuple[tuple[str, str], ...] | None = None  # pairs of bodies that overlap; None: not judged
    joints: tuple[dict, ...] | None = None  # as built: per joint its coordinates and loads
    certificate: Mapping | None = None  # the representative's proof (docs/schema.md); None: not computed

    @property
    def certified(self) -> bool:
        """A certificate proves a unique solution near the representative (method other than "none")."""
        return self.certificate is not None and self.certificate.get("method", "none") != "none"

    @property
    def verdict(self) -> Verdict | None:
        """The :class:`~nbody_eq.stability.Verdict`, or None when stability was not computed."""
        return None if self.stability is None else self.stability.verdict

    @property
    def feasible(self) -> bool:
        """No two bodies with shapes pass through each other (True when nothing could be judged)."""
        return not self.interference


@dataclass(frozen=True)
class BranchSummary:
    """What one branch of one family gave, and how it was solved."""

    family: str
    branch: str
    solutions: int  # attitude tuples found (before classes are formed)
    method: str
    complete: bool
    certificate: Mapping | None = None  # homotopy path accounting, when a homotopy was used
    continua: int = 0
    certified_distinct: int | None = None  # distinct solutions the certificates prove (None: unknown)
    proof: str = "none"  # proven | accounted | none (homotopy/alpha.proof_of)


@dataclass(frozen=True)
class Continuum:
    """A positive-dimensional set of equilibria (or a singular point on one), never listed as isolated."""

    family: str
    branch: str
    kind: str
    description: str
    details: Mapping = field(default_factory=dict)  # JSON-ready particulars (ranges, samples, ...)


@dataclass(frozen=True)
class FamilyScope:
    """Whether a family was searched, and if not, why."""

    family: str
    searched: bool
    reason: str | None = None
    proof: str = "none"  # proven: every branch proven; accounted: complete; none: not (searched or complete)
    certified_distinct: int | None = None  # over the family's branches


@dataclass(frozen=True)
class SolveResult:
    """Everything one solve found for one system."""

    system: System
    equilibria: tuple[Equilibrium, ...]
    continua: tuple[Continuum, ...] = ()
    summary: tuple[BranchSummary, ...] = ()
    complete_searched: bool = True  # every searched (and every listed) family certified, candidates verified
    diagnostics: tuple[str, ...] = ()  # problems
    notes: tuple[str, ...] = ()  # information: why a family is impossible for this system
    scope: tuple[FamilyScope, ...] = ()
    seed: int = 0
    total: int | None = None  # classes before listing filters (None: no filter applied)

    def find(self, wanted: str) -> Equilibrium | None:
        """The equilibrium named ``wanted``.

        Parameters
        ----------
        wanted : str
            An id: 'E0018', 'e18' and '18' all name E0018.

        Returns
        -------
        Equilibrium or None
            The listed equilibrium with that id, or None (not an id, or not listed).
        """
        key = id_of(wanted)
        return next((e for e in self.equilibria if e.id == key), None) if key else None

    @property
    def searched(self) -> tuple[str, ...]:
        return tuple(s.family for s in self.scope if s.searched)

    @property
    def complete(self) -> bool:
        """Every equilibrium of the system was found: every family searched and certified complete
        (``complete_searched`` is the narrower claim about the searched families only)."""
        return self.complete_searched and all(s.searched for s in self.scope)

    @property
    def proven(self) -> bool:
        """Every family proven: searched, complete, every listed solution certified and pairwise distinct
        (the ``--require certified`` gate)."""
        return self.complete and all(s.proof == "proven" for s in self.scope)

    @property
    def incompleteness(self) -> str | None:
        """Why the result is not complete, in words for people (None when it is)."""
        return incompleteness(self.scope, self.complete_searched)

    def filtered(self, *, families: Iterable[str] | None = None, branch: str | None = None,
                 stable_only: bool = False, feasible_only: bool = False,
                 ids: Iterable[str] | None = None) -> SolveResult:
        """The same result listing only the equilibria these filters let through (ids unchanged).

        Parameters
        ----------
        families : iterable of str, optional
            Keep the equilibria in at least one of these families.
        branch : str, optional
            Keep those whose branch label contains this text.
        stable_only : bool
            Keep the stable ones only.
        feasible_only : bool
            Keep those without interference only.
        ids : iterable of str, optional
            Keep these ids only (any spelling :meth:`find` accepts).

        Returns
        -------
        SolveResult
            ``self`` when no filter is given; else a copy whose ``total`` remembers the unfiltered count.
        """
        fams = set(families or ())
        wanted = None if ids is None else {self.find(i).id for i in ids if self.find(i) is not None}

        def keep(e: Equilibrium) -> bool:
            from nbody_eq.stability import Verdict

            return ((not fams or bool(fams & set(e.families)))
                    and (branch is None or branch in e.branch)
                    and (not stable_only or e.verdict is Verdict.STABLE)
                    and (not feasible_only or e.feasible)
                    and (wanted is None or e.id in wanted))

        if not (fams or branch or stable_only or feasible_only or ids is not None):
            return self
        total = len(self.equilibria) if self.total is None else self.total
        return replace(self, equilibria=tuple(e for e in self.equilibria if keep(e)), total=total)


FAMILY_WORDS = {"single-body": "single-body equilibria", "planar-x1x2": "planar-x1x2 equilibria",
                "planar-x1x3": "planar-x1x3 equilibria", "planar-x2x3": "planar-x2x3 equilibria",
                "collinear": "collinear equilibria", "spatial": "3-D equilibria"}


def incompleteness(scope: Iterable[FamilyScope], complete_searched: bool) -> str | None:
    """Why a result is not complete, in words for people.

    Parameters
    ----------
    scope : iterable of FamilyScope
        Which families were searched, and why not.
    complete_searched : bool
        Whether every searched family is certified complete.

    Returns
    -------
    str or None
        "incomplete: the 3-D equilibria were not searched (n = 4 > 3 bodies)" and the like, or None when
        every family was searched and certified.
    """
    reasons = [f"the {FAMILY_WORDS.get(s.family, s.family)} were not searched ({_detail(s.reason)})"
               for s in scope if not s.searched]
    if not complete_searched:
        reasons.append("a searched (or requested) family is not certified complete (see diagnostics)")
    return "incomplete: " + "; ".join(reasons) if reasons else None


def _detail(reason: str | None) -> str:
    """A scope reason without the 'not searched' its context already says."""
    text = (reason or "no reason given").removeprefix("not searched").removeprefix(":").strip()
    if text.startswith("not requested ("):
        return text.removeprefix("not requested (").removesuffix(")")
    head, _, tail = text.partition(" (")  # no nested parentheses: 'by default: n = 3 > 2 bodies; …'
    return f"{head}; {tail.removesuffix(')')}" if text.count("(") == 1 and text.endswith(")") else text


def canonical_id(rank: int) -> str:
    """The id of the class of this rank in the canonical order.

    Parameters
    ----------
    rank : int
        0-based rank (:func:`canonical_order`).

    Returns
    -------
    str
        ``E0001`` for rank 0.
    """
    return f"E{rank + 1:04d}"


def id_of(wanted: str) -> str | None:
    """The canonical id that ``wanted`` names, checked without solving.

    Parameters
    ----------
    wanted : str
        'E0018', 'e18' and '18' all name E0018.

    Returns
    -------
    str or None
        The canonical id, or None when ``wanted`` names none.
    """
    m = _ID.fullmatch(wanted.strip())
    return canonical_id(int(m.group(1)) - 1) if m and int(m.group(1)) > 0 else None


# ----------------------------------------------------------------------------------------- geometry
def geometric_families(system: System, rotations: np.ndarray, tol: float = GEOMETRY_TOL,
                       *, with_normals: bool = True) -> np.ndarray:
    """Which geometric families' condition each attitude tuple meets: all CMs and joint points in an
    orbit-frame plane, or on one line through the system CM.

    With ``with_normals``, a body's ``normal`` restricts the families: planar-x1x2 (x1x3, x2x3) also
    needs that body axis along +x3 (+x2, +x1); collinear needs one plane containing the line whose
    normal it is, for every such body.

    Parameters
    ----------
    system : System
        The system (its length scale sets ``tol``'s unit).
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).
    tol : float
        Relative to the length scale (default GEOMETRY_TOL).
    with_normals : bool
        Whether the bodies' ``normal`` restrict the families.

    Returns
    -------
    numpy.ndarray
        (m, 5) boolean, columns in the order of GEOMETRIC_FAMILIES.
    """
    rotations = np.asarray(rotations).reshape(-1, system.n, 3, 3)
    member = np.zeros((len(rotations), len(GEOMETRIC_FAMILIES)), dtype=bool)
    if system.n == 1:
        member[:, 0] = True
        return member
    cms = system.cm_positions(rotations)  # (m, n, 3)
    pts = [cms]
    for i in range(system.n):
        local = system.points_of[i][1:]
        if len(local):
            pts.append(cms[:, i, None, :] + np.einsum("mxa,pa->mpx", rotations[:, i], local))
    P = np.concatenate(pts, axis=1) / system.length_scale  # (m, p, 3), from the system CM
    extent = np.abs(P).max(axis=1)  # (m, 3): extent along each orbit axis
    # one line through the CM: the points' second-moment matrix has rank 1 (a cheap screen: the sum of
    # its principal 2x2 minors vanishes), then every point is parallel to the farthest one
    M = np.einsum("mpx,mpy->mxy", P, P, optimize=True)
    trace = np.einsum("mxx->m", M)
    minors = 0.5 * (trace**2 - np.einsum("mxy,myx->m", M, M))
    candidate = np.nonzero(minors <= tol * trace**2 + TINY)[0]
    line = np.zeros(len(P), dtype=bool)
    direction = np.zeros((len(P), 3))
    Pc = P[candidate]
    far = Pc[np.arange(len(Pc)), np.argmax(np.einsum("mpx,mpx->mp", Pc, Pc), axis=1)]
    direction[candidate] = far / np.maximum(np.linalg.norm(far, axis=1), TINY)[:, None]
    line[candidate] = np.abs(np.cross(Pc, direction[candidate][:, None, :])).max(axis=(1, 2)) <= tol
    # normal_ok[:, p]: every body with a `normal` has it along +x_p
    normal_ok = np.ones((len(rotations), 3), dtype=bool)
    if with_normals:
        for i, body in enumerate(system.bodies):
            if body.normal is not None:
                image = rotations[:, i] @ body.normal  # (m, 3), orbit axes
                normal_ok &= np.abs(image[:, None, :] - np.eye(3)[None]).max(axis=-1) <= tol
    in_plane = (extent <= tol) & normal_ok  # in_plane[:, p]: in the plane with normal x_p
    line_ok = line & np.any((np.abs(direction) <= tol) & normal_ok, axis=1)
    member[:, 1:4] = in_plane[:, [2, 1, 0]]  # planar-x1x2, -x1x3, -x2x3
    member[:, 4] = line_ok
    return member


# ----------------------------------------------------------------------------------------- pipeline
def spatial_scope(system: System, spatial: bool | None,
                  declined: str = "not requested (--no-spatial or --skip)") -> FamilyScope:
    """Whether the spatial family will be searched for this system, and why not.

    Parameters
    ----------
    system : System
        The system.
    spatial : bool or None
        True: search it (up to MAX_SPATIAL_BODIES); False: not; None: by size (SPATIAL_MAX_BODIES).
    declined : str
        The reason recorded when ``spatial`` is False.

    Returns
    -------
    FamilyScope
        The spatial family's scope.
    """
    if system.n == 1:
        return FamilyScope(Family.SPATIAL.value, False, "a single body has only its 24 principal attitudes")
    try:
        from nbody_eq.equilibria import spatial as _spatial  # noqa: F401
    except ImportError:
        return FamilyScope(Family.SPATIAL.value, False, "not available in this version")
    if spatial is False:
        return FamilyScope(Family.SPATIAL.value, False, declined)
    if system.n > _spatial.MAX_SPATIAL_BODIES:
        return FamilyScope(Family.SPATIAL.value, False,
                           f"not searched: n = {system.n} > {_spatial.MAX_SPATIAL_BODIES} bodies")
    if spatial is None and system.n > SPATIAL_MAX_BODIES:
        return FamilyScope(Family.SPATIAL.value, False,
                           f"not searched by default: n = {system.n} > {SPATIAL_MAX_BODIES} bodies "
                           f"(--spatial searches it: minutes)")
    return FamilyScope(Family.SPATIAL.value, True)


def enumerate_families(system: System, *, seed: int = 0, spatial: bool = False, budget: Budget | None = None,
                       skip: Iterable[str] = (), progress: Callable[[str], None] | None = None
                       ) -> list[FamilyResult]:
    """Run every family enumerator that applies to this system, all drawing on one budget of attitude
    tuples.

    Parameters
    ----------
    system : System
        The system (canonical form: :attr:`System.canonical`).
    seed : int
        Seed of the homotopy solver.
    spatial : bool
        Whether the spatial family is searched too.
    budget : Budget, optional
        The attitude tuples all families may build (default :meth:`Budget.for_system`).
    skip : iterable of str
        Families not searched.
    progress : callable, optional
        Receives short messages about long work.

    Returns
    -------
    list of FamilyResult
        One per family searched, in family order.
    """
    skip = set(skip)
    budget = budget if budget is not None else Budget.for_system(system.n)
    if system.n == 1:
        from nbody_eq.equilibria.single_body import single_body_equilibria

        return [single_body_equilibria(system, budget=budget)]
    from nbody_eq.equilibria.collinear import collinear_equilibria
    from nbody_eq.equilibria.planar import planar_equilibria

    results = []
    for family in (Family.PLANAR_X1X2, Family.PLANAR_X1X3, Family.PLANAR_X2X3):
        if family.value in skip:
            continue
        if progress:
            progress(f"{family.value}: enumerating")
        results.append(planar_equilibria(system, family.value, seed=seed, budget=budget, progress=progress))
    if Family.COLLINEAR.value not in skip:
        if progress:
            progress("collinear: enumerating")
        results.append(collinear_equilibria(system, budget=budget))
    if spatial:
        results.append(_spatial_within(system, budget, seed=seed, progress=progress))
    return results


def _spatial_within(system: System, budget: Budget, *, seed: int,
                    progress: Callable[[str], None] | None) -> FamilyResult:
    """The spatial family, searched only when the most attitude tuples it can produce (its generic root
    count, known before any path is tracked) fit the budget; else not searched, because of the limit
    (``complete`` false through its scope; nothing searched was missed: ``complete_searched`` holds)."""
    from nbody_eq.equilibria.spatial import spatial_equilibria, spatial_tuple_bound

    bound = spatial_tuple_bound(system)
    if not budget.admit(bound):
        why = (f"not searched because of the limit: its generic root count, {bound} attitude tuples, "
               f"exceeds the {budget.remaining} left of {budget.limit} ({budget.reason})")
        return FamilyResult.empty(Family.SPATIAL.value, system.n, diagnostics=[f"spatial: {why}"],
                                  unsearched=why)
    if progress:
        progress("spatial: enumerating")
    result = spatial_equilibria(system, seed=seed, progress=progress)
    budget.release(bound - len(result.rotations))
    return result


def solve(system: System, *, families: Iterable[str] | None = None, seed: int = 0, stability: bool = True,
          spatial: bool | None = None, skip: Iterable[str] = (), max_equilibria: int | None = None,
          progress: Callable[[str], None] | None = None, executor=None, proof_budget: int | None = None
          ) -> SolveResult:
    """Every equilibrium of ``system`` the enumerators can certify, one per class of dynamical
    equivalence, numbered canonically.

    Parameters
    ----------
    system : System
        The system (any units: it is solved in its canonical form).
    families : iterable of str, optional
        List only the classes in these families (the ids stay those of the full set).
    seed : int
        Seeds the homotopy solver (the answer does not depend on it).
    stability : bool
        Attach a verdict to every listed equilibrium.
    spatial : bool or None
        Search the spatial family (None: for systems of up to ``SPATIAL_MAX_BODIES`` bodies unless
        ``families`` leaves it out, and whenever ``families`` names it).
    skip : iterable of str
        Leave these families unsearched altogether (their scope says so; the ids are then numbered over
        the searched families only — the spatial family comes last, so skipping it changes no other id).
    max_equilibria : int, optional
        Caps the attitude tuples (equilibria before classes are merged) the solve may build over all
        families (default ``budget.MAX_EQUILIBRIA``, lowered to what fits the memory): a family that would
        exceed it is not enumerated (a diagnostic, ``complete`` and ``complete_searched`` false; the
        spatial family, checked by its generic root count before any path is tracked, is then not searched
        "because of the limit" in its scope: ``complete`` false).
    progress : callable, optional
        Receives short messages about long work.
    executor : nbody_eq.sweep.executors.Executor, optional
        Where the mechanism as built spreads its search's Newton rounds and its proofs (worker
        processes, a Dask cluster); the answer does not depend on it.  Other models ignore it.
    proof_budget : int, optional
        The mechanism as built: boxes of joint angles that its proof of completeness may
        evaluate (default ``as_built.REDUCED_BOXES``).  Other models ignore it.

    Returns
    -------
    SolveResult
        The equilibria, continua, branch summaries, completeness and diagnostics.
    """
    wanted = _check_families(families)
    skipped = _check_families(skip)
    if system.as_built:  # the mechanism as built is the model of the whole solve (issue 20)
        from nbody_eq.equilibria.as_built import solve_as_built

        result = solve_as_built(system, seed=seed, stability=stability, progress=progress, executor=executor,
                                proof_budget=proof_budget)
        result = result.filtered(families=wanted)
        return attach_interference(result) if result.equilibria and any(
            b.shape is not None for b in system.bodies) else result
    if Family.SPATIAL.value in skipped:
        spatial = False
    declined = "not requested (--no-spatial or --skip)"
    if spatial is None and wanted:
        # nothing listed needs it (and no other id depends on it), or the listing asks for it by name
        spatial = Family.SPATIAL.value in wanted
        declined = "not needed for the families listed (--family)"
    scope_spatial = spatial_scope(system, spatial, declined)
    budget = Budget.for_system(system.n, max_equilibria, stability)
    found = enumerate_families(system, seed=seed, spatial=scope_spatial.searched, budget=budget,
                               skip=skipped if system.n > 1 else (), progress=progress)
    proofs = {r.family: _family_proof(r) for r in found}
    scope = tuple(FamilyScope(r.family, r.unsearched is None, r.unsearched, *proofs[r.family]) for r in found
                  if r.family != Family.SPATIAL.value or r.unsearched is not None)
    scope += tuple(FamilyScope(f, False, "not requested (--skip)")
                   for f in FAMILIES[1:5] if f in skipped and system.n > 1)
    if system.n > 1 and Family.SPATIAL.value not in {s.family for s in scope}:
        scope += (replace(scope_spatial, **dict(zip(("proof", "certified_distinct"),
                                                    proofs.get(Family.SPATIAL.value, ("none", None)),
                                                    strict=True))),)
    scope = tuple(sorted(scope, key=lambda s: FAMILIES.index(s.family)))
    diagnostics = [d for r in found for d in r.diagnostics]
    # a family the listing asks for by name but that was not searched: never a complete answer
    unlisted = [s for s in scope if not s.searched and s.family in wanted]
    diagnostics += [f"{s.family}: asked for (--family) but not searched ({_detail(s.reason)})"
                    for s in unlisted]
    continua = tuple(_continuum(c) for r in found for c in r.continua)
    summary = tuple(_branch_summary(s) for r in found for s in r.summary)
    notes = tuple(dict.fromkeys(m for r in found for m in r.notes))  # each note once
    complete = all(r.complete for r in found) and not unlisted
    rotations = np.concatenate([r.rotations for r in found]) if found else np.zeros((0, system.n, 3, 3))
    branches = [b for r in found for b in r.branches]
    source = np.concatenate([np.full(len(r.rotations), FAMILIES.index(r.family)) for r in found]) \
        if found else np.zeros(0, dtype=int)
    certificates = PointCertificates.concat([r.tuple_certificates() for r in found])
    del found  # the concatenated copy is the one kept (halves the peak for 10⁵–10⁶ tuples)
    if progress:
        progress(f"verifying {len(rotations)} attitude tuples and merging them into classes")
    equilibria, more_diagnostics, more_notes, verified = _classes(system, rotations, branches, source,
                                                                  certificates)
    diagnostics += more_diagnostics
    notes = tuple(dict.fromkeys(notes + tuple(more_notes)))
    complete &= verified
    result = SolveResult(system, tuple(equilibria), continua, summary, complete, tuple(diagnostics), notes,
                         scope, seed)
    result = result.filtered(families=wanted)
    if result.equilibria and any(b.shape is not None for b in system.bodies):
        if progress:
            progress(f"interference: which bodies overlap, in {len(result.equilibria)} classes")
        result = attach_interference(result)
    if stability and result.equilibria:
        if progress:
            progress(f"stability: verdicts for {len(result.equilibria)} classes")
        result = attach_stability(result)
    return result


def _check_families(families: Iterable[str] | None) -> tuple[str, ...]:
    wanted = tuple(str(f) for f in families or ())
    unknown = [f for f in wanted if f not in FAMILIES]
    if unknown:
        from nbody_eq.errors import UsageError

        raise UsageError(f"unknown family {unknown[0]!r}; expected one of {', '.join(FAMILIES)}")
    return wanted


def _classes(system: System, rotations: np.ndarray, branches: list[str], source: np.ndarray,
             certificates: PointCertificates | None = None
             ) -> tuple[list[Equilibrium], list[str], list[str], bool]:
    """Verify the candidate tuples, form the classes, and number them canonically; each class carries the
    certificate of its representative tuple (``certificates``, one per tuple; None: none).  Returns the
    equilibria, diagnostics, notes, and whether every candidate verified and every class is resolved."""
    certificates = certificates if certificates is not None else PointCertificates.none(len(rotations))
    diagnostics: list[str] = []
    if len(rotations) == 0:
        return [], diagnostics, [], True
    residual, off, feats, member, plain = _per_tuple_checks(system, rotations)
    bad = (residual >= RESIDUAL_TOL) | (off >= RESIDUAL_TOL) | ~np.isfinite(residual)
    verified = not bad.any()
    if bad.any():
        diagnostics.append(
            f"{int(bad.sum())} candidate tuple(s) failed the verifier (worst relative residual "
            f"{float(np.nanmax(residual)):.2e}); they are not reported")
        keep = ~bad
        rotations, residual, off = rotations[keep], residual[keep], off[keep]
        feats, member, plain, source = feats[keep], member[keep], plain[keep], source[keep]
        certificates = certificates.take(keep)
        branches = [b for b, k in zip(branches, keep, strict=True) if k]
    if len(rotations) == 0:
        return [], diagnostics, [], verified
    # merge only within the verifier's accuracy; pairs it cannot resolve are a diagnostic
    merged = equivalence_classes(system, rotations, feats)
    labels = merged.labels
    diagnostics += merged.diagnostics
    verified &= not merged.diagnostics
    count = int(labels.max()) + 1
    # a class meets a family's condition when one of its tuples does (a `normal` singles out members);
    # it is spatial when it meets none of them even without the normals, and came from the spatial search
    union = np.zeros((count, len(FAMILIES)), dtype=bool)
    for k in range(len(GEOMETRIC_FAMILIES)):
        union[:, k] = np.bincount(labels, weights=member[:, k], minlength=count) > 0
    any_plain = np.bincount(labels, weights=plain, minlength=count) > 0
    from_spatial = np.bincount(labels, weights=source == FAMILIES.index(Family.SPATIAL.value),
                               minlength=count) > 0
    union[:, -1] = ~any_plain & from_spatial
    listed = union.any(axis=1)
    dropped = int((~listed).sum())
    notes = []
    if dropped:  # planar or collinear, but on a branch the bodies' `normal`s exclude (the user's choice)
        notes.append(f"{dropped} equilibrium class(es) found lie on planar or collinear branches that the "
                     "bodies' `normal`s exclude; not listed (remove `normal` to list them)")
    primary = np.argmax(union, axis=1)
    order = canonical_order(labels, feats, primary)
    order = order[listed[order]]
    # representative: a tuple found by the primary family's own enumerator if there is one, then the
    # one with the smallest projection of its attitudes (tuples of a class differ by O(1) there)
    w = np.random.default_rng(2718).uniform(0.5, 1.0, 9 * system.n)
    proj = rotations.reshape(len(rotations), -1) @ w
    foreign = source != primary[labels]
    pick = np.lexsort((proj, foreign, labels))
    first = pick[np.searchsorted(labels[pick], np.arange(count))]
    mult = multiplicity(system)
    equilibria = []
    for rank, c in enumerate(order):
        idx = first[c]
        R = rotations[idx].copy()
        R.setflags(write=False)
        equilibria.append(Equilibrium(
            id=canonical_id(rank), rotations=R,
            families=tuple(f for f, m in zip(FAMILIES, union[c], strict=True) if m), multiplicity=mult,
            residual=float(residual[idx]), off_diagonality=float(off[idx]), branch=branches[idx],
            certificate=certificates.record(idx)))
    return equilibria, diagnostics, list(merged.notes) + notes, verified


def _per_tuple_checks(system: System, rotations: np.ndarray, chunk: int = 8192):
    """Verifier, class features and family membership (with and without the bodies' normals) of every
    tuple, a chunk at a time (the work arrays then stay small; several times faster than whole-array
    passes for 10⁵–10⁶ tuples)."""
    m = len(rotations)
    residual, off = np.empty(m), np.empty(m)
    member = np.empty((m, len(GEOMETRIC_FAMILIES)), dtype=bool)
    plain = np.empty(m, dtype=bool)
    feats = None
    restricted = any(b.normal is not None for b in system.bodies)
    for k in range(0, m, chunk):
        R = rotations[k:k + chunk]
        f = features(system, R)
        if feats is None:
            feats = np.empty((m, f.shape[1]))
        residual[k:k + chunk] = relative_residual(system, R)
        off[k:k + chunk] = inertia_off_diagonality(system, R)
        feats[k:k + chunk] = f
        member[k:k + chunk] = geometric_families(system, R)
        plain[k:k + chunk] = (geometric_families(system, R, with_normals=False) if restricted
                              else member[k:k + chunk]).any(axis=1)
    return residual, off, feats, member, plain


def attach_stability(result: SolveResult) -> SolveResult:
    """The result with a verdict on each listed equilibrium (docs/physics.md §4), batched over all of
    them: the verdict of the system as configured (joint mechanisms from the file).

    Parameters
    ----------
    result : SolveResult
        A solve's result.

    Returns
    -------
    SolveResult
        A copy whose equilibria carry ``stability``.
    """
    from nbody_eq.stability import assess_as_configured

    verdicts = assess_as_configured(result.system, np.array([e.rotations for e in result.equilibria]))
    return replace(result, equilibria=tuple(replace(e, stability=v)
                                            for e, v in zip(result.equilibria, verdicts, strict=True)))


def attach_interference(result: SolveResult) -> SolveResult:
    """The result with, on each listed equilibrium, the pairs of bodies with shapes that pass through
    each other (:mod:`~nbody_eq.equilibria.interference`); bodies without a shape are never judged, and
    with fewer than two shaped bodies no equilibrium is (its ``interference`` stays None: n/a).

    Parameters
    ----------
    result : SolveResult
        A solve's result.

    Returns
    -------
    SolveResult
        A copy whose equilibria carry ``interference``.
    """
    from nbody_eq.equilibria.interference import interference, shaped_pairs

    if not shaped_pairs(result.system):
        return replace(result, equilibria=tuple(replace(e, interference=None) for e in result.equilibria))
    pairs = interference(result.system, np.array([e.rotations for e in result.equilibria]))
    return replace(result, equilibria=tuple(replace(e, interference=p)
                                            for e, p in zip(result.equilibria, pairs, strict=True)))


def _branch_summary(s: Mapping) -> BranchSummary:
    return BranchSummary(family=s["family"], branch=s["branch"], solutions=int(s.get("tuples", 0)),
                         method=s["method"], complete=bool(s["complete"]), certificate=s.get("certificate"),
                         continua=int(s.get("continua", 0)), certified_distinct=_row_count(s),
                         proof=_row_proof(s))


def _row_proof(s: Mapping) -> str:
    """A summary row's ``proof``: the enumerator's, else "proven" for a family its geometry rules out
    (nothing to certify), else from ``complete`` alone (accounted / none)."""
    if "proof" in s:
        return str(s["proof"])
    complete = bool(s["complete"])
    return "proven" if complete and str(s["method"]).startswith("impossible") else proof_of(complete, 0, 1)


def _row_count(s: Mapping) -> int | None:
    """A summary row's ``certified_distinct``: the enumerator's, 0 for a family its geometry rules out,
    else None (unknown)."""
    if s.get("certified_distinct") is not None:
        return int(s["certified_distinct"])
    return 0 if str(s["method"]).startswith("impossible") else None


def _family_proof(r: FamilyResult) -> tuple[str, int | None]:
    """A family's ``proof`` (proven when complete and every branch is; accounted when complete; none)
    and its certified-distinct count over the branches (None when a branch gave none)."""
    if r.unsearched is not None or not r.complete:
        proof = "none"
    else:
        proof = "proven" if all(_row_proof(s) == "proven" for s in r.summary) else "accounted"
    counts = [_row_count(s) for s in r.summary]
    return proof, (None if any(c is None for c in counts) else int(sum(counts)))


def _continuum(c: Mapping) -> Continuum:
    details = {k: v for k, v in c.items() if k not in ("family", "branch", "kind", "description")}
    return Continuum(family=c.get("family", ""), branch=c.get("branch", ""), kind=c.get("kind", ""),
                     description=c.get("description", ""), details=details)


def solve_system(system: System, *, seed: int = 0, stability: bool = True,
                 families: tuple[str, ...] | None = None, spatial: bool | None = None,
                 max_equilibria: int | None = None) -> SolveResult:
    """Former name of :func:`solve` (kept for callers of 0.1).

    Parameters
    ----------
    system, seed, stability, families, spatial, max_equilibria
        As for :func:`solve`.

    Returns
    -------
    SolveResult
        What :func:`solve` returns.
    """
    return solve(system, families=families, seed=seed, stability=stability, spatial=spatial,
                 max_equilibria=max_equilibria)


def canonical_order(labels: np.ndarray, feats: np.ndarray, primary: np.ndarray) -> np.ndarray:
    """The classes in the one order ids are given by (rank k is E000k+1): primary family (its index in
    family order), then the class key — the mean of its tuples' dimensionless features, rounded to
    KEY_DECIMALS.

    Parameters
    ----------
    labels : numpy.ndarray
        (N,) the class of each tuple.
    feats : numpy.ndarray
        (N, f) the tuples' dimensionless features.
    primary : numpy.ndarray
        (count,) each class's primary family index.

    Returns
    -------
    numpy.ndarray
        The class indices in canonical order.
    """
    count = len(primary)
    if count == 0:
        return np.zeros(0, dtype=int)
    sums = np.zeros((count, feats.shape[1]))
    np.add.at(sums, labels, feats)
    key = np.round(sums / np.bincount(labels, minlength=count)[:, None], KEY_DECIMALS)
    return np.lexsort(tuple(key[:, c] for c in reversed(range(key.shape[1]))) + (primary,))
