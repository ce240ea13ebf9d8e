"""Batches lose nothing: a worker killed by the OS costs only its own file, directory entries that are
not configs are reported, output files are replaced atomically, Ctrl-C exits 130."""

from __future__ import annotations

import json
import os
import shutil
import signal
from pathlib import Path

import pytest
from click.testing import CliRunner

import nbody_eq.cli.pipeline as pipeline
from nbody_eq.cli import main
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
SMALL = ["single-box.yaml", "single-lagrange.yaml", "paper-3.3.yaml", "single-debra-delp.yaml"]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture()
def designs(tmp_path):
    d = tmp_path / "designs"
    d.mkdir()
    for name in SMALL:
        shutil.copy(CONFIGS / name, d / name)
    return d


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_killed_worker_loses_only_its_own_file(designs, monkeypatch):
    real = pipeline.solve

    def deadly(system, **kwargs):
        if system.name == "single-lagrange":
            os.kill(os.getpid(), signal.SIGKILL)  # as the OOM killer would
        return real(system, **kwargs)

    monkeypatch.setattr(pipeline, "solve", deadly)
    result = run("solve", designs, "--format", "json", "--jobs", "2")
    doc = documents.loads(result.stdout)
    by_name = {Path(r["file"]).name: r for r in doc["results"]}
    assert set(by_name) == set(SMALL)
    victim = by_name.pop("single-lagrange.yaml")
    assert victim["status"] == "incomplete" and "worker process" in victim["error"] and victim["result"] is None
    assert all(r["status"] == "ok" and r["result"]["equilibria"] for r in by_name.values())
    assert result.exit_code == 1


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_directory_entries_that_are_not_configs_are_reported(designs):
    (designs / "dangling.yaml").symlink_to(designs / "nowhere.yaml")
    (designs / "loop.yaml").symlink_to(designs / "loop.yaml")
    os.mkfifo(designs / "pipe.yaml")
    (designs / "sub.yml").mkdir()
    result = run("solve", designs, "--format", "json", "--require", "complete")
    assert result.exit_code == 2
    doc = documents.loads(result.stdout)
    errors = {Path(r["file"]).name: r["error"] for r in doc["results"] if r["status"] == "invalid"}
    assert set(errors) == {"dangling.yaml", "loop.yaml", "pipe.yaml", "sub.yml"}
    assert "dangling" in errors["dangling.yaml"] and "FIFO" in errors["pipe.yaml"]
    assert "directory" in errors["sub.yml"]
    assert sum(r["status"] == "ok" for r in doc["results"]) == len(SMALL)
    for name in errors:
        assert name in result.stderr


def test_output_file_is_replaced_atomically(tmp_path):
    out = tmp_path / "eq.json"
    out.write_text("old result\n")
    bad = tmp_path / "bad.yaml"
    bad.write_text("bodies: [{name: a, mass: -1, inertia: [1, 1, 1]}]\n")
    assert run("solve", bad, "--format", "json", "-o", out).exit_code == 2
    assert out.read_text() == "old result\n"
    assert run("solve", CONFIGS / "single-box.yaml", "--format", "json", "-o", out).exit_code == 0
    assert documents.loads(out.read_text())["equilibria"]
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_interrupt_exits_130(monkeypatch):
    def interrupted(system, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "solve", interrupted)
    result = run("solve", CONFIGS / "single-box.yaml", CONFIGS / "paper-3.3.yaml")
    assert result.exit_code == 130 and "interrupted" in result.stderr


def test_jsonl_batch_streams_each_file_with_its_records(designs):
    result = run("solve", designs, "--format", "jsonl", "--jobs", "2")
    records = [json.loads(line) for line in result.stdout.splitlines()]
    files = [r["file"] for r in records if r["record"] == "file"]
    assert [Path(f).name for f in files] == sorted(SMALL)
    ends = [r for r in records if r["record"] == "end"]
    assert len(ends) == len(SMALL)
