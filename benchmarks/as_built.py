"""Benchmark of the mechanism as built (issue 20): a 1 t bus with 1…4 arrays on sprung drive hinges
(4…7 coordinates), and configs/bus-two-arrays.yaml (two arrays and a boom on a universal joint: 7).

    python benchmarks/as_built.py [--batch 1000] [--quiet 2] [--cases 1,2,3,4,boom] [--no-oracle]
                                  [--library DIR] [--seed 0] [--boxes 0]

Per system, the library's solve (``nbody_eq.solve(nbody_eq.load_system(file))``, verdicts included):
wall and CPU seconds, paths tracked and finite roots (when a homotopy was used, '-' otherwise), the
attitude tuples it found, its classes, whether it calls the result complete, and the peak RSS of this
process so far (resource.getrusage); the Krawczyk proofs (the search and the proofs of its points timed
apart, on the nondimensional system): seconds of the search, seconds of the proofs, tuples proven, proven
pairwise distinct; with ``--boxes N`` the branch and prune over the whole domain
(``as_built_certificate.certify``, budget N boxes): seconds, boxes processed, excluded, left over, zeros
certified; then the independent oracle (tests/oracles/as_built.py: rounds
of multi-start Newton, ``--batch`` random starts and as many on the principal axes, until ``--quiet``
rounds add nothing; '+' after the starts: it stopped still finding): its distinct critical points, its
classes, seconds and starts; last the comparison — library classes that are verified critical points of
the oracle's V, classes only the library lists, classes only the oracle found — and the library's speed
against the oracle's in the same process.  If the library does not accept the as-built keys
(``built``, ``rest``) the library columns say so and the oracle runs alone.  ``--library DIR`` imports
nbody_eq from another checkout.  Progress goes to stderr.  Prints figures; not a timed test.

Targets (issue 20): 5 coordinates ≤ 10 s, 7 coordinates ≤ 2 min, peak memory ≤ 2 GB — met by the solve
with its per-point Krawczyk proofs and the reduced proof of completeness (as_built_reduced: branch and
prune over the joint angles per assignment of the principal axes): 1…4 arrays proven complete in
1.3/1.6/3.3/7.8 s (loaded machine).  Not proven within the default budget: 2 arrays + boom (the
column ``complete`` says no); the branch and prune over the whole domain (``--boxes N``) for 4
coordinates still leaves thousands of boxes — docs/physics.md says why.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
import yaml  # noqa: E402
from common import HERE, peak_mb  # noqa: E402  (also puts the checkout and tests/ on sys.path)
from oracles.as_built import AsBuilt, distinct, physical_key, search  # noqa: E402

# the bus's faces: outward normal (bus axes) and the distance of the face from the bus's CM (m)
BUS_BOX = (1.8, 2.0, 2.2)
FACES = (((0, 1, 0), 1.0), ((0, -1, 0), 1.0), ((1, 0, 0), 0.9), ((-1, 0, 0), 0.9))
RESTS = (30.0, 25.0, -20.0, 40.0)  # degrees, one per drive: no two wings alike


def _array_joint(k: int) -> dict:
    """Drive k: a hinge about the face's normal n (the wing's long axis); at angle 0 the panel's e1 is
    n, its normal e3 the bus's +z (C's columns: e1, e2 = e3 × e1, e3 in bus axes)."""
    normal, offset = FACES[k]
    e1, e3 = np.array(normal, float), np.array([0.0, 0.0, 1.0])
    C = np.column_stack([e1, np.cross(e3, e1), e3])
    return {"name": f"sada{k + 1}", "bodies": ["bus", f"array{k + 1}"],
            "points": [(e1 * offset).tolist(), [-3.0, 0.0, 0.0]], "type": "hinge", "axis": list(normal),
            "built": C.tolist(), "rest": RESTS[k], "stiffness": 2.0e-5, "damping": 1.0e-3}


def bus_with_arrays(count: int) -> dict:
    """The bus of configs/bus-two-arrays.yaml with ``count`` (1…4) wings and no boom."""
    bodies = [{"name": "bus", "mass": 1000.0, "shape": {"box": list(BUS_BOX)}}]
    bodies += [{"name": f"array{k + 1}", "mass": 40.0, "shape": {"box": [5.0, 2.0, 0.04]}}
               for k in range(count)]
    return {"name": f"bus-{count}-arrays", "bodies": bodies,
            "joints": [_array_joint(k) for k in range(count)], "orbit": {"radius": 7.0e6}}


def cases(names: list[str]) -> list[tuple[str, dict]]:
    out = []
    for name in names:
        if name == "boom":
            path = os.path.join(HERE, "..", "configs", "bus-two-arrays.yaml")
            with open(path) as f:
                out.append(("2 arrays + boom", yaml.safe_load(f)))
        else:
            out.append((f"{name} array{'s' if name != '1' else ''}", bus_with_arrays(int(name))))
    return out


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def library_solve(cfg: dict, workdir: str):
    """(result, wall, cpu) of the library's solve, or (message, None, None) when it cannot."""
    import nbody_eq

    path = os.path.join(workdir, f"{cfg['name']}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    try:
        system = nbody_eq.load_system(path)
    except nbody_eq.NbodyEqError as err:
        return f"library does not accept the as-built keys yet ({str(err).splitlines()[0][:80]})", None, None
    w, c = time.perf_counter(), time.process_time()
    result = nbody_eq.solve(system, progress=_progress)
    return result, time.perf_counter() - w, time.process_time() - c


def proofs(cfg: dict, workdir: str, boxes: int) -> list[str]:
    """[search s, proof s, proven, distinct, (B&P s, processed, excluded, left, certified)] of the library."""
    import nbody_eq
    from nbody_eq.equilibria.as_built import prove
    from nbody_eq.equilibria.as_built import search as lib_search
    from nbody_eq.equilibria.as_built_certificate import NotCertifiable, certify

    system = nbody_eq.load_system(os.path.join(workdir, f"{cfg['name']}.yaml")).canonical
    w = time.perf_counter()
    found = lib_search(system)
    t_search = time.perf_counter() - w
    w = time.perf_counter()
    records, distinct_, _ = prove(found)
    t_proof = time.perf_counter() - w
    out = [f"{t_search:.1f}", f"{t_proof:.1f}", str(sum(r["method"] == "krawczyk" for r in records)),
           str(distinct_)]
    if boxes:
        w = time.perf_counter()
        try:
            c = certify(system, frozen=found.spins, max_boxes=boxes)
            o = c.outcome
            out += [f"{time.perf_counter() - w:.0f}", str(o.processed), str(o.excluded), str(len(o.left_low)),
                    str(len(c.states))]
        except NotCertifiable:
            out += ["-"] * 5
    return out


def compare(mech: AsBuilt, found, result) -> dict:
    """The library's classes against the oracle's: how many of the library's representatives respect
    the joints and are critical points of the oracle's V ('verified'), how many classes only the
    library lists ('lib only': the oracle's search missed them) and how many only the oracle found
    ('oracle only': the library missed them), classes by :func:`oracles.as_built.physical_key`."""
    reps = np.array([e.rotations for e in result.equilibria]).reshape(-1, mech.n, 3, 3)
    conf, gap = mech.from_attitudes(reps)
    residual = np.linalg.norm(mech.gradient(conf), axis=1) / mech.scale
    verified = int(((gap < 1e-9) & (residual < 1e-8)).sum())
    ours = physical_key(mech, found.conf)
    ours = ours[distinct(ours)]
    theirs = physical_key(mech, conf)

    def unmatched(a, b):
        if not len(a):
            return 0
        if not len(b):
            return len(a)
        return int((np.abs(a[:, None] - b[None]).max(axis=2).min(axis=1) > 1e-6).sum())
    return {"verified": verified, "lib_only": unmatched(theirs, ours), "oracle_only": unmatched(ours, theirs),
            "oracle_classes": len(ours)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", type=int, default=1000,
                    help="the oracle's starts per round (as many again on the principal axes)")
    ap.add_argument("--quiet", type=int, default=2,
                    help="the oracle stops after this many rounds in a row add nothing")
    ap.add_argument("--cases", default="1,2,3,4,boom", help="comma-separated: array counts 1…4 and/or 'boom'")
    ap.add_argument("--no-oracle", action="store_true", help="skip the oracle")
    ap.add_argument("--library", help="import nbody_eq from this checkout")
    ap.add_argument("--seed", type=int, default=0, help="seed of the oracle's starts")
    ap.add_argument("--boxes", type=int, default=0,
                    help="also run the branch and prune over the whole domain with this box budget")
    args = ap.parse_args(argv)
    if args.library:
        sys.path.insert(0, os.path.abspath(args.library))
    import nbody_eq

    hdr = (f"{'system':<16} {'coords':>6} {'wall [s]':>9} {'cpu [s]':>8} {'paths':>6} {'finite':>6} "
           f"{'tuples':>6} {'classes':>7} {'complete':>8} {'RSS MB':>7} | {'search':>6} {'proofs':>6} "
           f"{'proven':>6} {'distinct':>8}{' | B&P s  boxes  excl  left  cert' if args.boxes else ''} | "
           f"{'oracle':>6} {'classes':>7} "
           f"{'[s]':>6} {'starts':>6} | {'verified':>8} {'lib only':>8} {'oracle only':>11}")
    rows = [f"nbody_eq from {os.path.dirname(os.path.abspath(nbody_eq.__file__))}", hdr, "-" * len(hdr)]
    print("\n".join(rows), flush=True)
    notes, ratios = [], []
    with tempfile.TemporaryDirectory(prefix="nbody-eq-as-built-") as workdir:
        for label, cfg in cases(args.cases.split(",")):
            mech = AsBuilt(cfg)
            result, wall, cpu = library_solve(cfg, workdir)
            if wall is None:
                lib = ["-"] * 7
                notes.append(f"{label}: {result}")
            else:
                cert = [s.certificate for s in result.summary if s.certificate]
                paths = sum(c["paths_tracked"] for c in cert) if cert else "-"
                finite = sum(c["finite_regular"] for c in cert) if cert else "-"
                tuples = sum(s.solutions for s in result.summary)
                lib = [f"{wall:.2f}", f"{cpu:.2f}", paths, finite, tuples, len(result.equilibria),
                       str(result.complete)]
            rss = f"{peak_mb():.0f}"
            none = ["-"] * (4 + 5 * bool(args.boxes))
            proof = proofs(cfg, workdir, args.boxes) if wall is not None else none
            bnp = (" | " + " ".join(f"{v:>5}" for v in proof[4:])) if args.boxes else ""
            orc = ["-"] * 4
            cmp = {"verified": "-", "lib_only": "-", "oracle_only": "-"}
            if not args.no_oracle:
                w = time.perf_counter()
                found, starts, settled = search(mech, batch=args.batch, quiet=args.quiet, seed=args.seed,
                                                progress=_progress)
                t = time.perf_counter() - w
                if wall is not None:
                    cmp = compare(mech, found, result)
                    ratios.append(f"   {label}: library {wall:.2f} s, oracle {t:.1f} s ({t / wall:.1f}x)")
                classes = cmp.get("oracle_classes", len(distinct(physical_key(mech, found.conf))))
                orc = [len(found), classes, f"{t:.0f}", f"{starts}{'' if settled else '+'}"]
            line = (f"{label:<16} {mech.dof:>6} {lib[0]:>9} {lib[1]:>8} {lib[2]:>6} {lib[3]:>6} "
                    f"{lib[4]:>6} {lib[5]:>7} {lib[6]:>8} {rss:>7} | {proof[0]:>6} {proof[1]:>6} "
                    f"{proof[2]:>6} {proof[3]:>8}{bnp} | {orc[0]:>6} {orc[1]:>7} {orc[2]:>6} "
                    f"{orc[3]:>6} | {cmp['verified']:>8} {cmp['lib_only']:>8} {cmp['oracle_only']:>11}")
            rows.append(line)
            print(line, flush=True)
    rows += ratios + notes
    print("\n" + "\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
