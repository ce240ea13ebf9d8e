"""Interval branch-and-prune with the Krawczyk operator: every zero of F: ℝⁿ → ℝⁿ in a box, proven.

Given enclosures F(X) and J(X) ⊇ {∇F(x) : x ∈ X} over a batch of boxes (``enclose``), each box X is
either

- excluded: 0 ∉ F(X), or 0 ∉ F(y) + J(X)(X − y) (the mean-value form, y = mid X), or K(X) ∩ X = ∅;
- certified: K(X) = y − Y F(y) + (I − Y J(X))(X − y) ⊂ int X, Y ≈ mid J(X)⁻¹ — then F has exactly one
  zero in X, and it lies in K(X) (Krawczyk 1969, Moore 1977, Rump 1983);
- contracted to X ∩ K(X) when that is much smaller (every zero in X lies in K(X)), or else bisected at
  SPLIT_FRACTION of its side of largest smear (width × the column's largest |J| entry; where J is not
  enclosed, width × ``weights``, or the widest side relative to the domain's) — not at the middle, so
  that faces avoid the symmetric points where solutions of symmetric problems sit;
- left over: its sides (relative to the domain's) all below ``min_width``, or the box budget spent.

The union of the certified, excluded and left-over boxes is the domain, so every zero in the domain is
in a certified box (exactly one each) or in a left-over one.  Rigour is that of
:mod:`nbody_eq.intervals`.  No physics here: :mod:`nbody_eq.equilibria.as_built_certificate` uses it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nbody_eq.intervals import Ball
from nbody_eq.tolerances import KRAWCZYK_INFLATE_BELOW as INFLATE_BELOW
from nbody_eq.tolerances import KRAWCZYK_INFLATE_BY as INFLATE_BY
from nbody_eq.tolerances import KRAWCZYK_MIN_WIDTH

SPLIT_FRACTION = 0.4609375  # where a side is cut (from its low end): 59/128, not ½
CONTRACTION = 0.75  # X ∩ K(X) replaces X (no bisection) when its largest relative side shrank below this
BATCH = 2048  # boxes evaluated together
MAX_BOXES = 400_000  # boxes processed at most (the budget)
HOPELESS = 2  # evaluations a waiting box costs at least, for the test that the budget cannot finish
REFINE_STEPS = 4  # Krawczyk steps that tighten a certified zero's enclosure
TINY = np.finfo(float).tiny

Enclosure = Callable[[Ball], tuple[Ball, Ball]]


@dataclass(frozen=True)
class Certified:
    """The boxes X with exactly one zero each (``low``, ``high`` (k, n)) and the enclosures K(X) ⊂ int X
    of their zeros (``zero_low``, ``zero_high``)."""

    low: np.ndarray
    high: np.ndarray
    zero_low: np.ndarray
    zero_high: np.ndarray

    def __len__(self) -> int:
        return len(self.low)


@dataclass(frozen=True)
class Outcome:
    """What branch and prune proved over a domain."""

    certified: Certified
    left_low: np.ndarray  # boxes neither excluded nor certified (k, n): small ones and, when the budget
    left_high: np.ndarray  # ran out, the unprocessed rest
    processed: int  # boxes evaluated
    excluded: int
    budget_spent: bool

    @property
    def complete(self) -> bool:
        """Every zero in the domain is one of the certified ones."""
        return len(self.left_low) == 0


def sane(b: Ball) -> Ball:
    """The same enclosure with every non-finite entry (an overflow, inf·0) replaced by the whole line:
    a NaN must never exclude a box."""
    bad = ~(np.isfinite(b.mid) & np.isfinite(b.rad))
    if not bad.any():
        return b
    return Ball(np.where(bad, 0.0, b.mid), np.where(bad, np.inf, b.rad))


@dataclass(frozen=True)
class Shared:
    """What :func:`shared_branch_and_prune` proved: an :class:`Outcome` per system, the boxes evaluated in
    all, and why it stopped early (None: it did not; "budget": the budget could not cover the boxes
    waiting; "left": too many boxes left over at the minimum width)."""

    outcomes: list[Outcome]
    processed: int
    stopped: str | None


def enclosures(enclose: Enclosure, X: Ball) -> tuple[Ball, Ball]:
    """(F(X), J(X)) from ``enclose``, every non-finite entry made the whole line (:func:`sane`)."""
    with np.errstate(invalid="ignore", over="ignore"):  # inf·0 and overflows: made the whole line below
        F, J = enclose(X)
    return sane(F), sane(J)


def krawczyk(X: Ball, Fy: Ball, JX: Ball) -> tuple[Ball, np.ndarray]:
    """K(X) for boxes X (B, n), enclosures F(y) at y = mid X and J(X); and whether Y was finite."""
    y = X.mid
    finite = np.all(np.isfinite(JX.mid), axis=(1, 2)) & np.all(np.isfinite(JX.rad), axis=(1, 2))
    Y = np.linalg.pinv(np.where(finite[:, None, None], JX.mid, 0.0))
    ok = finite & np.all(np.isfinite(Y), axis=(1, 2))
    Y = np.where(ok[:, None, None], Y, 0.0)
    Yb = Ball(Y)
    with np.errstate(invalid="ignore", over="ignore"):  # inf·0 where J is not enclosed: made whole below
        E = Ball(np.broadcast_to(np.eye(X.shape[-1]), Y.shape)) - Yb @ JX
        d = X - y
        K = (Ball(y) - (Yb @ Fy[..., None])[..., 0]) + (E @ d[..., None])[..., 0]
    return sane(K), ok


def branch_and_prune(enclose: Enclosure, low: np.ndarray, high: np.ndarray, *,
                     min_width: float = KRAWCZYK_MIN_WIDTH, max_boxes: int = MAX_BOXES,
                     batch: int = BATCH, keep: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                     weights: np.ndarray | None = None) -> Outcome:
    """Every zero of F in the box [low, high] (module docstring) — or in the union of the boxes, when
    ``low`` and ``high`` are (k, n) — ``enclose(X)`` -> (F(X), J(X)).  ``keep(lo, hi)``: which boxes may
    meet the region wanted (the others are dropped unevaluated, counted as excluded) — for a region that
    is not a box.  ``weights`` (n,): how much F can change per unit of each variable, to choose the side
    to cut where J is not enclosed (default: the side widest relative to the domain's)."""
    def one(X: Ball) -> tuple[Ball, Ball]:
        F, J = enclose(X)
        return F[:, None], J[:, None]

    return shared_branch_and_prune(one, 1, low, high, min_width=min_width, max_boxes=max_boxes, batch=batch,
                                   keep=keep, weights=weights).outcomes[0]


def shared_branch_and_prune(enclose: Callable[[Ball], tuple[Ball, Ball]], variants: int, low: np.ndarray,
                            high: np.ndarray, *, min_width: float = KRAWCZYK_MIN_WIDTH,
                            max_boxes: int = MAX_BOXES, batch: int = BATCH,
                            keep: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                            weights: np.ndarray | None = None, max_left: int | None = None,
                            enclose_point: Callable[[Ball], tuple[Ball, Ball]] | None = None) -> Shared:
    """:func:`branch_and_prune` for ``variants`` systems F_v on one domain whose enclosures share their
    work: ``enclose(X)`` -> (F (B, V, n), J (B, V, n, n)), every F_v over each box at once.  A box carries
    the systems still open in it: each is excluded or certified on its own; what is left is contracted
    to the hull of the X ∩ K_v(X) of the open ones (every zero of F_v in X lies in its own) or bisected
    at the side of largest smear over the open ones.  It stops as soon as the boxes waiting would need
    more than the budget ``max_boxes`` has left (HOPELESS evaluations each: a box is evaluated, and
    those not excluded or certified at once have two children), and, with ``max_left``,
    once more boxes than that are left over at the minimum width — where no width decides, going on
    only spends the budget (:class:`Shared` says why it stopped).  ``enclose_point``: F (its J unused)
    at the boxes' centres, when that is cheaper than ``enclose``."""
    low, high = np.atleast_2d(np.asarray(low, float)), np.atleast_2d(np.asarray(high, float))
    n, V = low.shape[1], variants
    scale = np.maximum(high.max(axis=0) - low.min(axis=0), TINY)  # widths are relative to the domain's
    stack = [(low, high, np.ones((len(low), V), bool))]
    cert = [([], [], [], []) for _ in range(V)]
    left = [([], []) for _ in range(V)]
    processed, per, excluded, small_left, why = 0, np.zeros(V, int), np.zeros(V, int), 0, None
    while pending := sum(len(s[0]) for s in stack):
        lo, hi, mask = (np.concatenate([s[i] for s in stack]) for i in range(3))
        stack = [(lo[:-batch], hi[:-batch], mask[:-batch])]
        lo, hi, mask = lo[-batch:], hi[-batch:], mask[-batch:]
        if processed + HOPELESS * pending > max_boxes:  # a waiting box costs HOPELESS evaluations at least
            why = "budget"
        elif max_left is not None and small_left > max_left:
            why = "left"
        if why is not None:
            stack = [tuple(np.concatenate([a, b]) for a, b in zip(stack[0], (lo, hi, mask), strict=True))]
            break
        if keep is not None:
            inside = keep(lo, hi)
            excluded += np.sum(mask & ~inside[:, None], axis=0)
            lo, hi, mask = lo[inside], hi[inside], mask[inside]
            if not len(lo):
                continue
        B = len(lo)
        processed += B
        per += mask.sum(axis=0)
        X = Ball.from_bounds(lo, hi)
        FX, JX = enclosures(enclose, X)
        Fy, _ = enclosures(enclose_point or enclose, Ball(X.mid))
        Xr = Ball(np.repeat(X.mid, V, axis=0), np.repeat(X.rad, V, axis=0))  # row b·V + v: box b, system v
        FXr, Fyr = FX.reshape(B * V, n), Fy.reshape(B * V, n)
        JXr = JX.reshape(B * V, n, n)
        alive = mask.reshape(-1) & np.all(FXr.contains(0.0), axis=1)
        with np.errstate(invalid="ignore", over="ignore"):
            mean_value = sane(Fyr + (JXr @ (Xr - Xr.mid)[..., None])[..., 0])
        alive &= np.all(mean_value.contains(0.0), axis=1)
        K, ok = krawczyk(Xr, Fyr, JXr)
        inside = ok & np.all(K.interior_of(Xr), axis=1) & alive
        XK, nonempty = Xr.intersect(K)
        alive &= np.all(nonempty, axis=1)
        excluded += np.sum((mask.reshape(-1) & ~alive).reshape(B, V), axis=0)
        inside, alive = inside.reshape(B, V), alive.reshape(B, V)
        for v in np.flatnonzero(inside.any(axis=0)):
            rows = np.flatnonzero(inside[:, v])
            for store, arr in zip(cert[v], (lo[rows], hi[rows], K.lo[rows * V + v], K.hi[rows * V + v]),
                                  strict=True):
                store.append(arr)
        todo = alive & ~inside
        busy = todo.any(axis=1)
        lo, hi, todo = lo[busy], hi[busy], todo[busy]
        if not len(lo):
            continue
        klo = np.maximum(XK.lo.reshape(B, V, n)[busy], lo[:, None])
        khi = np.minimum(XK.hi.reshape(B, V, n)[busy], hi[:, None])
        nlo = np.min(np.where(todo[..., None], klo, np.inf), axis=1)  # the hull of the open ones
        nhi = np.max(np.where(todo[..., None], khi, -np.inf), axis=1)
        shrink = np.max((nhi - nlo) / np.maximum(hi - lo, TINY), axis=1)
        rel = (nhi - nlo) / scale
        small = np.max(rel, axis=1) < min_width
        small_left += int(small.sum())
        for v in range(V):
            rows = small & todo[:, v]
            left[v][0].append(nlo[rows])
            left[v][1].append(nhi[rows])
        again = (shrink < CONTRACTION) & ~small
        stack.append((nlo[again], nhi[again], todo[again]))
        split = ~small & ~again
        if split.any():
            slo, shi, smask = nlo[split], nhi[split], todo[split]
            Jmag = np.max(JX.mag[busy][split], axis=2)  # (b, V, n): each column's largest |J| entry
            with np.errstate(invalid="ignore"):
                smear = (shi - slo) * np.max(np.where(smask[..., None], Jmag, 0.0), axis=1)
            unbounded = ~np.all(np.isfinite(smear), axis=1)  # J not enclosed: the widest relative side
            fallback = rel[split] if weights is None else (shi - slo) * weights
            smear[unbounded] = fallback[unbounded]
            smear = np.where(rel[split] < min_width, 0.0, smear)
            k = np.argmax(smear, axis=1)
            rows = np.arange(len(k))
            cut = slo[rows, k] + SPLIT_FRACTION * (shi[rows, k] - slo[rows, k])
            a_hi, b_lo = shi.copy(), slo.copy()
            a_hi[rows, k], b_lo[rows, k] = cut, cut
            stack += [(slo, a_hi, smask), (b_lo, shi, smask)]
    rest_lo, rest_hi, rest_mask = (np.concatenate([s[i] for s in stack]) for i in range(3))

    def cat(parts):
        return np.concatenate(parts) if parts else np.zeros((0, n))

    outcomes = []
    for v in range(V):
        mine = rest_mask[:, v]
        outcomes.append(Outcome(Certified(*(cat(c) for c in cert[v])),
                                np.concatenate([cat(left[v][0]), rest_lo[mine]]),
                                np.concatenate([cat(left[v][1]), rest_hi[mine]]),
                                int(per[v]), int(excluded[v]), bool(mine.any())))
    return Shared(outcomes, processed, why)


def refine(enclose: Enclosure, low: np.ndarray, high: np.ndarray, steps: int = REFINE_STEPS
           ) -> tuple[np.ndarray, np.ndarray]:
    """Tighter enclosures of certified zeros: Z ← Z ∩ K(Z), ``steps`` times (every zero in Z stays in
    K(Z), so each step keeps the zero; the contraction is quadratic near a regular zero)."""
    lo, hi = np.array(low, float), np.array(high, float)
    if len(lo) == 0:
        return lo, hi
    for _ in range(steps):
        Z = Ball.from_bounds(lo, hi)
        _, JZ = enclosures(enclose, Z)
        Fy, _ = enclosures(enclose, Ball(Z.mid))
        K, ok = krawczyk(Z, Fy, JZ)
        ZK, nonempty = Z.intersect(K)
        better = ok & np.all(nonempty, axis=1)
        lo = np.where(better[:, None], np.maximum(ZK.lo, lo), lo)
        hi = np.where(better[:, None], np.minimum(ZK.hi, hi), hi)
    return lo, hi


def identify_copies(images: list[tuple[np.ndarray, np.ndarray, np.ndarray]], zero_low: np.ndarray,
                    zero_high: np.ndarray, low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, int]:
    """Which certified zeros are copies of one another under a symmetry of the problem: ``images`` lists
    (source indices, low, high) of enclosures of the zeros mapped by the symmetry (a shift by a period, a
    turn); ``same[j]`` the first zero that zero j is a copy of (itself when none), and how many pairs
    could be neither identified nor separated.

    Rigour: zero j's image lies inside the box [low_i, high_i] where zero i is unique ⇒ one zero; the
    image misses zero i's enclosure ⇒ not that one; an image not enclosed (non-finite) is undecided."""
    k = len(zero_low)
    same = np.arange(k)
    undecided = 0
    for src, a, b in images:
        for j, lo_j, hi_j in zip(src, a, b, strict=True):
            if not (np.all(np.isfinite(lo_j)) and np.all(np.isfinite(hi_j))):
                undecided += 1  # an image not enclosed: it might be any other zero
                continue
            hit = np.all((hi_j >= zero_low) & (lo_j <= zero_high), axis=1)
            hit[j] = False
            for i in np.flatnonzero(hit):
                if np.all((lo_j > low[i]) & (hi_j < high[i])):
                    si, sj = same[i], same[j]
                    same[(same == si) | (same == sj)] = min(si, sj)
                else:
                    undecided += 1
    return same, undecided


def inflate_leftovers(enclose: Enclosure, out: Outcome, scale: np.ndarray, *,
                      below: float = INFLATE_BELOW, by: float = INFLATE_BY) -> Outcome:
    """The outcome with its tiny left-over boxes (every side below ``below`` × the domain's) retried by
    ε-inflation (Rump 1983): a box X′ ⊃ X widened by ``by`` × the domain's, certified when K(X′) ⊂ int X′.
    A zero that lies on the faces of the boxes about it fails the test in each of them, however small;
    X′ holds it in its interior.  X′ may overlap certified neighbours: the zeros found twice are the
    caller's to identify (a zero's enclosure inside another's certified box is that zero)."""
    lo, hi = out.left_low, out.left_high
    tiny = np.all((hi - lo) < below * scale, axis=1) if len(lo) else np.zeros(0, bool)
    if not tiny.any():
        return out
    X = Ball.from_bounds(lo[tiny] - by * scale, hi[tiny] + by * scale)
    _, JX = enclosures(enclose, X)
    Fy, _ = enclosures(enclose, Ball(X.mid))
    K, ok = krawczyk(X, Fy, JX)
    good = ok & np.all(K.interior_of(X), axis=1)
    idx = np.flatnonzero(tiny)[good]
    c = out.certified
    certified = Certified(np.concatenate([c.low, X.lo[good]]), np.concatenate([c.high, X.hi[good]]),
                          np.concatenate([c.zero_low, K.lo[good]]), np.concatenate([c.zero_high, K.hi[good]]))
    left = np.ones(len(lo), bool)
    left[idx] = False
    return Outcome(certified, lo[left], hi[left], out.processed + int(tiny.sum()), out.excluded,
                   out.budget_spent)
