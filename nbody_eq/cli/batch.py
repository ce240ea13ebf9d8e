"""Batch runs over many configuration files: which files a set of paths names (every directory entry
accounted for), per-file outcomes that never raise, parallel workers whose death loses only their own
file, and the exit-code contract (the highest code of any file wins).  The gates (``--require``) are
:mod:`nbody_eq.gates`."""

from __future__ import annotations

import stat
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nbody_eq.errors import EXIT_GATE, EXIT_INCOMPLETE, EXIT_INVALID, EXIT_OK, NbodyEqError, error_text

CONFIG_SUFFIXES = (".yaml", ".yml")
STDIN = "-"


@dataclass
class FileOutcome:
    """What happened to one file; plain data (crosses process boundaries)."""

    file: str
    exit_code: int
    error: str | None = None
    result: Any = None  # the SolveResult (or another command's result object)
    gate_failures: list[str] = field(default_factory=list)

    @property
    def status(self) -> str:
        return {EXIT_OK: "ok", EXIT_INCOMPLETE: "incomplete", EXIT_INVALID: "invalid",
                EXIT_GATE: "gate-failed"}.get(self.exit_code, "failed")


# ------------------------------------------------------------------------------------------ files
Entry = str | FileOutcome  # a file to run, or the outcome of a path that cannot be read as a config


def collect_files(paths: tuple[str, ...]) -> list[Entry]:
    """What ``paths`` name, in batch order: the paths in the order given, each directory replaced by its
    ``*.yaml``/``*.yml`` entries sorted by name (code-point order, the same under every locale and file
    system), ``-`` (standard input) kept.  A path or entry that cannot be read as a config is an invalid
    outcome in its place, never silently skipped: a missing path, an empty directory, a directory entry
    with a config suffix that is not a regular file (dangling symlink, symlink loop, FIFO, sub-directory).

    Parameters
    ----------
    paths : tuple of str
        As given on the command line.

    Returns
    -------
    list
        Per entry, a file to run (str) or the outcome of a path that cannot be read (FileOutcome).
    """
    entries: list[Entry] = []
    for raw in paths:
        if raw == STDIN:
            entries.append(raw)
            continue
        p = Path(raw)
        if p.is_dir():
            names = sorted(q.name for q in p.iterdir() if q.suffix in CONFIG_SUFFIXES)
            for name in names:
                q = p / name
                why = _not_a_regular_file(q)
                entries.append(FileOutcome(str(q), EXIT_INVALID, f"{q}: {why}; expected a regular file")
                               if why else str(q))
            if not names:
                entries.append(FileOutcome(raw, EXIT_INVALID,
                                           f"{raw}: directory holds no *.yaml or *.yml file"))
        elif p.exists() or p.is_symlink():
            entries.append(raw)  # load_config refuses non-regular files with its own message
        else:
            entries.append(FileOutcome(raw, EXIT_INVALID, f"{raw}: no such file or directory"))
    return entries


def read_stdin_once(entries: list[Entry]) -> tuple[list[Entry], str | None]:
    """Standard input read here, once, for every ``-`` among ``entries`` (worker processes cannot read it).

    Parameters
    ----------
    entries : list
        What :func:`collect_files` returned.

    Returns
    -------
    tuple
        The entries (each ``-`` an invalid outcome when standard input cannot be read) and the text read
        (None when no entry is ``-`` or it cannot be read).
    """
    from nbody_eq.api import read_stdin

    if STDIN not in entries:
        return entries, None
    try:
        return entries, read_stdin()
    except NbodyEqError as exc:
        return [FileOutcome(STDIN, exc.exit_code, str(exc)) if e == STDIN else e for e in entries], None


def load(path: str, stdin: str | None = None) -> Any:
    """The system in ``path``.

    Parameters
    ----------
    path : str
        A configuration file, or ``-`` for standard input.
    stdin : str, optional
        The text :func:`read_stdin_once` read, so that every ``-`` of a batch (and a worker) sees it.

    Returns
    -------
    System
        The validated system.
    """
    from nbody_eq.api import STDIN_NAME, load_system

    if path == STDIN and stdin is not None:
        return load_system(STDIN_NAME, text=stdin)
    return load_system(path)


def run_entries(entries: list[Entry], work: Callable[[str], FileOutcome], jobs: int = 1,
                progress: Callable[[str], None] | None = None, label: str = "solve") -> Iterator[FileOutcome]:
    """The outcome of every entry in batch order, each as soon as it and those before it are known: invalid
    entries in their place, files through :func:`run_files`.

    Parameters
    ----------
    entries : list
        What :func:`collect_files` returned.
    work : callable
        ``work(path)`` -> FileOutcome.
    jobs : int
        Worker processes.
    progress : callable, optional
        Receives "solve: k/N files".
    label : str
        The word of the progress messages.

    Yields
    ------
    FileOutcome
        In batch order.
    """
    files = [e for e in entries if isinstance(e, str)]
    outcomes = run_files(files, work, jobs, progress, label)
    try:
        for e in entries:
            yield e if isinstance(e, FileOutcome) else next(outcomes)
    finally:
        outcomes.close()  # an interrupt or an early stop ends the workers now


def _not_a_regular_file(path: Path) -> str | None:
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        return "dangling symbolic link" if path.is_symlink() else "no such file"
    except OSError as exc:  # ELOOP and friends
        return f"cannot be read ({exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    return "not a regular file"


# ------------------------------------------------------------------------------------------ running
def run_files(files: list[str], work: Callable[[str], FileOutcome], jobs: int = 1,
              progress: Callable[[str], None] | None = None, label: str = "solve") -> Iterator[FileOutcome]:
    """Outcomes of ``work(path)`` for every file, yielded in input order as soon as each is known.

    With ``jobs`` > 1 the files go to worker processes.  A worker that dies (killed by the OS, out of
    memory, a crash in native code) loses only its own file: the files that were in flight are retried
    one at a time in a fresh worker, and one that kills its worker again is reported as failed with the
    reason; the batch goes on.

    Parameters
    ----------
    files : list of str
        The files.
    work : callable
        ``work(path)`` -> FileOutcome.
    jobs : int
        Worker processes.
    progress : callable, optional
        Receives "solve: k/N files".
    label : str
        The word of the progress messages.

    Yields
    ------
    FileOutcome
        In input order.
    """
    if jobs <= 1 or len(files) <= 1:
        for k, path in enumerate(files):
            yield work(path)
            if progress:
                progress(f"{label}: {k + 1}/{len(files)} files")
        return
    yield from _parallel(files, work, jobs, progress, label)


def _parallel(files, work, jobs, progress, label) -> Iterator[FileOutcome]:
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    from nbody_eq.workers import close_pool, process_pool

    done: dict[int, FileOutcome] = {}
    queue = list(range(len(files)))
    suspects: list[int] = []
    emitted = 0

    def drain() -> Iterator[FileOutcome]:
        nonlocal emitted
        while emitted in done:
            yield done.pop(emitted)
            emitted += 1
            if progress:
                progress(f"{label}: {emitted}/{len(files)} files")

    def died(k: int) -> FileOutcome:
        return FileOutcome(files[k], EXIT_INCOMPLETE,
                           f"{files[k]}: the worker process solving this file died (killed by the "
                           "operating system, e.g. out of memory); no result")

    while queue or suspects:
        # one suspect at a time in a fresh worker (a second death is this file's own), else all jobs
        pool = process_pool(1 if suspects else jobs)
        try:
            if suspects:
                k = suspects.pop(0)
                try:
                    done[k] = pool.submit(work, files[k]).result()
                except BrokenProcessPool:
                    done[k] = died(k)
                close_pool(pool)
                yield from drain()
                continue
            running = {}
            while queue or running:
                while queue and len(running) < jobs:
                    k = queue.pop(0)
                    running[pool.submit(work, files[k])] = k
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                broken = False
                for fut in finished:
                    k = running.pop(fut)
                    try:
                        done[k] = fut.result()
                    except BrokenProcessPool:
                        suspects.append(k)
                        broken = True
                if broken:
                    suspects.extend(running.values())
                    suspects.sort()
                    break
                yield from drain()
            close_pool(pool)
        except BaseException:  # an interrupt, or the consumer stopped: the workers end now
            close_pool(pool, terminate=True)
            raise
    yield from drain()


def overall_exit_code(outcomes: list[FileOutcome]) -> int:
    """The exit code of a batch: the highest code of any file.

    Parameters
    ----------
    outcomes : list of FileOutcome
        Every file's outcome.

    Returns
    -------
    int
        EXIT_OK for an empty batch.
    """
    return max((o.exit_code for o in outcomes), default=EXIT_OK)


def guarded(work: Callable[[str], FileOutcome], path: str) -> FileOutcome:
    """``work(path)`` with every failure turned into an outcome (a bug in one file must not lose the batch).

    Parameters
    ----------
    work : callable
        ``work(path)`` -> FileOutcome.
    path : str
        The file.

    Returns
    -------
    FileOutcome
        The outcome, or the failure with its exit code and message.
    """
    try:
        return work(path)
    except NbodyEqError as exc:
        return FileOutcome(path, exc.exit_code, error_text(exc))
    except MemoryError:
        return FileOutcome(path, EXIT_INCOMPLETE, f"{path}: out of memory while solving")
    except Exception as exc:  # noqa: BLE001 - a failure in one file must not lose the batch
        return FileOutcome(path, EXIT_INCOMPLETE,
                           f"{path}: numerical failure while solving ({exc.__class__.__name__}: {exc})")
