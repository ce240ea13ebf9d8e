"""Tests of the homotopy solver (issue 4, deliverable 1)."""

import itertools

import numpy as np
import pytest

from nbody_eq.homotopy import (
    block_system,
    planar_residuals,
    random_planar_system,
    solve_planar_system,
    track_paths,
)


def _all_finite(res):
    return np.vstack([res.real_solutions.astype(complex), res.complex_solutions])


def _set_equal(a, b, tol=1e-8):
    """Rows of a and b coincide as sets (up to tol)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    if len(a) != len(b):
        return False
    if len(a) == 0:
        return True
    da = np.array([np.min(np.linalg.norm(b - x, axis=1)) for x in a])
    db = np.array([np.min(np.linalg.norm(a - y, axis=1)) for y in b])
    return bool(da.max() < tol and db.max() < tol)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
@pytest.mark.parametrize("pattern", ["full", "tree"])
def test_random_systems_complete(n, pattern):
    P = random_planar_system(n, 100 + n, pattern)
    res = solve_planar_system(P, seed=1)
    cert = res.certificate
    # all 4^n solutions finite and regular on random members
    assert cert.bezout == 4**n
    assert cert.paths_tracked == 4**n // 2
    assert cert.finite_regular == 4**n
    assert cert.diverging == 0 and cert.singular == 0 and cert.failed == 0
    assert cert.complete, cert.reason
    X = _all_finite(res)
    assert len(X) == 4**n  # distinct after deduplication
    # distinctness
    D = np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2) + np.eye(len(X))
    assert D.min() > 1e-6
    # every returned solution satisfies all equations to 1e-10 relative
    assert planar_residuals(P, X).max() < 1e-10
    assert np.all(res.residuals < 1e-10)
    # real solutions are real arrays on the circles
    assert res.real_solutions.dtype == float
    c, s = res.real_solutions[:, 0::2], res.real_solutions[:, 1::2]
    assert np.allclose(c**2 + s**2, 1.0, atol=1e-12)
    assert np.all(np.abs(res.complex_solutions.imag).max(axis=1) > 1e-8)


@pytest.mark.parametrize("n", [2, 3])
def test_pm_symmetry(n):
    P = random_planar_system(n, 7, "full")
    res = solve_planar_system(P, seed=0)
    for S in (res.real_solutions, res.complex_solutions):
        assert _set_equal(S, -S)
    assert len(res.real_solutions) % 2 == 0


def test_general_symmetric_P_not_block_structured():
    # the interface takes general (even non-symmetric input) P; symmetrised internally
    rng = np.random.default_rng(5)
    P = rng.standard_normal((3, 6, 6))
    res = solve_planar_system(P, seed=0)
    assert res.certificate.complete
    assert res.certificate.finite_regular == 64
    assert planar_residuals(P, _all_finite(res)).max() < 1e-10


def _n1(kind):
    if kind == "cs":  # c s = 0: phi in {0, 90, 180, 270}
        P = np.array([[[0.0, 0.5], [0.5, 0.0]]])
        sols = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float)
    elif kind == "c2-3s2":  # c^2 = 3 s^2: phi = +-30, +-150 degrees
        P = np.array([[[1.0, 0.0], [0.0, -3.0]]])
        ang = np.deg2rad([30, -30, 150, -150])
        sols = np.column_stack([np.cos(ang), np.sin(ang)])
    elif kind == "complex":  # c^2 + 2 c s + 5 s^2 = 0: no real solution
        P = np.array([[[1.0, 1.0], [1.0, 5.0]]])
        sols = np.zeros((0, 2))
    return P, sols


@pytest.mark.parametrize("kind", ["cs", "c2-3s2", "complex"])
def test_known_n1(kind):
    P, sols = _n1(kind)
    res = solve_planar_system(P, seed=3)
    assert res.certificate.complete
    assert _set_equal(res.real_solutions, sols, 1e-12)
    assert len(res.real_solutions) + len(res.complex_solutions) == 4


@pytest.mark.parametrize("k1,k2", [("cs", "c2-3s2"), ("cs", "complex"), ("c2-3s2", "c2-3s2")])
def test_decoupled_n2_is_product(k1, k2):
    (P1, s1), (P2, s2) = _n1(k1), _n1(k2)
    M = np.zeros((2, 2, 2, 2))
    M[0, 0], M[1, 1] = P1[0], P2[0]
    P = block_system(M)
    expected = np.array([np.concatenate([a, b]) for a, b in itertools.product(s1, s2)]).reshape(-1, 4)
    res = solve_planar_system(P, seed=0)
    assert res.certificate.complete and res.certificate.finite_regular == 16
    assert _set_equal(res.real_solutions, expected, 1e-12)


def test_all_solutions_at_infinity():
    # c^2 + s^2 = 0 on the circle is impossible: all 4 paths diverge
    res = solve_planar_system(np.eye(2)[None], seed=0)
    cert = res.certificate
    assert cert.diverging == 4 and cert.finite_regular == 0 and cert.singular == 0
    assert cert.complete
    assert len(res.real_solutions) == 0 and len(res.complex_solutions) == 0


def _continuum_systems():
    rng = np.random.default_rng(11)
    zero = np.zeros((2, 4, 4))
    zero[1] = random_planar_system(2, rng, "full")[1]  # f_1 identically zero
    diff = zero.copy()
    diff[0] = np.diag([1.0, 1.0, -1.0, -1.0])  # f_1 = (c1^2+s1^2-1) - (c2^2+s2^2-1): zero on the torus
    free = np.zeros((1, 2, 2))  # n = 1, no torque: the whole circle
    return {"f1=0": zero, "f1=circle-difference": diff, "n1-free": free}


@pytest.mark.parametrize("name", list(_continuum_systems()))
def test_positive_dimensional_reported_as_singular(name):
    P = _continuum_systems()[name]
    res = solve_planar_system(P, seed=0)
    cert = res.certificate
    # no isolated solutions are invented
    assert len(res.real_solutions) == 0 and len(res.complex_solutions) == 0
    assert cert.finite_regular == 0
    assert cert.singular > 0
    assert "singular" in cert.reason
    # the singular points are on the solution set
    assert len(res.singular_real) > 0
    assert planar_residuals(P, res.singular_real).max() < 1e-10


def test_mixed_isolated_and_continuum():
    # body 1: c1 s1 = 0 (4 isolated angles); body 2: no torque (free): 4 circles of solutions
    M = np.zeros((2, 2, 2, 2))
    M[0, 0] = [[0.0, 0.5], [0.5, 0.0]]
    res = solve_planar_system(block_system(M), seed=0)
    assert len(res.real_solutions) == 0 and len(res.complex_solutions) == 0
    cert = res.certificate
    # (the closures of the circles reach infinity at c1 = s1 = 0, c2 = +-i s2: some paths end there)
    assert cert.singular > 0 and cert.singular + cert.diverging == 16 and cert.finite_regular == 0
    # real points found lie on the continua c1 s1 = 0
    sr = res.singular_real
    assert len(sr) > 0 and np.abs(sr[:, 0] * sr[:, 1]).max() < 1e-10


def test_deterministic_for_seed():
    P = random_planar_system(3, 42, "tree")
    a = solve_planar_system(P, seed=5)
    b = solve_planar_system(P, seed=5)
    assert np.array_equal(a.real_solutions, b.real_solutions)
    assert np.array_equal(a.complex_solutions, b.complex_solutions)
    assert a.certificate == b.certificate
    c = solve_planar_system(P, seed=6)  # another gamma: the same solution set
    assert _set_equal(a.real_solutions, c.real_solutions)


def test_track_paths_low_level_univariate_product():
    # a trivially solvable homotopy through the generic interface: x_k^2 = target_k
    from nbody_eq.homotopy import QuadricHomotopy

    m = 3
    A = np.zeros((2, m, m))
    A[0, 1, 1], A[0, 0, 0] = 1.0, -4.0  # x1^2 - 4 x0^2
    A[1, 2, 2], A[1, 0, 0] = 1.0, -9.0  # x2^2 - 9 x0^2
    hom = QuadricHomotopy(A, np.exp(0.7j))
    S = hom.start_solutions(half=False)
    a = np.array([1.0, 0.3 + 0.2j, -0.1 + 0.5j])
    tr = track_paths(hom, S / (S @ a)[:, None], np.tile(a, (len(S), 1)))
    assert np.all(tr.status == 0)
    x = tr.X[:, 1:] / tr.X[:, :1]
    assert _set_equal(x, np.array(list(itertools.product([2, -2], [3, -3]))), 1e-9)


# ------------------------------------------------------------------ the general core (issue 12)
def _spatial_n1(seed=3):
    from systems import random_system

    from nbody_eq.equilibria.spatial import spatial_system

    return spatial_system(random_system(np.random.default_rng(seed), 1).A_blocks)


def test_declared_symmetry_is_checked_on_the_forms():
    from nbody_eq.homotopy import QuadricSystem, SignSymmetry

    qs = _spatial_n1()
    wrong = SignSymmetry(-np.ones((1, 6)), -np.ones((1, 6)))  # u.w is even under x -> -x, not odd
    with pytest.raises(ValueError):
        QuadricSystem.from_forms(qs.forms, wrong)
    assert qs.symmetry.acts_on(qs.forms) and qs.symmetry.order == 4


def test_product_start_is_regular_equivariant_and_complete():
    from nbody_eq.equilibria.spatial import spatial_start, spatial_symmetry

    for n in (1, 2):
        start = spatial_start(n)
        X = start.solutions
        assert len(X) == start.count == 2 ** (6 * n)
        G = np.einsum("na,kab,nb->nk", X, start.forms, X)
        assert np.abs(G).max() < 1e-14
        J = 2 * np.einsum("kab,nb->nka", start.forms, X)[:, :, 1:]
        assert np.abs(np.linalg.det(J)).min() > 1e-6
        assert len(np.unique(np.round(X, 12), axis=0)) == len(X)
        sym = spatial_symmetry(n)
        assert sym.acts_on(start.forms)
        reps = start.representatives_for(sym)
        assert len(reps.solutions) * 4 == len(X)
        # the orbits of the representatives are all the start solutions
        orbit = sym.orbit(reps.solutions[:, 1:])
        assert len(np.unique(np.round(orbit, 12), axis=0)) == len(X)


def test_symmetry_reduction_gives_the_same_solutions():
    from nbody_eq.equilibria.spatial import spatial_start
    from nbody_eq.homotopy import QuadricSystem, SignSymmetry, solve_quadric_system

    qs = _spatial_n1()
    plain = QuadricSystem.from_forms(qs.forms, SignSymmetry.trivial(6))
    a = solve_quadric_system(qs, spatial_start(1), seed=1)
    b = solve_quadric_system(plain, spatial_start(1), seed=1)
    assert a.certificate.complete and b.certificate.complete
    assert a.certificate.paths_tracked == 16 and b.certificate.paths_tracked == 64
    assert a.certificate.finite_regular == b.certificate.finite_regular == 24
    assert _set_equal(a.real_solutions, b.real_solutions, 1e-10)
    assert len(a.real_solutions) == 24  # the 24 attitudes of a single body


def test_parameter_homotopy_univariate():
    from nbody_eq.homotopy import ParameterStart, QuadricSystem, solve_quadric_system

    def forms(a):  # x_k^2 - a_k x_0^2
        F = np.zeros((2, 3, 3), dtype=complex)
        F[0, 1, 1] = F[1, 2, 2] = 1.0
        F[0, 0, 0], F[1, 0, 0] = -a[0], -a[1]
        return F

    a0, a1 = np.array([0.3 + 0.8j, -0.5 + 0.2j]), np.array([4.0, 9.0])
    s0, s1 = np.sqrt(a0)
    roots = np.array(list(itertools.product([s0, -s0], [s1, -s1])))
    start = ParameterStart(np.hstack([np.ones((4, 1)), roots]), 4,
                           lambda rng: np.stack([forms(a0), forms(a1) - forms(a0)]), representatives=False)
    res = solve_quadric_system(QuadricSystem.from_forms(forms(a1).real), start)
    assert res.certificate.complete and res.certificate.finite_regular == 4
    assert _set_equal(res.real_solutions, np.array(list(itertools.product([2, -2], [3, -3]))), 1e-12)


def test_singular_decision_does_not_depend_on_row_scaling():
    from nbody_eq.homotopy import rcond

    rng = np.random.default_rng(0)
    J = rng.standard_normal((5, 4, 4)) + 1j * rng.standard_normal((5, 4, 4))
    D = np.diag([1e8, 1.0, 1e-6, 3.0])
    assert np.allclose(rcond(J), rcond(D @ J), rtol=1e-6)


def test_planar_solver_runs_on_the_general_core():
    res = solve_planar_system(random_planar_system(2, 5, "full"), seed=0)
    assert res.certificate.symmetry == 2 and res.certificate.paths_tracked == 8
    assert "gamma trick" in res.certificate.method


@pytest.mark.parametrize("tracker", ["numpy", "numba"])
@pytest.mark.parametrize("form, cycle, winding", [
    ({(0, 1): 0.5, (0, 0): -2.0}, [1, 1], [0, 1]),  # x0 (x1 - 2 x0): x1 = 2 and a regular root at infinity
    ({(1, 1): 1.0, (0, 1): -2.0, (0, 0): 4.0}, [2, 2], [0, 0]),  # (x1 - 2 x0)^2: a double root, cycle 2
    ({(0, 0): 1.0}, [2, 2], [1, 1]),  # x0^2: both paths to infinity as (1 - t)^(1/2)
])
def test_cauchy_loops_count_cycle_and_winding_of_x0(form, cycle, winding, tracker, monkeypatch):
    """The loop endgame's invariants on univariate quadrics whose Puiseux series are known, with the loops
    tracked by numpy and by the compiled kernel."""
    from nbody_eq.homotopy import QuadricHomotopy, SolveOptions, cauchy_loops, kernel

    if tracker == "numba" and not kernel.available():
        pytest.skip("numba is not installed")
    monkeypatch.setenv(kernel.KERNEL_ENV, tracker)

    A = np.zeros((1, 2, 2))
    for (a, b), v in form.items():
        A[0, a, b] = A[0, b, a] = v
    hom = QuadricHomotopy(A, np.exp(0.7j))
    S = hom.start_solutions(half=False)
    a = np.array([1.0, 0.3 + 0.2j])
    tr = track_paths(hom, S / (S @ a)[:, None], np.tile(a, (len(S), 1)),
                     SolveOptions(h_max=1e-3, endgame_start=1.0, history_ratio=2.0, stop_at_infinity=False))
    r = 1.0 - tr.history_t
    r[~(r > 0)] = np.nan
    pick = np.nanargmin(np.abs(np.log(r / 3e-3)), axis=1)  # the recorded point nearest 1 - t = 3e-3
    k = np.arange(len(S))
    assert np.all(r[k, pick] < 1e-2)
    L = cauchy_loops(hom, tr.history[k, pick], r[k, pick], SolveOptions(newton_tol=1e-8))
    order = np.argsort(L.winding, kind="stable")
    assert list(L.cycle[order]) == cycle and list(L.winding[order]) == winding
    assert np.all(L.x0_mean[L.winding > 0] < 1e-8)
    fin = L.winding == 0
    assert np.allclose(L.X_mean[fin, 1] / L.X_mean[fin, 0], 2.0, atol=1e-8)


def _x0_squared_ends(r_end: float, status: int, flat: bool = False):
    """x0^2 = 0 from a gamma-trick start: both paths go to infinity as x0 ~ (1 - t)^(1/2) (cycle number
    2), tracked with a dense endgame history and cut at their last recorded point with 1 - t >= r_end,
    given ``status``; ``flat``: x0 frozen at its last value there (no longer receding).  Returns the
    homotopy, the target, the charts and the cut TrackResult."""
    from nbody_eq.homotopy import QuadricHomotopy, SolveOptions, TrackResult
    from nbody_eq.homotopy.system import QuadricSystem

    A = np.zeros((1, 2, 2))
    A[0, 0, 0] = 1.0
    hom = QuadricHomotopy(A, np.exp(0.7j))
    S = hom.start_solutions(half=False)
    a = np.array([1.0, 0.3 + 0.2j])
    tr = track_paths(hom, S / (S @ a)[:, None], np.tile(a, (len(S), 1)),
                     SolveOptions(h_max=1e-3, endgame_start=1.0, history=64, history_ratio=2.0,
                                  stop_at_infinity=False))
    r = 1.0 - tr.history_t
    keep = np.isfinite(r) & (r >= r_end)
    hist = np.where(keep[:, :, None], tr.history, np.nan)
    ht = np.where(keep, tr.history_t, np.nan)
    last = np.nanargmax(ht, axis=1)
    k = np.arange(len(S))
    if flat:
        hist[..., 0] = np.where(keep, hist[k, last, 0][:, None], np.nan)
    end = TrackResult(X=hist[k, last].copy(), t=ht[k, last], status=np.full(len(S), status),
                      steps=tr.steps, history=hist, history_t=ht)
    return hom, QuadricSystem.from_forms(A), np.tile(a, (len(S), 1)), end


def test_a_failed_end_numerically_at_infinity_and_receding_is_diverging():
    """Endgame rule 4: a path whose step died just outside the stall zone, within loop_zone of t = 1,
    with |x0|/|X| below inf_tol_rate and falling at each of its last recorded points, counts as
    diverging (here with the loops off, so that only the rule decides).  The same end with x0 no longer
    falling, or not numerically at infinity, stays failed."""
    from nbody_eq.homotopy import SolveOptions
    from nbody_eq.homotopy.endgame import Endpoint, classify
    from nbody_eq.homotopy.tracker import PathStatus

    hom, system, chart, end = _x0_squared_ends(5e-6, PathStatus.FAILED)
    opts = SolveOptions(loop_radii=0, inf_tol_rate=1e-2)
    x0rel = np.abs(end.X[:, 0]) / np.linalg.norm(end.X, axis=1)
    assert np.all(1.0 - end.t < opts.loop_zone) and np.all(1.0 - end.t > opts.stall_zone)
    assert np.all(x0rel < opts.inf_tol_rate)
    labels, _ = classify(hom, system, end, chart, opts)
    assert np.all(labels == Endpoint.DIVERGING)
    labels, _ = classify(hom, system, _x0_squared_ends(5e-6, PathStatus.FAILED, flat=True)[3], chart, opts)
    assert np.all(labels == Endpoint.FAILED)
    labels, _ = classify(hom, system, end, chart, opts.replace(inf_tol_rate=1e-3))
    assert np.all(labels == Endpoint.FAILED)  # |x0|/|X| ~ 2e-3: not numerically at infinity


def test_a_stalled_end_receding_without_a_steady_power_is_decided_by_the_loops(monkeypatch):
    """Endgame rule 2 -> 3: a stalled end whose |x0|/|X| falls at each of its last recorded points, but not
    yet as a steady power of (1 - t), goes to the Cauchy loops before any Gauss-Newton at t = 1.  On
    hinged-panels 116 paths to infinity with cycle number 3 stall at 1 - t ~ 1e-9 with |x0|/|X| ~ 2e-3 and
    slopes 0.27 ... 0.33; Gauss-Newton at t = 1 found small residuals near the isotropic cone at infinity
    there, and they were counted singular.  Here x0^2 = 0 (both paths at infinity, cycle number 2) with a
    power-law test made too strict to pass, and Gauss-Newton replaced by one that calls every end it is
    given singular, as it did there: the loops count both diverging; with the loops off, Gauss-Newton
    decides."""
    from nbody_eq.homotopy import SolveOptions, endgame
    from nbody_eq.homotopy.endgame import Endpoint, classify
    from nbody_eq.homotopy.tracker import PathStatus

    def settle_as_singular(system, idx, x, labels, xs, opts):
        labels[idx] = Endpoint.SINGULAR
        xs[idx] = x

    monkeypatch.setattr(endgame, "_settle", settle_as_singular)
    hom, system, chart, end = _x0_squared_ends(5e-7, PathStatus.STALLED)
    opts = SolveOptions(power_spread=1e-9, inf_tol_rate=1e-5)  # no steady power, not at infinity yet
    x0rel = np.abs(end.X[:, 0]) / np.linalg.norm(end.X, axis=1)
    assert np.all(1.0 - end.t < opts.stall_zone)
    assert np.all((x0rel > opts.inf_tol_rate) & (x0rel < opts.finite_x0))
    labels, _ = classify(hom, system, end, chart, opts)
    assert np.all(labels == Endpoint.DIVERGING)
    labels, _ = classify(hom, system, end, chart, opts.replace(loop_radii=0))
    assert np.all(labels == Endpoint.SINGULAR)
