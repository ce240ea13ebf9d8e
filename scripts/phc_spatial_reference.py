"""Regenerate tests/data/phc_spatial_reference.json: PHCpack's answers for the spatial system of random
generic pairs.  One ``phc -b`` run takes 3-8 minutes here, so the tests
compare against this stored data; ``tests/test_spatial_phc.py`` keeps one live comparison (n = 1).

    python scripts/phc_spatial_reference.py [--seeds 1 2 3]

For each seed: the random generic pair of ``tests/systems.py`` (random inertia axes, joint points off
every principal plane), stored as its configuration (so the test rebuilds the identical system); the
exact forms our solver sees (dimensionless A) written for phc with 17 significant digits; phc's
finite / real regular counts and its real solutions (Newton-polished on the same forms, in the
family's variable order u_1, w_1, u_2, w_2), its wall time, and the phc version.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))

import numpy as np  # noqa: E402
from oracles.phc_spatial import phc_version, solve_spatial_phc  # noqa: E402

from nbody_eq.config import parse_config  # noqa: E402
from nbody_eq.equilibria.spatial import family_of, spatial_system  # noqa: E402
from nbody_eq.model import System  # noqa: E402

OUT = os.path.join(HERE, "..", "tests", "data", "phc_spatial_reference.json")


def random_pair_config(seed: int) -> dict:
    """The configuration of ``tests/systems.random_system(default_rng(seed), 2)``, as plain data."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    bodies = []
    for i in range(2):
        a, b, c = rng.uniform(0.5, 3.0, 3)
        moments = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 12.0
        Q = Rotation.random(random_state=rng).as_matrix()
        inertia = (Q @ np.diag(moments) @ Q.T).tolist()
        bodies.append({"name": f"b{i}", "mass": float(rng.uniform(0.5, 5.0)), "inertia": inertia})
    pts = rng.uniform(-2, 2, (2, 3)).tolist()
    return {"name": f"random-pair-{seed}", "bodies": bodies,
            "joints": [{"name": "j0", "bodies": ["b0", "b1"], "points": pts}]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    args = ap.parse_args(argv)
    cases = []
    for seed in args.seeds:
        cfg = random_pair_config(seed)
        system = System.from_config(parse_config(cfg))
        _, fam = family_of(system)
        res = solve_spatial_phc(spatial_system(fam.A_blocks()))
        print(f"seed {seed}: phc {res.seconds:.0f} s, {len(res.finite)} finite, {len(res.real)} real "
              f"regular, {res.singular} singular", file=sys.stderr, flush=True)
        cases.append({"seed": seed, "config": cfg, "phc_seconds": round(res.seconds, 1),
                      "finite": len(res.finite), "singular": res.singular, "real": len(res.real),
                      "real_solutions": np.round(res.real, 12).tolist()})
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as fh:
        json.dump({"phc_version": phc_version(), "command": "phc -b",
                   "generator": "scripts/phc_spatial_reference.py", "cases": cases}, fh, indent=1)
    print(f"wrote {OUT}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
