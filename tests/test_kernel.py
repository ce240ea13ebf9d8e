"""The compiled homotopy kernel (issue 22) against the numpy tracker: the same evaluation, the same
linear algebra, the same endpoints and classifications on planar and spatial systems; the choice of
kernel; numba stays out of the light commands; the compiled code is reused from the disk cache; and
the fixed costs around it (connected components without scipy.sparse)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from systems import random_system

from nbody_eq.equilibria.spatial import family_of, parameter_start, spatial_start, spatial_system, start_data
from nbody_eq.homotopy import (
    QuadricHomotopy,
    SolveOptions,
    kernel,
    random_planar_system,
    solve_planar_system,
    solve_quadric_system,
    track_paths,
)

numba_only = pytest.mark.skipif(not kernel.available(), reason="numba is not installed")
ROOT = Path(__file__).parent.parent


@pytest.fixture(autouse=True)
def _no_kernel_env(monkeypatch):
    monkeypatch.delenv(kernel.KERNEL_ENV, raising=False)


def _same_rows(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Every row of a has a row of b within tol and vice versa (the same set, any order)."""
    if a.shape != b.shape:
        return False
    if not len(a):
        return True
    dist = np.abs(a[:, None, :] - b[None, :, :]).max(axis=2)
    return bool(dist.min(axis=1).max() < tol and dist.min(axis=0).max() < tol)


def _both(solve):
    return {name: solve(SolveOptions(kernel=name)) for name in ("numba", "numpy")}


def _assert_same_answer(fast, slow, tol: float = 1e-9) -> None:
    assert _same_rows(fast.real_solutions, slow.real_solutions, tol)
    assert _same_rows(fast.complex_solutions, slow.complex_solutions, tol)
    cf, cs = fast.certificate, slow.certificate
    for field in ("complete", "bezout", "paths_tracked", "finite_regular", "singular", "diverging", "failed"):
        assert getattr(cf, field) == getattr(cs, field), field


# ------------------------------------------------------------------------------- the pieces, one by one
@numba_only
@pytest.mark.parametrize("kind", ["linear", "polynomial"])
def test_compiled_evaluation_is_the_numpy_evaluation(kind):
    """H, H_X and H_t from the sparse coefficient arrays equal QuadricHomotopy.evaluate (dense forms)."""
    from nbody_eq.homotopy import compiled

    rng = np.random.default_rng(4)
    P = random_planar_system(3, rng, "chain")
    A = np.zeros((6, 7, 7))
    A[:3, 1:, 1:] = P
    if kind == "linear":
        hom = QuadricHomotopy(A, gamma=np.exp(1j))
    else:
        hom = QuadricHomotopy.polynomial(np.stack([A, rng.standard_normal(A.shape), 1j * A]))
    sp = hom.sparse()
    assert len(sp.row) < hom.forms[0].size  # sparse: only the nonzero upper-triangle entries
    X = rng.standard_normal((5, 7)) + 1j * rng.standard_normal((5, 7))
    chart = rng.standard_normal((5, 7)) + 1j * rng.standard_normal((5, 7))
    t = rng.random(5)
    H, J, Ht = hom.evaluate(X, t, chart)
    for p in range(5):
        h, jac, ht = np.empty(7, complex), np.empty((7, 7), complex), np.empty(7, complex)
        w, dw = np.empty(len(sp.row), complex), np.empty(len(sp.row), complex)
        compiled.evaluate(sp.kind, sp.gamma, sp.row, sp.col_a, sp.col_b, sp.vals, X[p], t[p], chart[p],
                          h, jac, ht, w, dw)
        assert np.allclose(h, H[p], rtol=1e-13, atol=1e-13)
        assert np.allclose(jac, J[p], rtol=1e-13, atol=1e-13)
        assert np.allclose(ht, Ht[p], rtol=1e-13, atol=1e-13)


@numba_only
def test_hand_written_lu_solves_and_refuses_singular_matrices():
    from nbody_eq.homotopy import compiled

    rng = np.random.default_rng(5)
    A = rng.standard_normal((13, 13)) + 1j * rng.standard_normal((13, 13))
    b = rng.standard_normal(13) + 1j * rng.standard_normal(13)
    LU, piv, x = A.copy(), np.zeros(13, np.int64), b.copy()
    assert compiled.lu(LU, piv) and compiled.lu_solve(LU, piv, x)
    assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-10)
    A[:, 4] = 0.0  # exactly singular: refused, as LAPACK's zero pivot is
    assert not compiled.lu(A.copy(), piv)


# ------------------------------------------------------------------------------- whole tracks and solves
@numba_only
def test_both_trackers_take_every_path_to_the_same_end():
    P = random_planar_system(4, np.random.default_rng(2), "full")
    A = np.zeros((8, 9, 9))
    A[:4, 1:, 1:] = P
    for i in range(4):
        A[4 + i, 1 + 2 * i, 1 + 2 * i] = A[4 + i, 2 + 2 * i, 2 + 2 * i] = 1.0
        A[4 + i, 0, 0] = -1.0
    hom = QuadricHomotopy(A, gamma=np.exp(2.0j))
    X0 = hom.start_solutions()
    a = np.random.default_rng(0).standard_normal(9) + 0.5j
    X0 = X0 / (X0 @ a)[:, None]
    fast, slow = (track_paths(hom, X0, np.tile(a, (len(X0), 1)), SolveOptions(kernel=name))
                  for name in ("numba", "numpy"))
    assert np.array_equal(fast.status, slow.status)
    reached = fast.status == 0
    assert reached.sum() > len(X0) // 2
    xf = fast.X[reached] / fast.X[reached, :1]
    xs = slow.X[reached] / slow.X[reached, :1]
    assert np.abs(xf - xs).max() < 1e-6 * np.abs(xs).max()  # the same point to the corrector's tolerance
    assert np.abs(fast.steps - slow.steps).max() <= 2  # the same step control (round-off apart)


@numba_only
@pytest.mark.parametrize("n, pattern", [(3, "full"), (4, "chain")])
def test_planar_branch_same_solutions_with_either_kernel(n, pattern):
    P = random_planar_system(n, np.random.default_rng([7, n]), pattern)
    res = _both(lambda o: solve_planar_system(P, options={"kernel": o.kernel}))
    assert res["numba"].certificate.complete and len(res["numba"].real_solutions) > 0
    _assert_same_answer(res["numba"], res["numpy"])


@pytest.mark.slow
@numba_only
def test_spatial_pair_same_solutions_with_either_kernel():
    """A generic pair: the parameter homotopy from the stored member (forms polynomial in t) and one
    body's total-degree product start (linear in t), with each kernel."""
    system = random_system(np.random.default_rng(1), 2)
    _, fam = family_of(system)
    qs = spatial_system(fam.A_blocks())
    res = _both(lambda o: solve_quadric_system(qs, parameter_start(start_data(2), fam), options=o))
    assert res["numba"].certificate.complete and res["numba"].certificate.finite_regular == 960
    _assert_same_answer(res["numba"], res["numpy"])
    A = np.random.default_rng(3).standard_normal((1, 1, 3, 3))
    one = spatial_system(A + A.transpose(0, 1, 3, 2))  # one free body: the product start, 64 paths
    res = _both(lambda o: solve_quadric_system(one, spatial_start(1), options=o))
    assert res["numba"].certificate.complete and res["numba"].certificate.bezout == 64
    _assert_same_answer(res["numba"], res["numpy"])


# ------------------------------------------------------------------------------- choosing the kernel
def test_the_environment_variable_chooses_and_numpy_never_loads_numba(monkeypatch):
    assert kernel.choose("numpy") == "numpy"
    assert kernel.choose() == ("numba" if kernel.available() else "numpy")
    monkeypatch.setenv(kernel.KERNEL_ENV, "numpy")
    assert kernel.choose("auto") == kernel.choose("numba") == "numpy"  # the variable wins

    def refuse():
        raise AssertionError("the numpy path loaded the compiled kernel")

    monkeypatch.setattr(kernel, "load", refuse)
    res = solve_planar_system(random_planar_system(2, np.random.default_rng(0)))
    assert res.certificate.complete
    monkeypatch.setenv(kernel.KERNEL_ENV, "fortran")
    with pytest.raises(ValueError, match="NBODY_EQ_KERNEL"):
        kernel.choose()


def test_auto_uses_numba_for_big_solves_or_once_it_is_loaded(monkeypatch):
    monkeypatch.setattr(kernel, "_STATE", {"available": True})
    min_work = SolveOptions().kernel_min_work
    planar4, spatial2 = 128 * 9**2, 240 * 13**2  # paths × m²
    assert kernel.choose("auto", planar4, min_work) == "numpy"  # loading would cost more than it saves
    assert kernel.choose("auto", spatial2, min_work) == "numba"
    assert kernel.choose("numba", 1, min_work) == "numba"
    kernel._STATE["kernel"] = object()  # loaded already: free to use
    assert kernel.choose("auto", planar4, min_work) == "numba"
    monkeypatch.setattr(kernel, "_STATE", {"available": False})
    assert kernel.choose("auto", spatial2) == "numpy"
    with pytest.raises(ValueError, match="not installed"):
        kernel.choose("numba")


def test_cache_dir_falls_back_to_the_user_cache_when_the_package_is_read_only(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", "")  # unset for the test, restored afterwards
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert kernel._cache_dir().endswith("__pycache__")  # this checkout is writable
    monkeypatch.setattr(kernel.os, "access", lambda *a: False)
    path = kernel._cache_dir()
    assert path == str(tmp_path / "nbody-eq" / "numba") and Path(path).is_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == path  # where numba will look when it is imported


def _run(code: str) -> str:
    env = {k: v for k, v in os.environ.items() if k != kernel.KERNEL_ENV}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.slow
def test_help_validate_and_a_small_solve_import_neither_numba_nor_scipy_sparse():
    """The light commands never load numba; a small solve (one body: no homotopy worth the kernel)
    neither: loading it would cost more than it saves; nor does it import scipy.sparse, matplotlib or
    dask."""
    code = (
        "import sys\n"
        "from click.testing import CliRunner\n"
        "from nbody_eq.cli import main\n"
        "heavy = ('numba', 'nbody_eq.homotopy.compiled', 'scipy.sparse', 'matplotlib', 'dask')\n"
        "r = CliRunner().invoke(main, ['--help']); assert r.exit_code == 0, r.output\n"
        "r = CliRunner().invoke(main, ['validate', 'configs/generic-pair.yaml']); assert r.exit_code == 0\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
        "r = CliRunner().invoke(main, ['solve', 'configs/single-box.yaml', '--quiet'])\n"
        "assert r.exit_code == 0, r.output\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    assert _run(code).split("\n") == ["[]", "[]"]


@pytest.mark.slow
@numba_only
def test_a_second_process_reuses_the_compiled_code_from_the_disk_cache():
    code = ("from nbody_eq.homotopy import kernel\n"
            "fn, info = kernel.load()\n"
            "print(info.cached, round(info.seconds, 2))\n")
    kernel.load()  # in this process: compiles if this checkout's cache is cold (once per install)
    cached, _seconds = _run(code).split()
    assert cached == "True"  # numba's own statistics: a cache hit, no compilation


# ------------------------------------------------------------------------------- fixed costs
def test_components_are_scipy_connected_components():
    """The numpy union-find labels every graph as scipy's connected_components does (renumbered in order
    of first appearance), including a long path (many hooking rounds) and isolated nodes."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from nbody_eq.graphs import connected_components as components
    from nbody_eq.graphs import first_seen_labels

    rng = np.random.default_rng(0)
    graphs = [(1, rng.integers(0, 1, (2, 0)))] + [(m, rng.integers(0, m, (2, e)))
                                                   for m, e in [(7, 3), (300, 250), (2000, 1900), (50, 500)]]
    perm = rng.permutation(5000)
    graphs.append((5000, np.stack([perm[:-1], perm[1:]])))
    for m, (rows, cols) in graphs:
        _, ref = connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(m, m)),
                                      directed=False)
        assert np.array_equal(components(m, rows, cols), first_seen_labels(ref))


# ------------------------------------------------------------------------------- planar parameter homotopy
def test_stored_planar_members_are_complete_by_bezout():
    """The shipped generic members: 4^n solutions (Bézout's bound), one per ± pair stored, each refining
    to round-off on its own system, all distinct."""
    from nbody_eq.equilibria.planar_system import planar_system, start_data
    from nbody_eq.homotopy import dedupe

    for n in (5, 6):
        data = start_data(n)
        assert data.count == 4**n and len(data.solutions) * 2 == 4**n
        system = planar_system(data.P)
        assert system.residuals(data.solutions).max() < 1e-12
        assert len(dedupe(data.solutions, system.symmetry, 1e-7)) == len(data.solutions)
        assert np.abs(data.P.imag).max() > 0.1  # a complex member: off the real discriminant


def test_planar_parameter_path_runs_from_the_member_to_the_target():
    from nbody_eq.equilibria.planar_system import parameter_start, planar_system, start_data

    data = start_data(5)
    target = planar_system(random_planar_system(5, np.random.default_rng(3)))
    G = planar_system(data.P).forms
    for rng in (None, np.random.default_rng(1)):
        C = parameter_start(data, target).path(rng)
        assert np.allclose(C[0], G) and np.allclose(C.sum(axis=0), target.forms)  # t = 0 and t = 1
        assert np.allclose(C[:, 5:].sum(axis=0), target.forms[5:])  # the circles never move
    assert len(C) == 3 and np.abs(C[2]).max() > 0.1  # a restart bends the path


@pytest.mark.slow
@numba_only
def test_planar_parameter_homotopy_equals_total_degree_with_fewer_steps():
    """n = 5: the same real and complex solutions and the same path accounting in meaning (4^n start
    solutions, half of them tracked), with fewer corrector steps than total degree."""
    from nbody_eq.homotopy import tracker

    P = random_planar_system(5, np.random.default_rng([11, 5]), "full")
    out = {}
    for method in ("total-degree", "parameter"):
        before = tracker.WORK["evaluations"]
        out[method] = solve_planar_system(P, method=method, options={"kernel": "numba"})
        out[method, "work"] = tracker.WORK["evaluations"] - before
    td, pa = out["total-degree"], out["parameter"]
    _assert_same_answer(pa, td)
    assert pa.certificate.bezout == 1024 and pa.certificate.paths_tracked == 512
    assert "parameter homotopy" in pa.certificate.method and "total-degree" in td.certificate.method
    assert out["parameter", "work"] < 0.95 * out["total-degree", "work"]
    auto = solve_planar_system(P, options={"kernel": "numba"})
    assert auto.certificate.method == pa.certificate.method  # the default for dense branches of 5+ bodies
    chain = solve_planar_system(random_planar_system(5, np.random.default_rng(2), "chain"))
    assert "total-degree" in chain.certificate.method  # sparser than the member: total degree is cheaper


# ------------------------------------------------------------------------------- the endpoint work
def _exact_residual(forms: np.ndarray, x: np.ndarray) -> np.ndarray:
    """|F_k(x)| of X = (1, x) in exact rational arithmetic on the double inputs, rounded once."""
    from fractions import Fraction

    X = [complex(1.0)] + [complex(v) for v in x]
    out = []
    for Q in forms:
        re = im = Fraction(0)
        for a in range(len(X)):
            for b in range(len(X)):
                q = complex(Q[a, b])
                ar, ai, br, bi = (Fraction(v) for v in (X[a].real, X[a].imag, X[b].real, X[b].imag))
                qr, qi = Fraction(q.real), Fraction(q.imag)
                pr, pi = ar * br - ai * bi, ar * bi + ai * br
                re += qr * pr - qi * pi
                im += qr * pi + qi * pr
        out.append(abs(complex(float(re), float(im))))
    return np.array(out)


@numba_only
def test_error_free_product_and_sum_are_exact():
    """Dekker's product and the compensated sum are exact in double arithmetic (they break silently when
    compiled with fastmath's reassociation or contraction: the error term comes out 0)."""
    from fractions import Fraction

    c = kernel._compiled()
    rng = np.random.default_rng(11)
    acc, exact = np.zeros(3), Fraction(0)
    for a, b, v in rng.standard_normal((200, 3)) * 10.0 ** rng.integers(-8, 8, (200, 3)):
        p, e = c.two_prod(a, b)
        assert Fraction(p) + Fraction(e) == Fraction(a) * Fraction(b)
        c.add_triple(v, a, b, acc)
        exact += Fraction(v) * Fraction(a) * Fraction(b)
    total = Fraction(acc[0]) + Fraction(acc[1]) + Fraction(acc[2])
    assert abs(float(total - exact)) <= 1e-28 * float(sum(abs(x) for x in acc[:1])) + 1e-300


@numba_only
@pytest.mark.parametrize("dtype", [float, complex])
def test_compiled_refine_is_numpys_and_its_residuals_are_as_accurate_as_longdouble(dtype):
    """Newton on the affine system: the compiled refine (compensated residuals) reaches numpy's points
    (longdouble residuals) to round-off, and its residuals are at least as close to the exact ones."""
    from nbody_eq.homotopy import QuadricSystem, refine

    rng = np.random.default_rng(12)
    nvar = 5
    forms = rng.standard_normal((nvar, nvar + 1, nvar + 1))
    if dtype is complex:
        forms = forms + 1j * rng.standard_normal(forms.shape)
    system = QuadricSystem.from_forms(forms)
    # points near solutions: the ends of a solve (the kernel solves it; numpy refines the same ends)
    res = solve_quadric_system(system, options=SolveOptions(kernel="numpy"))
    x0 = res.real_solutions if dtype is float else res.finite_solutions  # real points: real arithmetic
    assert len(x0) and x0.dtype == np.dtype(dtype)
    x0 = x0 * (1 + 1e-7 * rng.standard_normal(x0.shape))
    fast, _, _ = refine(system, x0, options=SolveOptions(kernel="numba"), conditioning=False)
    slow, _, rc = refine(system, x0, options=SolveOptions(kernel="numpy"))
    assert fast.dtype == slow.dtype and np.all(rc > 0)
    assert np.abs(fast - slow).max() <= 1e-13 * np.abs(slow).max()
    exact = np.array([_exact_residual(system.forms, x) for x in slow])
    longdouble = np.abs(system.affine(slow, extended=True)[0])
    compensated = kernel.residuals(system.sparse, slow)
    scale = np.abs(system.forms).sum(axis=(1, 2)) * np.maximum(1, np.abs(slow).max(axis=1))[:, None] ** 2
    assert np.all(np.abs(compensated - exact) <= 1e-30 * scale + 1e-15 * exact)
    assert np.abs(compensated - exact).max() <= np.abs(longdouble - exact).max() + 1e-30


@numba_only
def test_rcond_bounds_bracket_the_svd_and_the_decision_is_the_svds():
    """e <= rcond <= m e from the compiled ‖R⁻¹‖_F on matrices of every conditioning around rcond_tol, and
    well_conditioned decides exactly as rcond() > tol (taking the SVD only between the bounds)."""
    from nbody_eq.homotopy import rcond
    from nbody_eq.homotopy.endgame import well_conditioned

    c = kernel._compiled()
    rng = np.random.default_rng(13)
    m, tol = 12, SolveOptions().rcond_tol
    mats = []
    for s_min in np.geomspace(1e-14, 1e-2, 60):
        U, _ = np.linalg.qr(rng.standard_normal((m, m)) + 1j * rng.standard_normal((m, m)))
        V, _ = np.linalg.qr(rng.standard_normal((m, m)) + 1j * rng.standard_normal((m, m)))
        mats.append((U * np.geomspace(1.0, s_min, m)) @ V * rng.uniform(0.1, 10, (m, 1)))
    singular = mats[0].copy()
    singular[3] = 0.0
    J = np.array(mats + [singular])
    inv = np.array([c.inverse_frobenius(A.copy(), np.zeros(m, np.int64), np.zeros(m, complex)) for A in J])
    lo, hi = kernel.rcond_bounds(inv, m)
    exact = rcond(J)
    assert inv[-1] == -1 and hi[-1] == 0 and exact[-1] < 1e-15
    assert np.all(lo[:-1] <= exact[:-1] * (1 + 1e-6)) and np.all(exact[:-1] <= hi[:-1] * (1 + 1e-6))
    asked = []

    def jacobians(rows):
        asked.extend(rows)
        return J[rows]

    assert np.array_equal(well_conditioned(inv, m, tol, jacobians), exact > tol)
    assert 0 < len(asked) < len(J) // 2  # the SVD only where the bounds straddle the threshold


# ------------------------------------------------------------------------------- tracker threads
@pytest.mark.slow
@numba_only
def test_tracker_threads_track_the_chunks_at_once_and_give_the_same_answer(monkeypatch):
    """A generic pair in chunks of 48 paths (5 chunks; the endpoint work, Newton at t = 1 and refinement,
    in chunks of 48 rows too): on three tracker threads the chunks are tracked on the pool's threads, and
    every endpoint, every count and the certificate are those of one thread, bit for bit (each path is
    tracked alone).  With numpy chosen the threads are not used."""
    from nbody_eq.homotopy import solver, tracker, tracker_threads

    monkeypatch.setattr(kernel, "ROWS", 48)

    system = random_system(np.random.default_rng(1), 2)
    _, fam = family_of(system)
    qs = spatial_system(fam.A_blocks())
    names: list[str] = []
    real_track = solver.track_paths

    def recording(*args, **kwargs):
        import threading

        names.append(threading.current_thread().name)
        return real_track(*args, **kwargs)

    monkeypatch.setattr(solver, "track_paths", recording)

    def run(threads: int, kernel_name: str = "numba"):
        names.clear()
        with tracker_threads(threads):
            res = solve_quadric_system(qs, parameter_start(start_data(2), fam),
                                       options=SolveOptions(kernel=kernel_name, chunk=48))
        return res, list(names)

    one, seen_one = run(1)
    before = tracker.WORK["paths"]
    three, seen_three = run(3)
    assert tracker.WORK["paths"] - before >= 240  # every path counted once, under the lock
    assert len(seen_one) >= 5 and all(not n.startswith("tracker") for n in seen_one)
    assert len(seen_three) == len(seen_one) and all(n.startswith("tracker") for n in seen_three)
    assert len({n for n in seen_three}) > 1
    np.testing.assert_array_equal(three.real_solutions, one.real_solutions)
    np.testing.assert_array_equal(three.complex_solutions, one.complex_solutions)
    assert three.certificate == one.certificate
    _, seen_numpy = run(3, "numpy")
    assert seen_numpy and all(not n.startswith("tracker") for n in seen_numpy)
    with pytest.raises(ValueError, match="at least 1"):
        with tracker_threads(0):
            pass
