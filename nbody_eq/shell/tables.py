"""Reading a tabulated profile (CSV with columns r, h) -- bounded, whatever the file claims to be.

Only regular files are read (a device such as /dev/zero, a FIFO or a directory is refused before it is
opened for reading), at most :data:`~nbody_eq.shell.constants.MAX_PROFILE_BYTES` bytes are read -- the
limit counts bytes actually read, not the size the file system reports -- and a UTF-8 byte-order mark is
accepted.  Numbers may be written as fractions p/q.
"""

from __future__ import annotations

import csv
import io
import math
import os
import stat

from nbody_eq.shell.constants import MAX_PROFILE_BYTES, MAX_PROFILE_ROWS
from nbody_eq.shell.errors import ShellError
from nbody_eq.shell.surfaces import Profile, table_profile


def parse_number(text: str, what: str) -> float:
    """A finite float, or a fraction p/q (handy for polynomial coefficients such as 1/4).

    Parameters
    ----------
    text : str
        As typed.
    what : str
        What it is, for the message.

    Returns
    -------
    float
        The number.
    """
    try:
        if "/" in text:
            p, q = text.split("/")
            x = float(p) / float(q)
        else:
            x = float(text)
    except (ValueError, ZeroDivisionError):
        raise ShellError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(x):
        raise ShellError(f"{what}: {text!r} is not finite")
    return x


def read_text_bounded(path: str, limit: int = MAX_PROFILE_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes (BOM stripped).

    Parameters
    ----------
    path : str
        The file.
    limit : int
        Bytes (default MAX_PROFILE_BYTES).

    Returns
    -------
    str
        The text.
    """
    try:
        info = os.stat(path)
    except OSError as exc:
        raise ShellError(f"{path}: cannot read the profile table: {exc.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ShellError(f"{path}: the profile table must be a regular file")
    try:
        with open(path, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # replaced between stat and open
                raise ShellError(f"{path}: the profile table must be a regular file")
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ShellError(f"{path}: cannot read the profile table: {exc.strerror}") from None
    if len(data) > limit:
        raise ShellError(f"{path}: the profile table is larger than the limit of {limit} bytes")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ShellError(f"{path}: the profile table is not UTF-8 text (byte {exc.start})") from None


def parse_profile_table(text: str, name: str = "profile table") -> Profile:
    """A profile from CSV text with columns r and h (any order, extra columns ignored).

    Parameters
    ----------
    text : str
        The CSV text.
    name : str
        The table's name, for messages.

    Returns
    -------
    Profile
        The tabulated surface.
    """
    reader = csv.DictReader(io.StringIO(text.lstrip("\ufeff")))
    fields = [f.strip().lower() for f in (reader.fieldnames or [])]
    if "r" not in fields or "h" not in fields:
        raise ShellError(f"{name}: the profile table needs columns 'r' and 'h'")
    rs, hs = [], []
    for line, row in enumerate(reader, start=2):
        if len(rs) >= MAX_PROFILE_ROWS:
            raise ShellError(f"{name}: more than {MAX_PROFILE_ROWS} rows")
        row = {k.strip().lower(): v for k, v in row.items() if k is not None}
        if all(not (v or "").strip() for v in row.values()):
            continue  # blank line
        rs.append(parse_number((row.get("r") or "").strip(), f"{name} line {line} column r"))
        hs.append(parse_number((row.get("h") or "").strip(), f"{name} line {line} column h"))
    return table_profile(rs, hs, source=name)


def read_profile_table(path: str) -> Profile:
    """:func:`parse_profile_table` of a file, read with :func:`read_text_bounded`.

    Parameters
    ----------
    path : str
        The CSV file.

    Returns
    -------
    Profile
        The tabulated surface.
    """
    return parse_profile_table(read_text_bounded(path), name=path)
