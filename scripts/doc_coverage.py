"""Numpydoc coverage of the package's public functions (issue 24, item 7).

A public function is a module-level ``def`` or a method of a public class whose name does not start with
``_`` (dunders, properties and click commands are not counted: a property is documented as an attribute,
a command by its ``--help``).  It is *documented* when its docstring has a ``Parameters`` section (when
it takes any besides self/cls) and a ``Returns`` or ``Yields`` section (when it is annotated to return
something other than None).  A method without a docstring that overrides a documented method of a base
class in the same module inherits its documentation (as Sphinx's ``autodoc_inherit_docstrings`` does);
``--no-inherit`` counts such overrides as undocumented.

    python scripts/doc_coverage.py            # the total and the ten least documented modules
    python scripts/doc_coverage.py --list     # also every undocumented function
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "nbody_eq"
# modules other engineers are editing in parallel (issue 24, item 4): not measured here
SKIPPED = {"homotopy/tracker.py", "homotopy/kernel.py", "homotopy/alpha.py", "homotopy/certificate.py",
           "krawczyk.py", "intervals.py", "model/as_built.py"}
SECTION = r"\n\s*{}\n\s*-{{3,}}"
NOT_COUNTED_DECORATORS = {"property", "cached_property", "setter", "command", "group", "option", "argument"}


def _decorators(node: ast.FunctionDef) -> set[str]:
    names = set()
    for d in node.decorator_list:
        d = d.func if isinstance(d, ast.Call) else d
        names.add(d.attr if isinstance(d, ast.Attribute) else getattr(d, "id", ""))
    return names


def _needs(node: ast.FunctionDef) -> tuple[bool, bool]:
    """(needs a Parameters section, needs a Returns section)."""
    args = [a.arg for a in (*node.args.posonlyargs, *node.args.args, *node.args.kwonlyargs)]
    args = [a for a in args if a not in ("self", "cls")] + \
        [a.arg for a in (node.args.vararg, node.args.kwarg) if a is not None]
    ret = node.returns
    returns = ret is not None and not (isinstance(ret, ast.Constant) and ret.value in (None, "None")) \
        and ast.unparse(ret) not in ("None", "NoReturn")
    return bool(args), returns


def documented(node: ast.FunctionDef) -> bool:
    """Whether ``node``'s docstring has the numpydoc sections it needs."""
    doc = ast.get_docstring(node, clean=False) or ""
    params, returns = _needs(node)
    if not doc:
        return False
    if params and not re.search(SECTION.format("Parameters"), doc):
        return False
    return not returns or bool(re.search(SECTION.format("(Returns|Yields)"), doc))


def public_functions(path: Path, inherit: bool = False) -> list[tuple[str, ast.FunctionDef]]:
    """(qualified name, node) of every public function and method counted in ``path``; with ``inherit``,
    an undocumented override is replaced by the documented method of a base class in the module."""
    tree = ast.parse(path.read_text())
    classes = {node.name: node for node in tree.body if isinstance(node, ast.ClassDef)}
    out = []

    def inherited(cls: ast.ClassDef, name: str) -> ast.FunctionDef | None:
        for base in cls.bases:
            parent = classes.get(getattr(base, "id", ""))
            if parent is None:
                continue
            for node in parent.body:
                if isinstance(node, ast.FunctionDef) and node.name == name and ast.get_docstring(node):
                    return node
            found = inherited(parent, name)
            if found is not None:
                return found
        return None

    def visit(body, prefix: str, cls: ast.ClassDef | None = None) -> None:
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if not node.name.startswith("_") and not _decorators(node) & NOT_COUNTED_DECORATORS:
                    base = inherited(cls, node.name) if inherit and cls and not ast.get_docstring(node) \
                        else None
                    out.append((prefix + node.name, base or node))
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_") and not prefix:
                visit(node.body, f"{node.name}.", node)

    visit(tree.body, "")
    return out


def coverage(package: Path = PACKAGE, inherit: bool = True) -> dict[str, tuple[int, list[str]]]:
    """Per module (relative path): (number of public functions, the undocumented ones)."""
    result = {}
    for path in sorted(package.rglob("*.py")):
        rel = str(path.relative_to(package))
        if rel in SKIPPED or rel.startswith("equilibria/as_built"):
            continue
        funcs = public_functions(path, inherit)
        if funcs:
            result[rel] = (len(funcs), [name for name, node in funcs if not documented(node)])
    return result


def _undocstringed(package: Path, inherit: bool = True) -> dict[str, list[str]]:
    """Per module: the counted public functions without any docstring (nor an inherited one)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        rel = str(path.relative_to(package))
        if rel in SKIPPED or rel.startswith("equilibria/as_built"):
            continue
        out[rel] = [name for name, node in public_functions(path, inherit) if not ast.get_docstring(node)]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--list", action="store_true", help="list every undocumented function")
    parser.add_argument("--no-inherit", action="store_true", help="count undocumented overrides as "
                        "undocumented")
    parser.add_argument("--package", type=Path, default=PACKAGE, help="the package directory measured "
                        "(e.g. an older checkout's, for a before/after figure)")
    args = parser.parse_args(argv)
    cov = coverage(args.package, inherit=not args.no_inherit)
    total = sum(n for n, _ in cov.values())
    missing = sum(len(m) for _, m in cov.values())
    with_doc = total - sum(len(u) for u in _undocstringed(args.package, not args.no_inherit).values())
    done = total - missing
    print(f"numpydoc coverage: {done}/{total} public functions = {100 * done / total:.1f} % "
          f"(with any docstring: {with_doc}/{total} = {100 * with_doc / total:.1f} %)")
    worst = sorted(cov.items(), key=lambda kv: (len(kv[1][1]) / kv[1][0], len(kv[1][1])), reverse=True)[:10]
    for rel, (n, m) in worst:
        print(f"  {rel}: {n - len(m)} of {n}")
    if args.list:
        for rel, (_, m) in cov.items():
            for name in m:
                print(f"{rel}: {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
