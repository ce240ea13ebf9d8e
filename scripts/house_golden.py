"""Regenerate tests/data/house_golden/: the `solve --format json` document of every example config in
configs/, the reference that tests/test_house_byte_identical.py compares against (issue 24: the
restructuring must not change any output).

Files with three or more bodies are solved with ``--no-spatial`` (the spatial search of three bodies takes
minutes); a config whose solve takes longer than ``SLOW_SECONDS`` is left out of the golden set (the test
would be too slow for the fast suite) and listed on stderr.

    python scripts/house_golden.py             # all configs (about a minute)
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
OUT = ROOT / "tests" / "data" / "house_golden"
SLOW_SECONDS = 5.0


def solve_args(config: Path) -> list[str]:
    """The command-line arguments of `nbody-eq solve` for one example config."""
    sys.path.insert(0, str(ROOT))
    from nbody_eq.config import load_config

    args = ["solve", str(config.relative_to(ROOT)), "--format", "json"]
    if len(load_config(config).bodies) >= 3:
        args.append("--no-spatial")
    return args


def run_solve(args: list[str]) -> tuple[int, str]:
    """Exit code and stdout of `python -m nbody_eq <args>` run from the repository root."""
    done = subprocess.run([sys.executable, "-m", "nbody_eq", *args], cwd=ROOT, capture_output=True,
                          text=True, check=False)
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(args)}: exit {done.returncode}: {done.stderr.strip()}")
    return done.returncode, done.stdout


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for old in OUT.glob("*.json"):
        old.unlink()
    for config in sorted(CONFIGS.glob("*.yaml")):
        if "built:" in config.read_text():  # the mechanism as built: tests/test_as_built_*.py
            print(f"skipped {config.name}: as built", file=sys.stderr)
            continue
        args = solve_args(config)
        start = time.perf_counter()
        code, stdout = run_solve(args)
        seconds = time.perf_counter() - start
        if seconds > SLOW_SECONDS:
            print(f"skipped {config.name}: {seconds:.1f} s", file=sys.stderr)
            continue
        record = {"args": args, "exit_code": code, "document": json.loads(stdout)}
        (OUT / f"{config.stem}.json").write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
        print(f"{config.name}: exit {code}, {seconds:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
