"""Writing results without damaging anything (README, "Output files").

Every output path (``-o``, ``--plot``) goes through :func:`check_output` before any work and through
:func:`write_output` at the end; standard output through :func:`write_stdout`.  The rules, by what the
path names when it is written:

- a regular file, or nothing yet: written atomically (a temporary file in the same directory, then a
  rename), so a killed run leaves the old file whole; the new file keeps the old one's mode (and owner,
  where allowed), or, when new, gets 0666 less the umask — like the shell's ``>``;
- a symbolic link: followed, and its final target written by the rule above at the target's path (the
  link stays a link);
- a character device, FIFO or socket: written through in place, never renamed over (``-o /dev/stdout``
  or a named pipe work, and nothing replaces the device);
- a directory or a block device: refused; so is a file its owner made read-only.
"""

from __future__ import annotations

import os
import secrets
import stat
import sys
from pathlib import Path

from nbody_eq.errors import NbodyEqError


class OutputError(NbodyEqError):
    """An output that cannot be written: a directory, a missing or read-only directory, a closed
    standard output, a failed write.  Exit code 2, like every usage error."""


def _target(path: str | os.PathLike) -> tuple[Path, os.stat_result | None]:
    """The path that is really written and its status (None: nothing there yet).  A device, FIFO or
    socket is opened by the name given (``/dev/stdout`` is a link to ``/proc/self/fd/1``, whose
    "target" ``pipe:[…]`` is no path); a link to a file, or a dangling one, by its final target."""
    p = Path(path)
    try:
        st: os.stat_result | None = os.stat(p)  # follows every link
    except FileNotFoundError:
        st = None
    except OSError as exc:  # ELOOP, EACCES on a parent, ...
        raise OutputError(f"{path}: cannot write ({exc.strerror or exc})") from None
    if _in_place(st) or not p.is_symlink():
        return p, st
    return Path(os.path.realpath(p)), st


def _in_place(st: os.stat_result | None) -> bool:
    """A character device, FIFO or socket: written through, never renamed over."""
    return st is not None and any(kind(st.st_mode) for kind in (stat.S_ISCHR, stat.S_ISFIFO, stat.S_ISSOCK))


def check_output(path: str | os.PathLike | None, option: str = "-o") -> None:
    """Refuse, before any work, an output that could not be written at the end: ``None`` or ``-``
    (standard output) when standard output is closed; a directory or block device; a file whose
    directory does not exist or is not writable; a device, FIFO or socket that is not writable.

    Parameters
    ----------
    path : str or os.PathLike or None
        The output; None or ``-`` for standard output.
    option : str
        Names the output in the message (``-o``, ``--plot``).

    Raises
    ------
    OutputError
        When the output could not be written.
    """
    if path is None or str(path) == "-":
        if sys.stdout is None:
            raise OutputError("standard output is closed; nothing could be written (give -o FILE)")
        return
    if str(path) == "":
        raise OutputError(f"{option}: empty file name")
    target, st = _target(path)
    shown = f"{option} {path}".strip()
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{shown}: is a directory; expected a file name")
    if st is not None and stat.S_ISBLK(st.st_mode):
        raise OutputError(f"{shown}: is a block device; expected a file, a character device or a FIFO")
    if st is not None and not os.access(target, os.W_OK):  # a read-only file is not ours to replace
        raise OutputError(f"{shown}: is not writable")
    if _in_place(st):
        return
    directory = target.parent
    if not directory.is_dir():
        raise OutputError(f"{shown}: directory {directory} does not exist")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputError(f"{shown}: directory {directory} is not writable")


def write_output(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` by the module's rules (atomically for a regular file).

    Parameters
    ----------
    path : str or os.PathLike
        The output file (or device, FIFO).
    data : str or bytes
        What to write; text is UTF-8.

    Raises
    ------
    OutputError
        When it cannot be written (the old file, if any, is then untouched).
    """
    raw = data.encode("utf-8") if isinstance(data, str) else data
    check_output(path, option="")  # again: the file system may have changed during the work
    target, st = _target(path)
    try:
        if _in_place(st):
            _write_in_place(target, st, raw)
        else:
            _write_atomically(target, st, raw)
    except OSError as exc:
        raise OutputError(f"cannot write output file {path}: {exc.strerror or exc}") from None


def _write_in_place(target: Path, st: os.stat_result, raw: bytes) -> None:
    if stat.S_ISSOCK(st.st_mode):
        import socket

        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.connect(str(target))
            s.sendall(raw)
        return
    with open(target, "wb") as fh:  # a FIFO blocks here until it has a reader, like the shell's '>'
        fh.write(raw)


def _write_atomically(target: Path, st: os.stat_result | None, raw: bytes) -> None:
    """A temporary file next to ``target`` (created 0666 & ~umask, like any new file), given the old
    file's mode and owner, then renamed over it: readers see the old file or the new one, never half."""
    while True:
        tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:
            continue
    try:
        with os.fdopen(fd, "wb") as fh:
            if st is not None:
                os.fchmod(fh.fileno(), stat.S_IMODE(st.st_mode))
                try:
                    if hasattr(os, "fchown"):
                        os.fchown(fh.fileno(), st.st_uid, st.st_gid)
                except PermissionError:  # not ours to give away: the mode is what matters
                    pass
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_stdout(text: str) -> None:
    """Write ``text`` to standard output and flush it.

    Parameters
    ----------
    text : str
        What to write.

    Raises
    ------
    OutputError
        When standard output is closed or the write fails (a full disk, a closed pipe), instead of a
        silent exit 0.
    """
    stream = sys.stdout
    if stream is None:
        raise OutputError("standard output is closed; nothing could be written (give -o FILE)")
    try:
        stream.write(text)
        stream.flush()
    except (OSError, ValueError) as exc:  # ValueError: the stream object itself was closed
        _detach_stdout()
        raise OutputError(f"cannot write to standard output: {getattr(exc, 'strerror', None) or exc}") \
            from None


def _detach_stdout() -> None:
    """After a failed write, point file descriptor 1 at the null device so that the interpreter's
    final flush does not print a traceback (the recipe of the Python docs for SIGPIPE)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass
