"""Batch runs over many configuration files: file collection, per-file outcomes that never raise,
gates (``--require``), and the exit-code contract (the highest code of any file wins)."""

from __future__ import annotations

import operator
import re
from dataclasses import dataclass, field
from pathlib import Path

from nbody_eq.errors import EXIT_GATE, EXIT_INCOMPLETE, EXIT_INVALID, EXIT_OK, NbodyEqError

BATCH_SCHEMA = "nbody-eq/batch/1"
FAMILY_NAMES = ("single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear", "any")
_OPS = {">=": operator.ge, "<=": operator.le, "==": operator.eq, ">": operator.gt, "<": operator.lt}
_COUNT = re.compile(r"count:(?P<family>[a-z0-9-]+)(?P<op>>=|<=|==|>|<)(?P<n>\d+)")


@dataclass(frozen=True)
class Gate:
    """A regression check on one file's result: ``stable`` or ``count:FAMILY>=N`` (also <=, ==, >, <)."""

    text: str

    @classmethod
    def parse(cls, text: str) -> Gate:
        text = text.strip()
        if text == "stable" or text == "complete":
            return cls(text)
        m = _COUNT.fullmatch(text.replace(" ", ""))
        if not m or m["family"] not in FAMILY_NAMES:
            raise ValueError(f"unknown gate {text!r}; expected 'stable', 'complete' or "
                             f"'count:FAMILY>=N' with FAMILY one of {', '.join(FAMILY_NAMES)}")
        return cls(text.replace(" ", ""))

    def check(self, doc: dict) -> str | None:
        """None when the gate passes, else why it failed."""
        eqs = doc["equilibria"]
        if self.text == "stable":
            if not any((e.get("stability") or {}).get("verdict") == "stable" for e in eqs):
                return "no stable equilibrium"
            return None
        if self.text == "complete":
            return None if doc["complete"] else "enumeration not complete"
        m = _COUNT.fullmatch(self.text)
        family, op, n = m["family"], m["op"], int(m["n"])
        count = len(eqs) if family == "any" else sum(family in e["families"] for e in eqs)
        return None if _OPS[op](count, n) else f"count of {family} is {count}, required {op}{n}"


@dataclass
class FileOutcome:
    """What happened to one file; plain data (crosses process boundaries)."""

    file: str
    exit_code: int
    error: str | None = None
    document: dict | None = None  # the nbody-eq/solve/1 document
    gate_failures: list[str] = field(default_factory=list)

    @property
    def status(self) -> str:
        return {EXIT_OK: "ok", EXIT_INCOMPLETE: "incomplete", EXIT_INVALID: "invalid",
                EXIT_GATE: "gate-failed"}[self.exit_code]


def collect_files(paths: tuple[str, ...]) -> tuple[list[str], list[FileOutcome]]:
    """Expand directories (``*.yaml``, ``*.yml`` inside, sorted); missing paths become invalid outcomes."""
    files, missing = [], []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.suffix in (".yaml", ".yml") and q.is_file())
            if not found:
                missing.append(FileOutcome(raw, EXIT_INVALID,
                                           f"{raw}: directory holds no *.yaml or *.yml file"))
            files += [str(q) for q in found]
        elif p.exists():
            files.append(raw)
        else:
            missing.append(FileOutcome(raw, EXIT_INVALID, f"{raw}: no such file or directory"))
    return files, missing


def solve_file(path: str, seed: int = 0, families: tuple[str, ...] = (),
               gates: tuple[Gate, ...] = ()) -> FileOutcome:
    """Solve one file; every failure becomes an outcome, nothing raises."""
    from nbody_eq.config import load_config
    from nbody_eq.equilibria.enumerate import solve_system
    from nbody_eq.model import System
    from nbody_eq.render import documents as report

    try:
        system = System.from_config(load_config(path))
        result = solve_system(system, seed=seed, families=families or None)
    except NbodyEqError as exc:
        return FileOutcome(path, exc.exit_code, str(exc))
    except Exception as exc:  # noqa: BLE001 - a failure in one file must not lose the batch
        return FileOutcome(path, EXIT_INCOMPLETE,
                           f"{path}: numerical failure while solving ({exc.__class__.__name__}: {exc})")
    doc = report.solve_dict(result)
    code = EXIT_OK if result.complete else EXIT_INCOMPLETE
    failures = [f"{g.text}: {why}" for g in gates if (why := g.check(doc))]
    if failures:
        code = max(code, EXIT_GATE)
    return FileOutcome(path, code, None, doc, failures)


def overall_exit_code(outcomes: list[FileOutcome]) -> int:
    return max((o.exit_code for o in outcomes), default=EXIT_OK)
