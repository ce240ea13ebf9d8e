"""The package's layout (issue 24): no module outside ``cli/`` imports ``cli`` (the command line is the
top floor: the library never reaches up into it), and every numerical threshold is a named constant in a
tolerances module, not a bare literal."""

import ast
from functools import cache, lru_cache
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parent.parent / "nbody_eq"
ENTRY_POINTS = {"__main__.py"}  # ``python -m nbody_eq`` runs the command line: it is above cli/


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _relative(path: Path) -> str:
    return str(path.relative_to(PACKAGE))


@cache
def _parse(text: str) -> ast.Module:
    """The syntax tree of a module's text, parsed once for every walk of this file."""
    return ast.parse(text)


def _imported(tree: ast.AST, rel: str) -> list[tuple[int, str]]:
    """Every module an import statement anywhere in ``tree`` names (function-level imports too),
    relative imports resolved against the package of the module at ``rel`` (relative to nbody_eq/)."""
    package = ["nbody_eq", *Path(rel).parent.parts]
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            names += [(node.lineno, module)] + [(node.lineno, f"{module}.{a.name}") for a in node.names]
    return names


def upward_imports(sources: dict[str, str]) -> list[str]:
    """``file:line: module`` for every import of ``nbody_eq.cli`` from a module outside ``cli/``;
    ``sources`` maps a module's path relative to nbody_eq/ to its text."""
    hits = []
    for rel, text in sources.items():
        if rel.startswith("cli/") or rel in ENTRY_POINTS:
            continue
        for line, name in _imported(_parse(text), rel):
            if name == "nbody_eq.cli" or name.startswith("nbody_eq.cli."):
                hits.append(f"{rel}:{line}: {name}")
    return sorted(set(hits))


@lru_cache(maxsize=1)
def _package_sources() -> dict[str, str]:
    return {_relative(p): p.read_text() for p in _modules()}


@pytest.mark.slow
def test_no_module_outside_cli_imports_cli():
    assert upward_imports(_package_sources()) == []


def test_the_import_walk_sees_function_level_and_relative_imports():
    """The walk is not vacuous: a lazy absolute import inside a function, a relative one and a plain
    ``import nbody_eq.cli`` are each found in a module outside cli/, and none of them inside cli/."""
    source = ("import numpy\n"
              "def f():\n    from nbody_eq.cli.options import emit\n"
              "from ..cli import batch\n"
              "import nbody_eq.cli.solve\n"
              "from ..render import emit\n")
    assert upward_imports({"sweep/probe.py": source}) == [
        "sweep/probe.py:3: nbody_eq.cli.options", "sweep/probe.py:3: nbody_eq.cli.options.emit",
        "sweep/probe.py:4: nbody_eq.cli", "sweep/probe.py:4: nbody_eq.cli.batch",
        "sweep/probe.py:5: nbody_eq.cli.solve"]
    assert upward_imports({"cli/probe.py": source, "__main__.py": source}) == []


# ------------------------------------------------------------------------------------------ thresholds
TOLERANCE_MODULES = {  # each listed in nbody_eq/tolerances.py's docstring
    "tolerances.py", "homotopy/options.py", "stability/tolerances.py", "sweep/tolerances.py",
    "shell/constants.py",
}
ALLOWED = {  # (module, value): why this literal cannot be a threshold of the numerics
    ("config.py", 1e-30): "MIN_POSITIVE and MIN_MEAN_MOTION: input ranges of a config file (docs/config.md), "
                          "refused with an error, not a numerical decision",
}
THRESHOLD_BELOW = 1e-3


def bare_thresholds(sources: dict[str, str]) -> list[str]:
    """``file:line: value`` for every float literal 0 < |value| < 1e-3 outside the tolerances modules
    and the allow-lists (docstrings and other strings are not literals of this kind)."""
    hits = []
    for rel, text in sources.items():
        if rel in TOLERANCE_MODULES:
            continue
        for node in ast.walk(_parse(text)):
            if isinstance(node, ast.Constant) and type(node.value) is float \
                    and 0 < abs(node.value) < THRESHOLD_BELOW \
                    and (rel, node.value) not in ALLOWED:
                hits.append(f"{rel}:{node.lineno}: {node.value!r}")
    return sorted(hits)


def test_no_bare_threshold_outside_the_tolerances_modules():
    assert bare_thresholds(_package_sources()) == []


def test_the_threshold_walk_finds_literals_and_only_literals():
    source = ('"""A docstring quoting 1e-9 is no literal."""\n'
              "TOL = 1e-9\n"
              "def f(x):\n    return x < -1e-12 or x > 0.5 or x == 1e-3 or x > 2e-4\n")
    assert bare_thresholds({"sweep/probe.py": source}) == [
        "sweep/probe.py:2: 1e-09", "sweep/probe.py:4: 0.0002", "sweep/probe.py:4: 1e-12"]
    assert bare_thresholds({"stability/tolerances.py": source}) == []
    assert bare_thresholds({"config.py": "MIN_POSITIVE = 1e-30\nX = 1e-31\n"}) == ["config.py:2: 1e-31"]


def test_the_tolerances_modules_are_listed_where_the_house_says_they_are():
    from nbody_eq import tolerances

    for rel in TOLERANCE_MODULES - {"tolerances.py"}:
        module = "nbody_eq." + rel.removesuffix(".py").replace("/", ".")
        assert f":mod:`{module}`" in tolerances.__doc__, module
