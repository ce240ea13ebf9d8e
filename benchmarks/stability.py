"""Benchmark: stability verdicts against the batched ``eigvalsh(γ)`` floor (issue 14, deliverable 3).

Workloads (one row each in the table):

- ``chain-N``: the real equilibria of a special-class chain of N boxes joined at the centres of their
  end faces, one branch (every body restricted with ``normal``; :func:`benchmarks.special_chain.
  chain_config`), found once with ``nbody_eq.solve(system, stability=False)`` and cached (``--cache``);
  all of them (the listing ``solve`` hands to the verdicts; ``--limit`` takes a random subset — which
  breaks up the classes of equilibria that share a verdict, see :func:`nbody_eq.stability.verdict.
  _sign_classes`);
- ``fabricated``: ``--count`` random attitude tuples of a random 10-body chain (not equilibria: γ is
  indefinite every way, nothing decouples — the worst case for the verdict code).

BLAS runs on one thread (``OPENBLAS_NUM_THREADS=1`` unless set: idle OpenBLAS threads spin and bill
whichever run comes next).  Figures are CPU seconds per equilibrium (``os.times``, with the worker
processes' time when they run), the minimum of ``--repeat`` runs (a batch under SMALL rows is judged
repeatedly per run), measured in one process and given as ratios against the reference run of the
same batch (the machine is noisy; the runs are interleaved):

- ``floor``: batched ``np.linalg.eigvalsh`` of the batch's γ matrices (from :func:`nbody_eq.stability.
  linearise`, 3n x 3n, untimed), in chunks of :data:`nbody_eq.stability.verdict.CHUNK` as production;
- ``serial``: ``assess_as_configured(system, R, workers=1)`` (production: the fast path, one verdict per
  sign class); ``serial/floor`` is the figure of the issue; ``classes``: how many rows were judged;
- ``per-row``: the same without the sign classes (the fast path on every row);
- ``general``: every row the general way (one full α, β, γ per equilibrium; the code before);
- ``default``: ``assess_as_configured(system, R)`` (the default worker count: 1, so ≈ 1 — the noise),
  and ``procs``: ``workers=os.cpu_count()`` forced (PARALLEL_MIN lowered so that they run) — CPU and
  wall time against ``serial``.

    python benchmarks/stability.py        # chain-8 (all 58840), paper-3.6-all-branches, fabricated 10⁵
    python benchmarks/stability.py --chain 8 9 10 --no-general   # + chain-9 (160184), chain-10 (494104)
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import os
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

# One BLAS thread unless asked otherwise (before numpy loads OpenBLAS): process_time bills every thread
# of the process, and after a threaded call (the general path's large products) OpenBLAS's idle threads
# spin for a while — the floor or the next run would pay for the previous one's threads.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from benchmarks.special_chain import chain_config  # noqa: E402
from nbody_eq.config import parse_config  # noqa: E402
from nbody_eq.model import System  # noqa: E402
from nbody_eq.stability import assess_as_configured, linearise  # noqa: E402
from nbody_eq.stability import verdict as V  # noqa: E402

SMALL = 5000  # rows per timed run at least (a small batch is judged repeatedly)
FLOOR_BLOCK = 4096  # rows whose γ is built (untimed) at a time for the floor: bounds memory at n = 10


def fabricated_chain(n: int, rng: np.random.Generator) -> System:
    """A chain of random boxes joined at random points (no special structure)."""
    bodies = [{"name": f"b{i}", "mass": float(rng.uniform(1, 5)),
               "shape": {"box": rng.uniform(0.5, 3, 3).tolist()}} for i in range(n)]
    joints = [{"name": f"j{i}", "bodies": [f"b{i - 1}", f"b{i}"],
               "points": [rng.uniform(-1, 1, 3).tolist(), rng.uniform(-1, 1, 3).tolist()]}
              for i in range(1, n)]
    return System.from_config(parse_config({"name": "chain", "bodies": bodies, "joints": joints}))


def random_rotations(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Uniformly random rotation matrices (..., 3, 3) from unit quaternions."""
    q = rng.normal(size=(*shape, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def chain_equilibria(n: int, cache: Path) -> tuple[System, np.ndarray]:
    """The special chain of n boxes (one branch) and all its equilibria, solved once and cached."""
    config = chain_config(n, restricted=True)
    system = System.from_config(parse_config(config))
    key = hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:16]
    path = cache / f"special-chain-{n}-{key}.npy"
    if path.exists():
        return system, np.load(path)
    import nbody_eq

    print(f"solving the special chain of {n} bodies (once; cached in {path}) ...", file=sys.stderr,
          flush=True)
    result = nbody_eq.solve(system, stability=False)
    R = np.array([e.rotations for e in result.equilibria])
    cache.mkdir(parents=True, exist_ok=True)
    np.save(path, R)
    return system, R


def cpu_now() -> float:
    """CPU seconds of this process and of its waited-for children (the worker processes)."""
    t = os.times()
    return t[0] + t[1] + t[2] + t[3]


def timed(run: Callable[[], float | None]) -> tuple[float, float]:
    """(CPU, wall) seconds of one run; ``run`` may return its own CPU time."""
    c0, w0 = cpu_now(), time.perf_counter()
    own = run()
    wall = time.perf_counter() - w0
    return (cpu_now() - c0 if own is None else own), wall


def repeated(run: Callable[[], float | None], times: int) -> float | None:
    """``run`` ``times`` times; the sum of its own CPU times if it reports them (:func:`timed`)."""
    own = [run() for _ in range(times)]
    return None if own[0] is None else sum(own)


def floor_run(system: System, R: np.ndarray) -> float:
    """CPU seconds of the batched eigvalsh of γ over the batch (γ built untimed, chunks of CHUNK)."""
    total = 0.0
    for s in range(0, len(R), FLOOR_BLOCK):
        gamma = linearise(system, R[s:s + FLOOR_BLOCK])[2]
        t0 = time.process_time()
        for c in range(0, len(gamma), V.CHUNK):
            np.linalg.eigvalsh(gamma[c:c + V.CHUNK])
        total += time.process_time() - t0
    return total


def mix(verdicts: list) -> str:
    """How the verdicts were decided: by γ alone, by a sign change of the determinant, or by the
    pencil's eigenvalues (from the reasons)."""
    kinds: Counter = Counter()
    for v in verdicts:
        r = v.reason or ""
        if "changes sign" in r:
            kinds["det"] += 1
        elif "growth rate" in r or "imaginary" in r or "too close" in r:
            kinds["pencil"] += 1
        else:
            kinds["gamma"] += 1
    classes = Counter(v.verdict.value for v in verdicts)
    return (f"decided by γ {kinds['gamma']}, det sign {kinds['det']}, pencil {kinds['pencil']}; "
            + ", ".join(f"{k} {c}" for k, c in sorted(classes.items())))


@contextlib.contextmanager
def patched(**values):
    """nbody_eq.stability.verdict's module constants (and functions) set to ``values`` for a while."""
    old = {k: getattr(V, k) for k in values}
    try:
        for k, v in values.items():
            setattr(V, k, v)
        yield
    finally:
        for k, v in old.items():
            setattr(V, k, v)


def per_row(system: System, R: np.ndarray) -> None:
    """The fast path on every row: no sign classes."""
    with patched(SIGN_CLASSES_MIN=10 ** 18):
        assess_as_configured(system, R, workers=1)


def general(system: System, R: np.ndarray) -> None:
    """Every row the general way (one full α, β, γ each; the verdict code before issue 14, item 3)."""
    plain = V._Plan(None, (), None)
    with patched(SIGN_CLASSES_MIN=10 ** 18, _assess_plain=lambda s, r: V._assess_general(s, plain, r)):
        assess_as_configured(system, R, workers=1)


def forced_procs(system: System, R: np.ndarray, cores: int) -> None:
    """``workers=cores`` with PARALLEL_MIN lowered so that the processes run whatever the batch size
    (the sign classes leave a quarter of a chain's listing to judge: below PARALLEL_MIN at n = 8)."""
    with patched(PARALLEL_MIN=2 * cores):
        assess_as_configured(system, R, workers=cores)


def measure(name: str, system: System, R: np.ndarray, repeat: int, procs: bool, slow: bool) -> dict:
    """One table row: floor, serial (production), per-row, general (and forced processes), per
    equilibrium, and ratios; the runs interleaved ``repeat`` times (the minimum of each kept), so
    that drift hits them alike."""
    N = len(R)
    inner = -(-SMALL // N)  # a small batch runs this many times per timed run (timer resolution)
    verdicts = assess_as_configured(system, R, workers=1)  # warm-up, and the mix
    reps = len(V._sign_classes(system, R)[0]) if N >= V.SIGN_CLASSES_MIN else N
    cores = os.cpu_count() or 1
    runs: dict[str, Callable[[], float | None]] = {
        "floor": lambda: floor_run(system, R),
        "serial": lambda: assess_as_configured(system, R, workers=1) and None,
        "default": lambda: assess_as_configured(system, R) and None,
        "per-row": lambda: per_row(system, R)}
    if slow:
        runs["general"] = lambda: general(system, R)
    if procs:
        runs["procs"] = lambda: forced_procs(system, R, cores)
    best: dict[str, tuple[float, float]] = {}
    for _ in range(repeat):
        for key, run in runs.items():
            cpu, wall = timed(lambda run=run: repeated(run, inner))
            cpu, wall = cpu / inner, wall / inner
            old = best.get(key, (np.inf, np.inf))
            best[key] = (min(old[0], cpu), min(old[1], wall))
    floor, (serial, serial_wall) = best["floor"][0], best["serial"]
    row = {"workload": name, "bodies": system.n, "N": N, "classes": reps,
           "floor µs": round(1e6 * floor / N, 2), "serial µs": round(1e6 * serial / N, 2),
           "serial/floor": round(serial / floor, 2),
           "per-row/floor": round(best["per-row"][0] / floor, 2)}
    if slow:
        row["general/floor"] = round(best["general"][0] / floor, 2)
    row["default/serial"] = round(best["default"][0] / serial, 2)
    if procs:
        forced, forced_wall = best["procs"]
        row[f"{cores} procs/serial cpu"] = round(forced / serial, 2)
        row["procs wall"] = round(forced_wall / serial_wall, 2)
    row["mix"] = mix(verdicts)
    return row


def config_equilibria(name: str) -> tuple[System, np.ndarray]:
    """An example config (configs/NAME.yaml) and its equilibria (``solve``, planar families)."""
    import nbody_eq

    system = nbody_eq.load_system(Path(__file__).resolve().parents[1] / "configs" / f"{name}.yaml")
    result = nbody_eq.solve(system, stability=False, spatial=False)
    return system, np.array([e.rotations for e in result.equilibria])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chain", type=int, nargs="*", default=[8], help="special chains of these sizes")
    parser.add_argument("--count", type=int, default=100_000, help="fabricated attitude tuples")
    parser.add_argument("--limit", type=int, default=None,
                        help="at most this many equilibria per chain (a random subset; default: all)")
    parser.add_argument("--config", nargs="*", default=["paper-3.6-all-branches"],
                        help="example configs (configs/NAME.yaml): their planar equilibria")
    parser.add_argument("--bodies", type=int, default=10, help="bodies of the fabricated chain")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-fabricated", action="store_true")
    parser.add_argument("--no-procs", action="store_true", help="skip the forced worker-process run")
    parser.add_argument("--no-general", action="store_true", help="skip the general-path run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "nbody-eq-bench")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    rows = []
    for n in args.chain:
        system, R = chain_equilibria(n, args.cache)
        if args.limit is not None and len(R) > args.limit:
            R = R[np.sort(rng.choice(len(R), args.limit, replace=False))]
        rows.append(measure(f"chain-{n}", system, R, args.repeat, not args.no_procs, not args.no_general))
        print(json.dumps(rows[-1], ensure_ascii=False), file=sys.stderr, flush=True)
    for name in args.config:
        system, R = config_equilibria(name)
        rows.append(measure(name, system, R, max(args.repeat, 10), not args.no_procs, not args.no_general))
        print(json.dumps(rows[-1], ensure_ascii=False), file=sys.stderr, flush=True)
    if not args.no_fabricated:
        system = fabricated_chain(args.bodies, rng)
        R = random_rotations(rng, (args.count, args.bodies))
        rows.append(measure("fabricated", system, R, args.repeat, not args.no_procs, not args.no_general))
    from tabulate import tabulate

    print(f"CPU per equilibrium, min of {args.repeat}; PARALLEL_MIN = {V.PARALLEL_MIN}, "
          f"{os.cpu_count()} CPUs")
    print(tabulate([[v for k, v in r.items() if k != "mix"] for r in rows],
                   headers=[k for k in rows[0] if k != "mix"]))
    for r in rows:
        print(f"  {r['workload']}: {r['mix']}")


if __name__ == "__main__":
    main()
