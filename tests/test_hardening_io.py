"""Issue 21, items 1, 6, 7 and 10: outputs never damage what they do not own, an interrupt ends the
workers and keeps the old output, inputs are what they say (stdin in a parallel batch, a path is a
path, batch order), and no Python warning reaches the user untranslated.

Every output goes to ``tmp_path``; the only device used is a FIFO made here and read by a thread."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
SMALL = CONFIGS / "single-box.yaml"  # solves in a fraction of a second


def run(*args, **kwargs):
    return CliRunner().invoke(main, [str(a) for a in args], **kwargs)


def cli(*args, timeout: float = 60, **kwargs) -> subprocess.CompletedProcess:
    """The real program in a child process (``python -m nbody_eq``), its output captured."""
    kwargs.setdefault("stdout", subprocess.PIPE)
    return subprocess.run([sys.executable, "-m", "nbody_eq", *map(str, args)], stderr=subprocess.PIPE,
                          text=True, timeout=timeout, **kwargs)


def one_error_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("nbody-eq: error: "), stderr
    return lines[0]


# ------------------------------------------------------------------------------------------ item 1
def test_item1_an_existing_file_keeps_its_mode(tmp_path):
    out = tmp_path / "out.txt"
    out.write_text("old")
    out.chmod(0o640)
    result = run("validate", SMALL, "-o", out)
    assert result.exit_code == 0, result.stderr
    assert out.read_text().startswith("ok ") and stat.S_IMODE(out.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]  # no temporary file left behind


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_item1_a_new_file_honours_the_umask(tmp_path, umask):
    out = tmp_path / "new.json"
    old = os.umask(umask)
    try:
        result = run("validate", SMALL, "--format", "json", "-o", out)
    finally:
        os.umask(old)
    assert result.exit_code == 0, result.stderr
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask
    assert json.loads(out.read_text())["files"][0]["status"] == "ok"


def test_item1_a_symlink_is_followed_and_its_target_written(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "results.txt"
    target.write_text("old")
    target.chmod(0o604)
    link = tmp_path / "link.txt"
    link.symlink_to(Path("real") / "results.txt")  # relative, as links usually are
    result = run("validate", SMALL, "-o", link)
    assert result.exit_code == 0, result.stderr
    assert link.is_symlink() and os.readlink(link) == str(Path("real") / "results.txt")
    assert target.read_text().startswith("ok ") and stat.S_IMODE(target.stat().st_mode) == 0o604


def test_item1_a_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.txt"
    link.symlink_to(tmp_path / "made.txt")
    assert run("validate", SMALL, "-o", link).exit_code == 0
    assert link.is_symlink() and (tmp_path / "made.txt").read_text().startswith("ok ")


def _read_fifo_in_thread(fifo: Path) -> tuple[threading.Thread, list[bytes]]:
    got: list[bytes] = []

    def read() -> None:
        with open(fifo, "rb") as fh:  # blocks until the command opens the FIFO for writing
            got.append(fh.read())

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return reader, got


@pytest.mark.parametrize("command", [["validate", SMALL, "--format", "json"],
                                     ["shell", "--surface", "paraboloid", "--focal-length", "0.25", "--r", "0.1",
                                      "--format", "json"]])
@pytest.mark.parametrize("via_link", [False, True], ids=["fifo", "link-to-fifo"])
def test_item1_a_fifo_is_written_in_place_never_replaced(tmp_path, command, via_link):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    if via_link:
        (tmp_path / "link").symlink_to("pipe")
    reader, got = _read_fifo_in_thread(fifo)
    result = run(*command, "-o", tmp_path / "link" if via_link else fifo)
    reader.join(10)
    assert result.exit_code == 0, result.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO was replaced by a file"
    assert got and json.loads(got[0].decode())  # the reader received the whole document
    assert sorted(p.name for p in tmp_path.iterdir()) == (["link", "pipe"] if via_link else ["pipe"])
    assert not via_link or (tmp_path / "link").is_symlink()


def test_item1_a_socket_is_written_in_place(tmp_path):
    import socket

    path = tmp_path / "sock"
    got: list[bytes] = []
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as server:
        server.bind(str(path))
        server.listen(1)

        def serve() -> None:
            conn, _ = server.accept()
            with conn:
                got.append(b"".join(iter(lambda: conn.recv(1 << 16), b"")))

        listener = threading.Thread(target=serve, daemon=True)
        listener.start()
        result = run("validate", SMALL, "--format", "json", "-o", path)
        listener.join(10)
    assert result.exit_code == 0, result.stderr
    assert stat.S_ISSOCK(os.lstat(path).st_mode) and json.loads(got[0])["files"][0]["status"] == "ok"


def test_item1_a_read_only_file_is_not_replaced(tmp_path, monkeypatch):
    out = tmp_path / "frozen.txt"
    out.write_text("kept")
    real_access = os.access  # as for the directory below: root may write anything, so ask os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == out and mode & os.W_OK
                        else real_access(p, mode, **kw))
    result = run("validate", SMALL, "-o", out)
    assert result.exit_code == 2 and "is not writable" in one_error_line(result.stderr)
    assert out.read_text() == "kept"


def test_item1_a_directory_is_refused(tmp_path):
    (tmp_path / "old").write_text("kept")
    result = run("validate", SMALL, "-o", tmp_path)
    assert result.exit_code == 2
    assert "is a directory" in one_error_line(result.stderr) and f"-o {tmp_path}" in result.stderr
    assert (tmp_path / "old").read_text() == "kept" and tmp_path.is_dir()


# Every command with an output path, given a file it would fail on later: the directory is named first.
OUTPUT_COMMANDS = {
    "validate": ["validate", "{bad}", "-o", "{out}"],
    "describe": ["describe", "{bad}", "-o", "{out}"],
    "solve": ["solve", "{bad}", "-o", "{out}"],
    "stability": ["stability", "{bad}", "-o", "{out}"],
    "plot": ["plot", "{bad}", "-e", "E0001", "-o", "{out}.png"],
    "sweep": ["sweep", "{bad}", "--vary", "bodies.bus.mass=1:2:2", "-o", "{out}"],
    "sweep --plot": ["sweep", "{bad}", "--vary", "bodies.bus.mass=1:2:2", "--plot", "{out}.png"],
    "shell": ["shell", "--surface", "sphere", "--shell-radius", "1", "--r", "5", "-o", "{out}"],
    "shell --plot": ["shell", "--surface", "sphere", "--shell-radius", "1", "--r", "5", "--plot", "{out}.png"],
}


@pytest.mark.parametrize("name", OUTPUT_COMMANDS)
def test_item1_a_missing_output_directory_is_reported_before_any_work(tmp_path, name):
    bad = tmp_path / "broken.yaml"
    bad.write_text("bodies: [{name: bus, mass: -1, inertia: [1, 1, 1]}]\n")
    out = tmp_path / "no-such-dir" / "out"
    args = [a.format(bad=bad, out=out) for a in OUTPUT_COMMANDS[name]]
    result = run(*args)
    assert result.exit_code == 2
    line = one_error_line(result.stderr)
    assert f"directory {tmp_path / 'no-such-dir'} does not exist" in line, line  # not the config's error
    assert not (tmp_path / "no-such-dir").exists()


def test_item1_a_read_only_output_directory_is_reported_before_any_work(tmp_path, monkeypatch):
    # We may run as root, for whom every directory is writable: the check asks os.access, so ask it
    # to say no for this one directory, as it would for an ordinary user on a 0555 directory.
    real_access = os.access
    locked = tmp_path / "locked"
    locked.mkdir()
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == locked and mode & os.W_OK
                        else real_access(p, mode, **kw))
    result = run("validate", SMALL, "-o", locked / "out.txt")
    assert result.exit_code == 2
    assert f"directory {locked} is not writable" in one_error_line(result.stderr)
    assert list(locked.iterdir()) == []


def test_item1_the_long_solve_is_not_started_when_the_directory_is_missing(tmp_path):
    # a three-body spatial solve takes minutes; the missing directory must be reported at once
    start = time.monotonic()
    proc = cli("solve", CONFIGS / "chain-3.yaml", "--spatial", "-o", tmp_path / "nope" / "eq.json", timeout=30)
    assert proc.returncode == 2 and time.monotonic() - start < 10
    assert "does not exist" in one_error_line(proc.stderr)


def _close_stdout() -> None:
    os.close(1)


@pytest.mark.parametrize("args", [["validate", SMALL], ["describe", SMALL], ["solve", SMALL],
                                  ["shell", "--surface", "paraboloid", "--focal-length", "0.25", "--r", "0.1"],
                                  ["sweep", SMALL, "--vary", "bodies.bus.mass=1:2:2", "--format", "jsonl"]],
                         ids=lambda a: a[0])
def test_item1_a_closed_stdout_is_an_error(args):
    proc = cli(*args, stdout=None, preexec_fn=_close_stdout)  # like `nbody-eq validate x.yaml >&-`
    assert proc.returncode == 2
    assert "standard output is closed" in one_error_line(proc.stderr)


# ------------------------------------------------------------------------------------------ item 6
def _children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    kids = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.add(int(entry.name))
    return kids


def _interactive_sigint() -> None:
    """The child starts with SIGINT at its default, as a command typed at a terminal does (a test
    runner's worker may ignore SIGINT, and an ignored signal stays ignored across exec)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("command,target", [
    ("solve", "process"), ("solve", "group"), ("sweep", "group")])
def test_item6_ctrl_c_during_parallel_work_exits_130_ends_the_workers_and_keeps_the_old_output(
        tmp_path, command, target):
    # two three-body spatial solves take minutes each: far longer than this test waits
    for name in ("chain-3", "cylinder-chain"):
        (tmp_path / f"{name}.yaml").write_text((CONFIGS / f"{name}.yaml").read_text())
    out = tmp_path / "out.json"
    out.write_text("the old results\n")
    args = (["solve", "chain-3.yaml", "cylinder-chain.yaml"] if command == "solve" else
            ["sweep", "chain-3.yaml", "--vary", "bodies.b3.mass=1:20:4", "--no-track"])
    proc = subprocess.Popen([sys.executable, "-m", "nbody_eq", *args, "--spatial", "--jobs", "2",
                             "--format", "json", "-o", str(out)], cwd=tmp_path, stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, start_new_session=True,
                            preexec_fn=_interactive_sigint)
    try:
        deadline = time.monotonic() + 30
        workers: set[int] = set()
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
            workers = _children(proc.pid)
        assert len(workers) >= 2, "the workers never started"
        time.sleep(0.3)  # let them get into the solve
        sent = time.monotonic()
        if target == "group":  # Ctrl-C in a terminal: every process of the foreground group
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            pytest.fail(f"still running 30 s after SIGINT; stderr: {proc.stderr.read().decode()[-2000:]}")
        assert time.monotonic() - sent < 5
        assert code == 130
        assert "interrupted" in proc.stderr.read().decode()
        time.sleep(0.2)
        assert not [pid for pid in workers if _alive(pid)], "worker processes survived"
        assert out.read_text() == "the old results\n"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["chain-3.yaml", "cylinder-chain.yaml", "out.json"]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


# ------------------------------------------------------------------------------------------ item 7
def _counts(doc: dict) -> tuple:
    return doc["system"]["name"], doc["total"], [e["id"] for e in doc["equilibria"]]


@pytest.mark.slow
def test_item7_stdin_in_a_parallel_batch_is_read(tmp_path):
    other = CONFIGS / "paper-3.3.yaml"
    proc = cli("solve", "-", other, "--jobs", "2", "--no-spatial", "--format", "json", "-q",
               input=SMALL.read_text())
    assert proc.returncode == 1, proc.stderr  # --no-spatial: the 3-D family unsearched, so incomplete
    results = documents.loads(proc.stdout)["results"]
    assert [r["file"] for r in results] == ["-", str(other)]
    assert [r["status"] for r in results] == ["ok", "incomplete"]  # one body has no 3-D family to skip
    assert all(r["result"]["complete_searched"] for r in results)
    alone = documents.loads(run("solve", SMALL, "--no-spatial", "--format", "json").stdout)
    assert _counts(results[0]["result"]) == _counts(alone)


def test_item7_a_path_with_a_line_break_is_a_path_never_yaml_text(tmp_path):
    impostor = "{name: impostor, bodies: [{name: bus, mass: 1, shape: {box: [1, 2, 3]}}]}\n"
    crafted = tmp_path / impostor  # a file name that is valid YAML of another system
    crafted.write_text(SMALL.read_text())
    doc = documents.loads(run("solve", crafted, "--format", "json", "-q").stdout)
    assert doc["system"]["name"] == "single-box"  # the file's system, not the one spelled by its name
    missing = run("validate", tmp_path / "x\nname: impostor\nbodies: [{name: b, mass: 1, inertia: [1, 2, 3]}]")
    assert missing.exit_code == 2 and "no such file" in missing.stderr


def test_item7_the_library_takes_yaml_text_only_by_keyword(tmp_path):
    import nbody_eq as nq
    from nbody_eq.errors import ConfigError

    text = SMALL.read_text()
    assert nq.load_system(text=text).name == "single-box"
    with pytest.raises(ConfigError, match="cannot read file|no such file"):
        nq.load_system(text)  # a string is a path, whatever it contains


def test_item7_a_batch_lists_every_entry_in_order_invalid_ones_in_their_place(tmp_path):
    d = tmp_path / "designs"
    d.mkdir()
    for name in ("b.yaml", "_c.yaml", "a.yaml"):
        (d / name).write_text(SMALL.read_text())
    (d / "B.yaml").symlink_to(d / "gone.yaml")  # dangling: invalid, but in its place
    (d / "ab.yml").write_text("bodies: [")  # malformed YAML
    args = [d, tmp_path / "missing.yaml", SMALL]
    expected = [str(d / n) for n in ("B.yaml", "_c.yaml", "a.yaml", "ab.yml", "b.yaml")] + \
        [str(tmp_path / "missing.yaml"), str(SMALL)]  # code-point order: upper case, '_', lower case
    solved = documents.loads(run("solve", *args, "--no-spatial", "--format", "json", "-q").stdout)["results"]
    assert [r["file"] for r in solved] == expected
    assert [r["status"] for r in solved] == ["invalid", "ok", "ok", "invalid", "ok", "invalid", "ok"]
    checked = json.loads(run("validate", *args, "--format", "json").stdout)["files"]
    assert [r["file"] for r in checked] == expected
    lines = run("solve", *args, "--no-spatial", "--format", "jsonl", "-q").stdout.splitlines()
    streamed = [json.loads(x)["file"] for x in lines if json.loads(x).get("record") == "file"]
    assert streamed == expected


# ------------------------------------------------------------------------------------------ item 10
HOSTILE_SHELLS = {
    "derivative overflows": ["--surface", "profile", "--profile-poly", "0,1e308,1e308", "--r", "0.1"],
    "height overflows": ["--surface", "profile", "--profile-poly", "0,1e308", "--r", "1e300"],
    "inversion overflows": ["--surface", "profile", "--profile-poly", "0,0,1e300", "--speed", "3"],
    "invalid value": ["--surface", "hyperboloid", "--a", "1e300", "--b", "1e-300", "--omega", "1e-300",
                      "--mu", "0.9", "--rolling"],
    "division by zero": ["--surface", "sphere", "--shell-radius", "1e12", "--rpm", "1e-300"],
}


@pytest.mark.parametrize("name", HOSTILE_SHELLS)
def test_item10_numbers_beyond_the_float_range_give_one_clear_error_and_no_warning(tmp_path, name):
    # `-W error::RuntimeWarning`: a numerical warning anywhere would be an exception and change the exit
    # code (only RuntimeWarning: a DeprecationWarning of some newer dependency is not this test's business)
    proc = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "nbody_eq", "shell",
                           *HOSTILE_SHELLS[name],
                           "--format", "json", "-o", str(tmp_path / "out.json")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    line = one_error_line(proc.stderr)
    assert "Warning" not in proc.stderr and "Traceback" not in proc.stderr
    assert "profile profile" not in line and "ValueError" not in line
    assert not (tmp_path / "out.json").exists()


def test_item10_the_profile_is_named_once_in_its_message():
    line = one_error_line(run("shell", *HOSTILE_SHELLS["height overflows"]).stderr)
    assert "the profile's height h(r) is not finite at r = 1e+300 m" in line


def test_item10_an_unforeseen_warning_becomes_one_diagnostic_line(monkeypatch):
    import numpy as np

    from nbody_eq.render import tables

    real = tables.describe_table

    def overflowing(system):
        np.float64(1e308) * np.float64(10)  # noqa: B018 - the overflow warning is the point
        return real(system)

    monkeypatch.setattr(tables, "describe_table", overflowing)
    result = run("describe", SMALL)
    assert result.exit_code == 0
    assert result.stderr.splitlines() == [
        "nbody-eq: warning: numerical problem: overflow encountered in scalar multiply; values that depend "
        "on it may be inaccurate"]
