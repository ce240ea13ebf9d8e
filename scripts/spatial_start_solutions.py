"""Compute the start solutions of the spatial parameter homotopies (package data).

    python scripts/spatial_start_solutions.py [--n 2 3] [--seed 20260512] [--loops 1]

For each tree shape (n = 2, n = 3; every tree of three bodies is a chain after relabelling) a
generic complex member of the family of :mod:`nbody_eq.equilibria.spatial` is drawn from ``--seed``
and solved by the *total-degree* homotopy (2^(6n) paths, a quarter tracked by symmetry).  Its
certificate must be complete (finite regular + diverging = 2^(6n), nothing singular or failed).
Then ``--loops`` monodromy loops (start -> random member -> random member -> start, tracking every
solution) must return a permutation of the same set: a new solution would prove the set incomplete.
The finite solutions (one per orbit, complex64; refined on loading) go to
``nbody_eq/homotopy/data/spatial_n{n}.npz`` with the family point, the count and the provenance.

Takes about half a minute for n = 2 and 20-40 minutes for n = 3 on one core; progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from nbody_eq.equilibria.spatial import (  # noqa: E402
    SpatialFamily,
    family_forms_along,
    spatial_forms,
    spatial_start,
    spatial_symmetry,
    start_data_path,
)
from nbody_eq.homotopy import (  # noqa: E402
    ParameterStart,
    QuadricSystem,
    SolveOptions,
    dedupe,
    orbit_pairs,
    solve_quadric_system,
)


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def monodromy_loop(fam0: SpatialFamily, x: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """Track the solutions x of fam0 around start -> a -> b -> start; returns the endpoints."""
    n = fam0.n
    a, b = SpatialFamily.random(n, rng), SpatialFamily.random(n, rng)
    sym = spatial_symmetry(n)
    legs = [(fam0, a), (a, b), (b, fam0)]
    cur = x
    for k, (p, q) in enumerate(legs):
        forms = family_forms_along(p, q)
        start = ParameterStart(np.hstack([np.ones((len(cur), 1)), cur]), len(cur) * sym.order,
                               lambda rng, f=forms: f, representatives=True)
        target = QuadricSystem.from_forms(spatial_forms(q.A_blocks()), sym)
        res = solve_quadric_system(target, start, seed=k, options=SolveOptions(max_restarts=0),
                                   progress=log)
        c = res.certificate
        if not c.complete or c.finite_regular != len(cur) * sym.order:
            return cur, f"leg {k} not clean: {c.reason}"
        cur = dedupe(res.finite_solutions, sym, 1e-7)
    return cur, "ok"


def describe_singular(system: QuadricSystem, x: np.ndarray) -> str:
    """Norms, residuals and kernel dimensions of singular endpoints (positive-dimensional components
    are harmless for the parameter homotopy, which starts from the isolated solutions only)."""
    if len(x) == 0:
        return ""
    _, J = system.affine(x)
    sv = np.linalg.svd(J / np.linalg.norm(J, axis=2, keepdims=True), compute_uv=False)
    kernel = np.sum(sv <= 1e-7 * sv[:, :1], axis=1)
    return (f"{len(x)} singular endpoints: |x| in [{np.linalg.norm(x, axis=1).min():.3g}, "
            f"{np.linalg.norm(x, axis=1).max():.3g}], max residual {system.residuals(x).max():.2e}, "
            f"kernel dimensions {np.bincount(kernel).tolist()}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--seed", type=int, default=20260512)
    ap.add_argument("--loops", type=int, default=1)
    ap.add_argument("--from-raw", action="store_true",
                    help="reuse the total-degree result of an earlier run ($TMPDIR/spatial_start_n*_raw.npz)")
    args = ap.parse_args(argv)
    for n in args.n:
        rng = np.random.default_rng([args.seed, n])
        fam = SpatialFamily.random(n, rng)
        sym = spatial_symmetry(n)
        system = QuadricSystem.from_forms(spatial_forms(fam.A_blocks()), sym)
        raw = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"spatial_start_n{n}_raw.npz")
        if args.from_raw:
            with np.load(raw) as z:
                finite, singular = z["finite"], z["singular"]
                cert = json.loads(str(z["certificate"]))
        else:
            t0 = time.perf_counter()
            res = solve_quadric_system(system, spatial_start(n), seed=args.seed, progress=log,
                                       options=SolveOptions(chunk=2048))
            log(f"n = {n}: total degree in {time.perf_counter() - t0:.0f} s: {res.certificate}")
            finite, singular = res.finite_solutions, res.singular_solutions
            cert = res.certificate.as_dict()
            np.savez(raw, finite=finite, singular=singular, certificate=json.dumps(cert))
        sing_note = describe_singular(system, singular)
        if sing_note:
            log(sing_note)
        if not cert["complete"] or cert["failed"]:
            log("not a clean certificate: tracking failed")
            return 1
        x = dedupe(finite, sym, 1e-7)
        assert len(x) * sym.order == cert["finite_regular"]
        checks = []
        for loop in range(args.loops):
            y, status = monodromy_loop(fam, x, rng)
            if status != "ok":
                log(f"monodromy loop {loop}: {status}")
                return 1
            both = np.vstack([x, y])
            new = len(dedupe(both, sym, 1e-7)) - len(x)
            moved = int(np.sum(np.linalg.norm(x - y, axis=1) > 1e-6))
            log(f"monodromy loop {loop}: {len(y)} endpoints, {new} new solutions, {moved} moved")
            if new or len(orbit_pairs(y, sym, 1e-7)):
                log("monodromy found solutions outside the set: it is incomplete")
                return 1
            checks.append(f"loop {loop}: permutation of the set ({moved} of {len(x)} moved)")
        provenance = (f"generic complex member (seed {args.seed}), {cert['finite_regular']} finite solutions "
                      f"by total degree ({cert['bezout']} start solutions: {cert['finite_regular']} finite "
                      f"regular, {cert['diverging']} diverging, {cert['singular']} singular"
                      + (f" [{sing_note}]" if sing_note else "") + ", 0 failed); monodromy "
                      + "; ".join(checks))
        path = start_data_path(n)
        os.makedirs(os.path.dirname(str(path)), exist_ok=True)
        np.savez_compressed(str(path), K=fam.K, V=fam.V, solutions=x.astype(np.complex64),
                            count=cert["finite_regular"], provenance=provenance)
        log(f"wrote {path}: {provenance}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
