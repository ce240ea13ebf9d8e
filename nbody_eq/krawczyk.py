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
    low, high = np.atleast_2d(np.asarray(low, float)), np.atleast_2d(np.asarray(high, float))
    scale = np.maximum(high.max(axis=0) - low.min(axis=0), TINY)  # widths are relative to the domain's
    stack_lo, stack_hi = [low], [high]
    cert = ([], [], [], [])
    left_lo, left_hi = [], []
    processed = excluded = 0
    while sum(len(s) for s in stack_lo):
        lo, hi = np.concatenate(stack_lo), np.concatenate(stack_hi)
        stack_lo, stack_hi = [lo[:-batch]], [hi[:-batch]]
        lo, hi = lo[-batch:], hi[-batch:]
        if processed >= max_boxes:
            stack_lo, stack_hi = [np.concatenate([stack_lo[0], lo])], [np.concatenate([stack_hi[0], hi])]
            break
        if keep is not None:
            inside = keep(lo, hi)
            excluded += int(np.sum(~inside))
            lo, hi = lo[inside], hi[inside]
            if not len(lo):
                continue
        processed += len(lo)
        X = Ball.from_bounds(lo, hi)
        FX, JX = enclosures(enclose, X)
        alive = np.all(FX.contains(0.0), axis=1)
        Fy, _ = enclosures(enclose, Ball(X.mid))
        with np.errstate(invalid="ignore", over="ignore"):
            mean_value = sane(Fy + (JX @ (X - X.mid)[..., None])[..., 0])
        alive &= np.all(mean_value.contains(0.0), axis=1)
        K, ok = krawczyk(X, Fy, JX)
        inside = ok & np.all(K.interior_of(X), axis=1) & alive
        XK, nonempty = X.intersect(K)
        alive &= np.all(nonempty, axis=1)
        excluded += int(np.sum(~alive))
        if inside.any():
            for store, arr in zip(cert, (lo[inside], hi[inside], K.lo[inside], K.hi[inside]), strict=True):
                store.append(arr)
        todo = alive & ~inside
        nlo, nhi = np.maximum(XK.lo[todo], lo[todo]), np.minimum(XK.hi[todo], hi[todo])
        shrink = np.max((nhi - nlo) / np.maximum(hi[todo] - lo[todo], TINY), axis=1)
        rel = (nhi - nlo) / scale
        small = np.max(rel, axis=1) < min_width
        left_lo.append(nlo[small])
        left_hi.append(nhi[small])
        again = (shrink < CONTRACTION) & ~small
        stack_lo.append(nlo[again])
        stack_hi.append(nhi[again])
        split = ~small & ~again
        if split.any():
            slo, shi = nlo[split], nhi[split]
            with np.errstate(invalid="ignore"):
                smear = (shi - slo) * np.max(JX.mag[todo][split], axis=1)
            unbounded = ~np.all(np.isfinite(smear), axis=1)  # J not enclosed: the widest relative side
            fallback = rel[split] if weights is None else (shi - slo) * weights
            smear[unbounded] = fallback[unbounded]
            smear = np.where(rel[split] < min_width, 0.0, smear)
            k = np.argmax(smear, axis=1)
            rows = np.arange(len(k))
            cut = slo[rows, k] + SPLIT_FRACTION * (shi[rows, k] - slo[rows, k])
            a_hi, b_lo = shi.copy(), slo.copy()
            a_hi[rows, k], b_lo[rows, k] = cut, cut
            stack_lo += [slo, b_lo]
            stack_hi += [a_hi, shi]
    rest_lo, rest_hi = np.concatenate(stack_lo), np.concatenate(stack_hi)
    n = low.shape[1]

    def cat(parts):
        return np.concatenate(parts) if parts else np.zeros((0, n))

    return Outcome(Certified(*(cat(c) for c in cert)), np.concatenate([cat(left_lo), rest_lo]),
                   np.concatenate([cat(left_hi), rest_hi]), processed, excluded, len(rest_lo) > 0)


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
