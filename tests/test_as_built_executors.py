"""Issue 20, the mechanism as built spread over an executor: the search's rounds of Newton starts and
the proofs of its points go in chunks to worker processes (``solve --jobs N`` on one file) or to a Dask
cluster (``--dask-scheduler``), and the answer is the same to the last bit — ids, attitudes, verdicts,
certificates — as in this process."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from nbody_eq.config import parse_config
from nbody_eq.equilibria.as_built import WORK_CHUNK, search
from nbody_eq.model import System
from nbody_eq.render import documents
from nbody_eq.sweep.executors import Executor
from tests.test_as_built_equilibria import random_as_built


def _system() -> tuple[dict, System]:
    cfg = random_as_built(np.random.default_rng(0), 1, False, False)
    return cfg, System.from_config(parse_config(cfg))


class Counting(Executor):
    """The in-process executor, counting the tasks it ran."""

    def __init__(self):
        self.tasks = 0

    def submit(self, fn, *args):
        self.tasks += 1
        return super().submit(fn, *args)


@pytest.mark.slow
def test_the_search_goes_through_the_executor_in_chunks_with_the_same_answer() -> None:
    _, system = _system()
    plain = search(system.canonical)
    counting = Counting()
    spread = search(system.canonical, executor=counting)
    # every round of starts (more than one chunk each) and the final polish went through it
    assert counting.tasks > plain.starts // WORK_CHUNK >= 1
    assert np.array_equal(plain.states.root, spread.states.root)
    assert np.array_equal(plain.states.angles, spread.states.angles)


def _cli(*args: str):
    from click.testing import CliRunner

    from nbody_eq.cli import main

    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def as_built_file(tmp_path_factory) -> tuple[Path, bytes]:
    cfg, _ = _system()
    path = tmp_path_factory.mktemp("asexec") / "mech.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = tmp_path_factory.getbasetemp() / "serial.json"
    assert _cli("solve", path, "--format", "json", "-o", out, "-q").exit_code == 0  # searched and proven
    return path, out.read_bytes()


@pytest.mark.slow
def test_solve_jobs_on_one_as_built_file_gives_the_same_bytes(as_built_file, tmp_path: Path) -> None:
    """--jobs on one file: its search and proofs in worker processes (the ProcessExecutor)."""
    path, serial = as_built_file
    out = tmp_path / "jobs.json"
    assert _cli("solve", path, "--format", "json", "-o", out, "-q", "--jobs", "2").exit_code == 0
    assert out.read_bytes() == serial


@pytest.mark.slow
def test_solve_on_a_dask_cluster_gives_the_same_bytes(as_built_file, tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    path, serial = as_built_file
    out = tmp_path / "dask.json"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        r = _cli("solve", path, "--format", "json", "-o", out, "-q", "--dask-scheduler", cluster.scheduler_address)
    assert r.exit_code == 0, r.output
    assert out.read_bytes() == serial
    assert documents.loads(serial)["equilibria"]


@pytest.mark.parametrize(("args", "message"), [
    (("--dask-scheduler", " "), "--dask-scheduler: expected the address of a Dask scheduler"),
    (("--dask-scheduler", "tcp://127.0.0.1:1", "--jobs", "2"), "give either --jobs or --dask-scheduler"),
])
def test_bad_executor_options_are_one_line_errors(as_built_file, args, message) -> None:
    path, _ = as_built_file
    r = _cli("solve", path, *args)
    assert r.exit_code == 2 and r.stderr.strip().startswith("nbody-eq: error: " + message)
    assert len(r.stderr.strip().splitlines()) == 1


def test_dask_scheduler_has_no_effect_with_from(as_built_file, tmp_path: Path) -> None:
    path, serial = as_built_file
    saved = tmp_path / "saved.json"
    saved.write_bytes(serial)
    r = _cli("solve", path, "--from", saved, "--dask-scheduler", "tcp://127.0.0.1:1")
    assert r.exit_code == 2 and "--dask-scheduler has no effect with --from" in r.stderr
