"""Verdicts against nonlinear motion: an independent Newton–Euler model of the chain in orbit
(tests/oracles/newton_euler.py, scipy solve_ivp).  `stable` and `gyroscopic` stay bounded (free spins
drift, the deviation measure does not see them), `unstable` grows."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from oracles import newton_euler as ne

from nbody_eq.config import load_config, parse_config
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.model import System
from nbody_eq.stability import Verdict, assess

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SIZE = 1e-6  # disturbance of attitudes and angular velocities
BOUNDED = 30 * SIZE  # a stable or gyroscopic equilibrium stays within this (mode mixing, not growth)
ESCAPED = 1e-2  # an unstable one gets this far


@pytest.fixture(scope="module")
def dumbbell():
    system = System.from_config(load_config(CONFIGS / "dumbbell.yaml"))
    return system, solve_system(system).equilibria


@pytest.mark.slow
def test_equilibria_hold(dumbbell):
    """Undisturbed, the listed equilibria stay put (also a check of the oracle)."""
    system, eqs = dumbbell
    for e in (eqs[0], next(e for e in eqs if e.stability.verdict is Verdict.STABLE)):
        _, d = ne.simulate(system, e.rotations, orbits=0.5, size=0.0)
        assert d.max() < 1e-9


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_dumbbell_stable_bounded_unstable_grows(dumbbell):
    """The boom along the vertical (stable once the boom's and the tip's spins are removed) stays
    bounded; the boom along the track (unstable, growth 1.73 ω0) escapes within an orbit."""
    system, eqs = dumbbell
    stable = next(e for e in eqs if e.stability.verdict is Verdict.STABLE)
    _, d = ne.simulate(system, stable.rotations, orbits=2, size=SIZE)
    assert d.max() < BOUNDED and d[-1] > 0.1 * SIZE
    unstable = next(e for e in eqs if e.stability.verdict is Verdict.UNSTABLE and "collinear" in e.families
                    and abs((e.rotations[1] @ [1.0, 0, 0])[0]) > 0.999)  # the whole boom along x1
    t, d = ne.simulate(system, unstable.rotations, orbits=2, size=SIZE, limit=ESCAPED)
    assert d.max() >= ESCAPED * 0.999 and t[-1] < 2 * np.pi


@pytest.mark.slow
def test_dumbbell_stable_for_twenty_orbits(dumbbell):
    system, eqs = dumbbell
    for e in (e for e in eqs if e.stability.verdict is Verdict.STABLE):
        _, d = ne.simulate(system, e.rotations, orbits=20, size=SIZE, seed=3)
        assert d.max() < BOUNDED


def single_body_attitudes() -> np.ndarray:
    return np.array([M for M in (np.diag(sg)[list(p)] for p in itertools.permutations(range(3))
                                 for sg in itertools.product((1, -1), repeat=3)) if np.linalg.det(M) > 0])


@pytest.mark.parametrize("spec", [
    {"name": "rod", "mass": 1.0, "shape": {"cylinder": {"radius": 0.1, "length": 2.0}}},  # a free spin
    {"name": "body", "mass": 1.0, "inertia": [1.0, 0.8, 0.9]},  # DeBra–Delp: a gyroscopic class
])
def test_single_bodies(spec):
    """One attitude per verdict class: stable and gyroscopic bounded, unstable escapes."""
    system = System.from_config(parse_config({"name": "one", "bodies": [spec]}))
    P = single_body_attitudes()
    verdicts = assess(system, P[:, None])
    seen = set()
    for R, v in zip(P, verdicts, strict=True):
        if v.verdict in seen:
            continue
        seen.add(v.verdict)
        if v.verdict is Verdict.UNSTABLE:  # the slowest growth here is ~0.3 ω0: a factor 100 in 4 orbits
            _, d = ne.simulate(system, R[None], orbits=4, size=SIZE, limit=ESCAPED)
            assert d.max() >= 100 * d[0], v
        else:
            _, d = ne.simulate(system, R[None], orbits=3, size=SIZE)
            assert d.max() < BOUNDED, v
    assert Verdict.UNSTABLE in seen and len(seen) >= 2


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_hinge_as_configured_not_ball_joint():
    """A panel on a sprung hinge: `solve` calls the equilibrium stable (as configured) and records that
    with a ball joint it would be unstable.  Both statements hold in the nonlinear motion."""
    cfg = {"name": "flap", "bodies": [{"name": "bus", "mass": 300.0, "shape": {"box": [1.6, 1.4, 1.2]}},
                                      {"name": "panel", "mass": 20.0, "shape": {"box": [3.0, 1.0, 0.04]}}],
           "joints": [{"name": "hinge", "bodies": ["bus", "panel"], "points": [[0.8, 0, 0], [-1.5, 0, 0]],
                       "type": "hinge", "axis": [0, 0, 1], "stiffness": 20.0}]}
    system = System.from_config(parse_config(cfg))
    e = next(e for e in solve_system(system).equilibria
             if e.stability.verdict is Verdict.STABLE and e.stability.ball_joint is not None)
    assert e.stability.ball_joint.verdict is Verdict.UNSTABLE
    hinge = (ne.Hinge(0, np.array([0, 0, 1.0]), k=20.0),)
    _, d = ne.simulate(system, e.rotations, orbits=2, size=SIZE, hinges=hinge)
    assert d.max() < BOUNDED
    _, d = ne.simulate(system, e.rotations, orbits=3, size=SIZE, limit=ESCAPED)
    assert d.max() >= ESCAPED * 0.999
