"""Benchmark: stability verdicts for 10⁵ attitude tuples of a 10-body chain.

The tuples are *fabricated* (random attitudes, not equilibria): the verdict code does not need
equilibria to be timed, only a linearisation to classify.  Their γ's are indefinite in every way, so
the mix of cheap and expensive cases is printed with the figure.

    python benchmarks/stability.py [--count 100000] [--bodies 10]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from nbody_eq.config import parse_config
from nbody_eq.model import System
from nbody_eq.stability import assess


def chain(n: int, rng: np.random.Generator) -> System:
    bodies = [{"name": f"b{i}", "mass": float(rng.uniform(1, 5)),
               "shape": {"box": rng.uniform(0.5, 3, 3).tolist()}} for i in range(n)]
    joints = [{"name": f"j{i}", "bodies": [f"b{i - 1}", f"b{i}"],
               "points": [rng.uniform(-1, 1, 3).tolist(), rng.uniform(-1, 1, 3).tolist()]}
              for i in range(1, n)]
    return System.from_config(parse_config({"name": "chain", "bodies": bodies, "joints": joints}))


def random_rotations(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    q = rng.normal(size=(*shape, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=100_000)
    parser.add_argument("--bodies", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    system = chain(args.bodies, rng)
    R = random_rotations(rng, (args.count, args.bodies))
    t0, c0 = time.perf_counter(), os.times()
    verdicts = assess(system, R)
    elapsed, c1 = time.perf_counter() - t0, os.times()
    cpu = sum(c1[:4]) - sum(c0[:4])  # this process and its workers
    mix = Counter(v.verdict.value for v in verdicts)
    even = sum(1 for v in verdicts if v.negative_modes > 0 and v.negative_modes % 2 == 0)
    qep = sum(1 for v in verdicts if v.reason and ("growth rate " in v.reason and "between 0" not in
                                                   v.reason or "imaginary" in v.reason))
    print(f"{args.count} fabricated attitude tuples, {args.bodies} bodies: verdicts in {elapsed:.2f} s "
          f"({elapsed / args.count * 1e6:.1f} µs each; {cpu:.2f} s CPU over {os.cpu_count()} cores)")
    print(f"  {even} had an even number > 0 of negative γ eigenvalues (not decided by γ alone); "
          f"{qep} of them needed the quadratic eigenvalue problem; verdicts {dict(mix)}")


if __name__ == "__main__":
    main()
