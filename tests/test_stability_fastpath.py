"""The fast path of the verdicts (issue 14): the linearisation by axis classes and its exact blocks
(:mod:`nbody_eq.stability.blocks`), the sign classes of a batch, and every verdict field against the
general path — one full linearisation per equilibrium, the reference implementation — on real
planar and collinear equilibria, random spatial equilibria and random attitudes."""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from stability_helpers import random_equilibria, random_rotation, random_system

import nbody_eq
from nbody_eq.config import parse_config
from nbody_eq.model import System
from nbody_eq.stability import assess, blocks, linearise
from nbody_eq.stability import verdict as V

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from special_chain import chain_config  # noqa: E402

PLAIN = V._Plan(None, (), None)
FLOAT_RTOL = 1e-12  # floats of a verdict (relative to the largest |eigenvalue| of γ): round-off only


def fast_path(system: System, R: np.ndarray) -> V._Batch:
    """The fast path on every row (as assess takes it, without the sign classes)."""
    return V._Batch.concat([V._assess_plain(system, R[s:s + V.PASS]) for s in range(0, len(R), V.PASS)])


def solved(system: System) -> np.ndarray:
    return np.array([e.rotations for e in nbody_eq.solve(system, stability=False, spatial=False).equilibria])


@pytest.fixture(scope="module")
def workloads() -> dict[str, tuple[System, np.ndarray]]:
    """Real equilibria of special chains (one branch and all branches) and of the paper's examples,
    random spatial equilibria, random attitudes."""
    out = {}
    for n in (3, 5):
        system = System.from_config(parse_config(chain_config(n, restricted=True)))
        out[f"chain-{n}"] = (system, solved(system))
    system = System.from_config(parse_config(chain_config(3, restricted=False)))
    out["chain-3-all-branches"] = (system, solved(system))
    for name in ("paper-3.3-all-branches", "paper-3.6-all-branches", "star"):
        system = nbody_eq.load_system(ROOT / "configs" / f"{name}.yaml")
        out[name] = (system, solved(system))
    rng = np.random.default_rng(20240605)
    for i, (system, R) in enumerate(random_equilibria(rng, 3, 2)):
        out[f"random-3d-{i}"] = (system, R[None])
    system = random_system(rng, 4)
    out["random-attitudes"] = (system, np.array([[random_rotation(rng) for _ in range(4)] for _ in range(300)]))
    return out


def same(a: V.StabilityVerdict, b: V.StabilityVerdict, scale: float) -> bool:
    """Every field equal; the smallest eigenvalue of γ (relative to γ's scale) and the principal
    moments (relative to the largest) to round-off."""
    da, db = a.as_dict(), b.as_dict()
    x, y = da.pop("min_gamma_eigenvalue"), db.pop("min_gamma_eigenvalue")
    close = (math.isnan(x) and math.isnan(y)) or abs(x - y) <= FLOAT_RTOL * scale
    p, q = np.array(da.pop("principal_moments")), np.array(db.pop("principal_moments"))
    return close and np.abs(p - q).max() <= FLOAT_RTOL * np.abs(p).max() and da == db


# ------------------------------------------------------------------------------------------- blocks
@pytest.mark.slow
def test_parts_are_the_linearisation_and_the_zeros_exact(workloads):
    """Every block the structure calls zero is an exact zero of :func:`linearise`; the parts equal its
    restrictions; the μ-form's roots are the pencil's."""
    kinds = set()
    for system, R in workloads.values():
        n = system.n
        a, b, g = linearise(system, R)
        inp = blocks.inputs(system, R)
        key = blocks.zero_key(inp)
        for value in np.unique(key):
            rows = np.flatnonzero(key == value)
            st = blocks.structure(int(value))
            kinds.add((st.gamma, tuple((p.classes, p.colours) for p in st.pencil)))
            for M, parts in ((g, st.gamma), (a, [p.classes for p in st.pencil]), (b, [p.classes for p in st.pencil])):
                part_of = {c: i for i, p in enumerate(parts) for c in p}
                for x in range(3):
                    for y in range(3):
                        if part_of[x] != part_of[y]:
                            assert not M[rows][:, blocks.class_order(n, (x,))][:, :, blocks.class_order(n, (y,))].any()
            sub = inp.take(rows)
            for p in st.pencil:
                o = blocks.class_order(n, p.classes)
                mats = blocks.pencil_part(sub, p.classes)
                for ref, got in zip((a, b, g), mats, strict=True):
                    ref = ref[rows][:, o][:, :, o]
                    assert np.abs(ref - got).max() <= 1e-13 * np.abs(ref).max()
                assert np.array_equal(mats[1], -np.swapaxes(mats[1], -1, -2))  # exactly skew
                if p.colours is not None:
                    mu, ham = blocks.mu_roots(*mats, p.colours), V.pencil_eigenvalues(*mats)
                    gap = np.abs(mu[:, :, None] - ham[:, None, :])
                    assert max(gap.min(axis=2).max(), gap.min(axis=1).max()) <= 1e-6 * np.abs(ham).max()
    parts = {k[0] for k in kinds}
    assert {((0, 1), (2,)), ((0, 2), (1,)), ((0,), (1, 2)), ((0,), (1,), (2,)), ((0, 1, 2),)} <= parts


# ------------------------------------------------------------------------------------------- verdicts
@pytest.mark.slow
def test_fast_path_gives_the_general_paths_verdicts(workloads):
    """Every verdict field of the fast path equals the general path's (floats to round-off)."""
    seen = set()
    for name, (system, R) in workloads.items():
        ref = V._assess_general(system, PLAIN, R)
        fast = fast_path(system, R)
        a, b = V._verdicts(system, ref, PLAIN), V._verdicts(system, fast, PLAIN)
        bad = [i for i, (x, y) in enumerate(zip(a, b, strict=True)) if not same(x, y, ref.codes.scale[i])]
        assert not bad, (name, bad[:3], a[bad[0]], b[bad[0]])
        seen |= {V._Why(w).name for w in ref.codes.why}
    assert {"PLAIN", "ODD", "REAL_ROOT", "COMPLEX_ROOT"} <= seen


def test_sign_classes_share_the_verdict():
    """180° turns of the whole system and turns of a body about the line of its points are one class;
    assess (one evaluation per class) gives every member the verdict of a per-row evaluation."""
    system = System.from_config(parse_config(chain_config(4, restricted=True)))
    R = solved(system)[:200]
    turns = [np.diag(d) for d in ((1, -1, -1), (-1, 1, -1), (-1, -1, 1))]
    flip = np.diag([1.0, -1.0, -1.0])  # about body e1, the line of the chain's points
    Rf = R.copy()
    Rf[:, 2] = Rf[:, 2] @ flip
    batch = np.concatenate([R] + [P @ R for P in turns] + [Rf])
    reps, rows = V._sign_classes(system, batch)
    k = len(R)
    for j in range(1, 5):
        assert np.array_equal(rows[j * k:(j + 1) * k], rows[:k])
    assert len(reps) == len(np.unique(rows[:k]))
    shaken = batch.copy()
    shaken[0, 0] = random_rotation(np.random.default_rng(1)) @ shaken[0, 0]
    assert V._sign_classes(system, shaken)[1][0] not in V._sign_classes(system, shaken)[1][1:]
    together = assess(system, batch, workers=1)
    ref = V._verdicts(system, V._assess_general(system, PLAIN, batch), PLAIN)
    scale = V._assess_general(system, PLAIN, batch).codes.scale
    assert all(same(x, y, s) for x, y, s in zip(together, ref, scale, strict=True))


def test_rows_near_a_threshold_go_the_general_way():
    """A singular γ (a box with two equal moments: a continuum) is left to the general path, which
    decides it (undetermined)."""
    system = System.from_config(parse_config({"name": "one", "bodies": [
        {"name": "b", "mass": 1.0, "inertia": [2.0, 2.0, 1.0]}]}))
    R = np.eye(3)[None, None]
    fast, ref = fast_path(system, R), V._assess_general(system, PLAIN, R)
    assert V._verdicts(system, fast, PLAIN) == V._verdicts(system, ref, PLAIN)
    assert V._verdicts(system, fast, PLAIN)[0].verdict is V.Verdict.UNDETERMINED


def test_a_rows_verdict_does_not_depend_on_its_batch():
    """The verdict of an equilibrium is the same, to the last bit, alone or in a batch (with its sign
    class, in worker processes): `solve` lists what `stability` reports."""
    system = System.from_config(parse_config(chain_config(4, restricted=True)))
    R = solved(system)
    together = assess(system, R, workers=1)
    assert all(assess(system, r[None], workers=1)[0] == v for r, v in zip(R[::7], together[::7], strict=True))
    old = V.PARALLEL_MIN
    try:
        V.PARALLEL_MIN = 10
        assert assess(system, R, workers=2) == together
    finally:
        V.PARALLEL_MIN = old


# ------------------------------------------------------------------------------------------- production
def general_only(monkeypatch) -> None:
    """assess without the fast path and the sign classes: every row the general way."""
    monkeypatch.setattr(V, "SIGN_CLASSES_MIN", 10 ** 18)
    monkeypatch.setattr(V, "_assess_plain", lambda system, R: V._assess_general(system, PLAIN, R))


def matches(system: System, R: np.ndarray, monkeypatch) -> tuple[list, list, np.ndarray]:
    """assess_as_configured (production) and the same with every row the general way, and γ's scale."""
    got = V.assess_as_configured(system, R, workers=1)
    with monkeypatch.context() as m:
        general_only(m)
        ref = V.assess_as_configured(system, R, workers=1)
    scale = np.abs(np.linalg.eigvalsh(linearise(system, R)[2])).max(axis=-1)
    return got, ref, scale


def agree(a: V.StabilityVerdict, b: V.StabilityVerdict, scale: float) -> bool:
    """:func:`same`, and so for the all-ball-joint verdict beside it."""
    if (a.ball_joint is None) != (b.ball_joint is None):
        return False
    if a.ball_joint is not None and not same(a.ball_joint, b.ball_joint, scale):
        return False
    return same(replace(a, ball_joint=None), replace(b, ball_joint=None), scale)


CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
# the mechanism-as-built files take seconds each (a multi-start search): with -m slow
AS_BUILT_SLOW = [pytest.param(p, marks=pytest.mark.slow) if "built:" in p.read_text() else p for p in CONFIGS]


@pytest.mark.parametrize("path", AS_BUILT_SLOW, ids=[p.stem for p in CONFIGS])
def test_every_example_config_gets_the_general_paths_verdicts(path, monkeypatch):
    """Production verdicts (fast path where its preconditions hold, sign classes) equal the general
    path's on every example config: its planar and collinear equilibria, and random attitudes (the
    configs with joint types, springs or free spins take the general path: the fallback)."""
    system = nbody_eq.load_system(path)
    rng = np.random.default_rng(len(path.stem))
    R = np.array([[random_rotation(rng) for _ in range(system.n)] for _ in range(40)])
    eq = solved(system)
    if len(eq):
        R = np.concatenate([eq, R])
    got, ref, scale = matches(system, R, monkeypatch)
    bad = [i for i, (x, y) in enumerate(zip(got, ref, strict=True)) if not agree(x, y, scale[i])]
    assert not bad, (bad[:3], got[bad[0]], ref[bad[0]])
    plan = V._Plan.of(system, V.mechanisms_of(system))
    assert plan.plain == (not V.free_spins(system) and V.all_free_balls(V.mechanisms_of(system)))


@pytest.mark.parametrize("seed", range(4))
def test_random_systems_get_the_general_paths_verdicts(seed, monkeypatch):
    """So on random systems (general inertias, generic joints): random attitudes, the same turned by
    the 180° turns of the whole system (one sign class), and random spatial equilibria."""
    rng = np.random.default_rng(1000 + seed)
    system = random_system(rng, 2 + seed)
    R = np.array([[random_rotation(rng) for _ in range(system.n)] for _ in range(60)])
    R = np.concatenate([R] + [np.diag(d) @ R for d in ((1, -1, -1), (-1, 1, -1))])
    got, ref, scale = matches(system, R, monkeypatch)
    assert all(agree(x, y, s) for x, y, s in zip(got, ref, scale, strict=True))
    for system, R in random_equilibria(rng, 3, 1):
        got, ref, scale = matches(system, R[None], monkeypatch)
        assert agree(got[0], ref[0], scale[0])
