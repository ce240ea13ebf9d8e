"""The homotopy core's layout (issue 24): one options object passed down, its thresholds defined there
only, no private name crossing a module boundary, and the planar adapters next to the planar family."""

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np

from nbody_eq.homotopy import QuadricHomotopy, SolveOptions, cauchy_loops, track_paths

PACKAGE = Path(__file__).parent.parent / "nbody_eq"
HOMOTOPY = sorted((PACKAGE / "homotopy").glob("*.py"))


def _private_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    return [f"{path.name}:{node.lineno}: {node.module}.{a.name}" for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("nbody_eq")
            for a in node.names if a.name.startswith("_")]


def test_no_private_name_crosses_into_or_out_of_the_homotopy_core():
    ours = [*HOMOTOPY, PACKAGE / "equilibria" / "planar_system.py"]
    assert [hit for p in ours for hit in _private_imports(p)] == []
    users = [p for p in PACKAGE.rglob("*.py") if "nbody_eq.homotopy" in p.read_text()]
    into_homotopy = [hit for p in users for hit in _private_imports(p) if ".homotopy" in hit.split(": ")[1]]
    assert into_homotopy == []


def test_the_homotopy_thresholds_live_in_the_options_module_only():
    """No bare float literal below 1e-3 in homotopy/ outside options.py (docstrings are strings)."""
    hits = []
    for path in HOMOTOPY:
        if path.name == "options.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and type(node.value) is float and 0 < abs(node.value) < 1e-3:
                hits.append(f"{path.name}:{node.lineno}: {node.value!r}")
    assert hits == []


def test_importing_the_homotopy_layer_does_not_import_the_equilibria_layer():
    code = "import sys, nbody_eq.homotopy; print('nbody_eq.equilibria' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_planar_adapters_are_reexported_by_the_homotopy_package():
    import nbody_eq.equilibria.planar_system as adapters
    import nbody_eq.homotopy as homotopy

    for name in adapters.__all__:
        assert getattr(homotopy, name) is getattr(adapters, name)


def _univariate(form):
    A = np.zeros((1, 2, 2))
    for (a, b), v in form.items():
        A[0, a, b] = A[0, b, a] = v
    hom = QuadricHomotopy(A, np.exp(0.7j))
    S = hom.start_solutions(half=False)
    chart = np.array([1.0, 0.3 + 0.2j])
    return hom, S / (S @ chart)[:, None], np.tile(chart, (len(S), 1))


def test_the_tracker_takes_its_step_control_from_the_options():
    hom, X0, chart = _univariate({(1, 1): 1.0, (0, 0): -4.0})  # x1^2 = 4: two regular paths
    coarse = track_paths(hom, X0, chart.copy(), SolveOptions())
    fine = track_paths(hom, X0, chart.copy(), SolveOptions(h0=1e-2, h_max=1e-2))
    assert np.all(coarse.status == 0) and np.all(fine.status == 0)
    assert np.all(fine.steps >= 100) and np.all(coarse.steps < 50)  # 1 / h_max steps at least


def test_the_loops_take_their_limits_from_the_options():
    """A double root has cycle number 2: found with the default turns, unknown (0) with one turn."""
    hom, _, _ = _univariate({(1, 1): 1.0, (0, 1): -2.0, (0, 0): 4.0})  # (x1 - 2 x0)^2
    r = 3e-3  # both paths at t = 1 - r: (1 - t) γ (x² - 1) + t (x - 2)² = 0, solved in closed form
    t, g = 1.0 - r, hom.gamma
    x = np.roots([r * g + t, -4.0 * t, 4.0 * t - r * g])
    X, radius = np.stack([np.ones(2), x], axis=1).astype(complex), np.full(2, r)
    assert list(cauchy_loops(hom, X, radius, SolveOptions(newton_tol=1e-8)).cycle) == [2, 2]
    one_turn = SolveOptions(newton_tol=1e-8, loop_max_cycle=1)
    assert list(cauchy_loops(hom, X, radius, one_turn).cycle) == [0, 0]
