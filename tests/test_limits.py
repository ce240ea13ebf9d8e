"""Issue 11, item 3: every limit is checked from counts before anything is built; a run that would
exceed ``max_equilibria`` (or the memory it can have) says so in a diagnostic, complete = false
(exit 1), within seconds — instead of building 2^64 branches or being killed."""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from nbody_eq.config import load_config, parse_config
from nbody_eq.equilibria import budget as budget_module
from nbody_eq.equilibria.budget import MAX_EQUILIBRIA, Budget, bytes_per_tuple
from nbody_eq.equilibria.collinear import collinear_equilibria
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.equilibria.planar import LimitExceeded, branches, planar_equilibria, sign_patterns
from nbody_eq.model import System

ROOT = Path(__file__).parent.parent
CONFIGS = ROOT / "configs"


def box_chain(n: int, *, normal: bool = False, offset: float = 0.0) -> System:
    """n boxes in a chain, joined at the centres of their end faces (the special class); with
    ``normal`` every body's e3 is its plane normal."""
    bodies, joints = [], []
    for i in range(n):
        a = 4 + 0.37 * i
        body = {"name": f"b{i}", "mass": 10.0 + i, "shape": {"box": [a, 2 + 0.11 * i, 1 + 0.05 * i]}}
        if normal:
            body["normal"] = [0, 0, 1]
        bodies.append(body)
    for i in range(n - 1):
        joints.append({"name": f"j{i}", "bodies": [f"b{i}", f"b{i + 1}"],
                       "points": [[(4 + 0.37 * i) / 2, offset, 0], [-(4 + 0.37 * (i + 1)) / 2, 0, 0]]})
    return System.from_config(parse_config({"name": f"chain-{n}", "bodies": bodies, "joints": joints}))


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def test_64_bodies_without_normal_refused_from_counts():
    """2^64 branches per plane, 2^63 fold patterns: counted, not built (was 3.3 GB in 120 s)."""
    result, seconds = timed(solve_system, box_chain(64), stability=False)
    assert seconds < 10
    assert not result.complete and not result.equilibria
    text = " ".join(result.diagnostics)
    assert "18446744073709551616 branches exceed the limit of 4096" in text
    assert "9223372036854775808 fold patterns" in text
    with pytest.raises(LimitExceeded):
        branches(box_chain(64), "planar-x1x2")


def test_64_bodies_with_normal_refused_from_counts():
    """With `normal`: collinear sign_patterns(63) took 6.5 GB in 90 s."""
    result, seconds = timed(solve_system, box_chain(64, normal=True), stability=False)
    assert seconds < 10 and not result.complete
    text = " ".join(result.diagnostics)
    assert "exceed the limit of 11 for the special class" in text
    assert "fold patterns" in text
    assert "general branch(es) not enumerated" in text


def test_sign_patterns_refuse_astronomic_counts():
    assert sign_patterns(3).tolist()[0] == [1.0, 1.0, 1.0] and len(sign_patterns(10)) == 1024
    with pytest.raises(LimitExceeded):
        sign_patterns(63)


@pytest.mark.slow
def test_collinear_is_capped_by_the_budget():
    """14 bodies: 98304 collinear classes (was 223 s, 3.7 GB, a 417 MB JSON); the count is taken pattern
    by pattern and the family refused once it passes the budget."""
    system = box_chain(14, normal=True)
    result, seconds = timed(collinear_equilibria, system, Budget(8_000, "test"))
    assert seconds < 10
    assert not result.complete and len(result.rotations) == 0
    assert "at least" in result.diagnostics[-1] and "limit of 8000" in result.diagnostics[-1]


def test_collinear_within_the_budget_is_complete():
    system = box_chain(4, normal=True)
    result = collinear_equilibria(system, Budget(10_000, "test"))
    assert result.complete and len(result.rotations) == 96  # 2^3 folds x 12 lines and planes, one class each
    refused = collinear_equilibria(system, Budget(95, "test"))
    assert not refused.complete and len(refused.rotations) == 0


@pytest.mark.slow
def test_special_chain_of_11_is_refused_before_it_is_expanded():
    """The 11-body special chain: 1 264 008 tuples per plane, counted from the solved sines before any
    cosine sign is expanded (was > 590 s and 11.9 GB with verdicts and JSON)."""
    system = box_chain(11, normal=True)
    result, seconds = timed(planar_equilibria, system, "planar-x1x2", budget=Budget(MAX_EQUILIBRIA, "default"))
    assert seconds < 10
    assert not result.complete and len(result.rotations) == 0
    assert "1264008 attitude tuples (counted before building)" in result.diagnostics[0]


def test_special_class_work_is_limited_from_the_branch_count():
    """No `normal`: 2048 special branches of 11 bodies = 4 194 304 linear systems, refused at once."""
    result, seconds = timed(planar_equilibria, box_chain(11), "planar-x1x3")
    assert seconds < 5 and not result.complete
    assert "2048 special-class branch(es) need 4194304 linear systems" in result.diagnostics[0]


def test_max_equilibria_parameter_of_solve_system():
    system = System.from_config(load_config(CONFIGS / "paper-3.3-all-branches.yaml"))
    full = solve_system(system, stability=False, spatial=False)
    # 144: SPEC §3, "verified, §3.3 example" (all families together)
    assert full.complete_searched and not full.complete and len(full.equilibria) == 144
    small = solve_system(system, stability=False, max_equilibria=100, spatial=False)
    assert not small.complete_searched
    assert any("limit of 100" in d for d in small.diagnostics)
    assert len(small.equilibria) < 144
    with pytest.raises(ValueError):
        solve_system(system, stability=False, max_equilibria=-1)


def test_budget_is_lowered_to_the_memory(monkeypatch):
    monkeypatch.setattr(budget_module, "memory_limit", lambda: 64 << 20)
    b = Budget.for_system(20, max_equilibria=1_000_000)
    assert b.limit == (64 << 20) // bytes_per_tuple(20) and "memory" in b.reason
    assert Budget.for_system(2, max_equilibria=10).limit == 10


def test_budget_accounting():
    b = Budget(10, "test")
    assert b.admit(6) and not b.admit(5) and b.remaining == 4
    b.release(6)
    assert b.remaining == 10
    assert "exceed the 10 left of the limit of 10 (test)" in b.refusal("x", 11)


def test_memory_limit_respects_rlimit():
    code = ("import resource\nresource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))\n"
            "from nbody_eq.equilibria.budget import memory_limit\nprint(memory_limit())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert int(out.stdout) == int(0.5 * (3 << 30))


@pytest.mark.slow
def test_limit_cases_in_a_subprocess_with_little_memory(tmp_path):
    """The 64-body reproducers through the CLI, each under RLIMIT_AS = 1.5 GB (the interpreter, numpy
    and its BLAS reserve ~0.5 GB of address space; the resident peak is < 100 MB), within 20 s, exit 1
    with diagnostics."""
    import yaml

    cases = {"chain64": box_chain, "chainN64": lambda n: box_chain(n, normal=True)}
    for name, make in cases.items():
        system = make(64)
        cfg = {"name": name,
               "bodies": [{"name": b.name, "mass": float(b.mass), "inertia": np.diag(b.inertia).tolist(),
                           **({"normal": b.normal.tolist()} if b.normal is not None else {})}
                          for b in system.bodies],
               "joints": [{"name": j.name, "bodies": [system.bodies[k].name for k in j.bodies],
                           "points": [p.tolist() for p in j.points]} for j in system.joints]}
        path = tmp_path / f"limits-{name}.yaml"
        path.write_text(yaml.safe_dump(cfg))
        code = ("import resource, sys\nresource.setrlimit(resource.RLIMIT_AS, (1536 << 20, 1536 << 20))\n"
                "from nbody_eq.cli import main\nsys.argv = ['nbody-eq', 'solve', sys.argv[1], '--format', "
                "'json', '-o', sys.argv[2]]\nmain()")
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-c", code, str(path), str(tmp_path / f"{name}.json")], capture_output=True, text=True,
                              timeout=120, cwd=ROOT)
        assert proc.returncode == 1, proc.stderr[-2000:]
        assert time.perf_counter() - t0 < 20
        assert "not enumerated" in proc.stderr and "Traceback" not in proc.stderr
