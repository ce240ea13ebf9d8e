"""Sweep parameters: a numeric field of a configuration addressed by name, the values it takes, and
the configuration of one sample (the file with those fields set, validated like a file).

Addresses follow the YAML structure, with bodies and joints named instead of numbered::

    bodies.tip.mass                 bodies[2].mass            (the same body, by position)
    bodies.box1.inertia[1]          bodies.box1.inertia[0][1] (3 moments, or a 3x3 matrix)
    bodies.box1.shape.box[0]        bodies.tip.shape.sphere.radius
    joints.j1.points[1][2]          joints.j1.stiffness       joints.j1.stiffness[0]
    orbit.period

A joint without a ``name`` is addressed by its default name ``j<k>`` (k = its position, from 1).

Ranges: ``lo:hi:count`` (linear, ``numpy.linspace``) or ``lo:hi:count:log`` (``numpy.geomspace``,
lo and hi > 0).  A bad address or range is a :class:`~nbody_eq.errors.UsageError` naming the field
(for the whole sweep); a value that makes one sample's configuration invalid is that sample's
:class:`~nbody_eq.errors.ConfigError` (a failed sample).
"""

from __future__ import annotations

import copy
import difflib
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from nbody_eq.errors import UsageError
from nbody_eq.sweep.tolerances import FILE_VALUE_RTOL

MAX_COUNT = 100_000  # samples per parameter
MAX_SAMPLES = 1_000_000  # samples per sweep
OPTIONAL_NUMBERS = {"joints": ("stiffness", "damping", "rest")}  # may be set although the file omits them
_SEGMENT = re.compile(r"(?P<key>[^.\[\]]+)?(?P<idx>(\[\s*-?\d+\s*\])*)")
_INDEX = re.compile(r"\[\s*(-?\d+)\s*\]")
_NUMBER_TEXT = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")

PathKey = str | int


@dataclass(frozen=True)
class Parameter:
    """One swept field: its address as written, where it lives in the YAML mapping, and its values."""

    address: str  # as the user wrote it (whitespace removed)
    path: tuple[PathKey, ...]  # keys and list indices into the parsed YAML mapping
    field: str  # the config layer's name of the field, e.g. "bodies[2].mass"
    lo: float
    hi: float
    count: int
    log: bool
    file_value: float | None  # the value in the file (None: the file omits an optional field)

    @property
    def values(self) -> np.ndarray:
        """The sample values, lo to hi."""
        if self.count == 1:
            return np.array([self.lo])
        if self.log:
            return np.geomspace(self.lo, self.hi, self.count)
        return np.linspace(self.lo, self.hi, self.count)

    @property
    def spacing(self) -> str:
        return "log" if self.log else "linear"

    def file_sample(self) -> int | None:
        """The sample that equals the file's own value (to FILE_VALUE_RTOL relative), if any.

        Returns
        -------
        int or None
            Its position along the parameter, or None.
        """
        if self.file_value is None:
            return None
        v = self.values
        k = int(np.argmin(np.abs(v - self.file_value)))
        return k if abs(v[k] - self.file_value) <= FILE_VALUE_RTOL * max(1.0, abs(self.file_value)) else None

    def as_dict(self) -> dict:
        """The parameter as the sweep's header records it.

        Returns
        -------
        dict
            Address, field, range, count, spacing, the file's value and its sample.
        """
        return {
            "address": self.address,
            "field": self.field,
            "lo": self.lo,
            "hi": self.hi,
            "count": self.count,
            "spacing": self.spacing,
            "file_value": self.file_value,
            "file_sample": self.file_sample(),
        }


def parse_vary(text: str, raw: Mapping) -> Parameter:
    """One ``--vary`` text, checked against the configuration.

    Parameters
    ----------
    text : str
        ``ADDRESS=lo:hi:count[:log]``.
    raw : mapping
        The parsed (unvalidated) YAML mapping of the configuration.

    Returns
    -------
    Parameter
        The parameter.

    Raises
    ------
    UsageError
        Naming the address and what is wrong.
    """
    text = "".join(str(text).split())
    if "=" not in text:
        raise UsageError(
            f"--vary {text!r}: expected ADDRESS=lo:hi:count or ADDRESS=lo:hi:count:log, "
            "e.g. 'bodies.tip.mass=1:20:96'"
        )
    address, _, rng = text.rpartition("=")
    path, field, current = resolve(raw, address)
    parts = rng.split(":")
    where = f"--vary {address!r}"
    if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("log", "lin", "linear")):
        raise UsageError(f"{where}: range {rng!r} must be lo:hi:count or lo:hi:count:log")
    lo, hi = (_float(where, name, p) for name, p in (("lo", parts[0]), ("hi", parts[1])))
    try:
        count = int(parts[2])
    except ValueError:
        raise UsageError(f"{where}: count {parts[2]!r} is not a whole number") from None
    if not 1 <= count <= MAX_COUNT:
        raise UsageError(f"{where}: count {count} outside 1..{MAX_COUNT}")
    log = len(parts) == 4 and parts[3] == "log"
    if log and (lo <= 0 or hi <= 0):
        raise UsageError(f"{where}: log spacing needs lo > 0 and hi > 0; found {lo:g}:{hi:g}")
    if count > 1 and lo == hi:
        raise UsageError(f"{where}: lo equals hi ({lo:g}) with {count} samples")
    return Parameter(address, path, field, lo, hi, count, log, current)


def _float(where: str, name: str, text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise UsageError(f"{where}: {name} {text!r} is not a number") from None
    if not math.isfinite(x):
        raise UsageError(f"{where}: {name} must be finite; found {text!r}")
    return x


def resolve(raw: Mapping, address: str) -> tuple[tuple[PathKey, ...], str, float | None]:
    """Where an address lives in the YAML mapping.

    Parameters
    ----------
    raw : mapping
        The parsed (unvalidated) YAML mapping of the configuration.
    address : str
        ``bodies.NAME.mass``, ``joints.NAME.stiffness[1]`` and the like.

    Returns
    -------
    tuple
        (path of keys, config field name, current value or None).

    Raises
    ------
    UsageError
        Naming the address and what is wrong.
    """
    where = f"--vary {address!r}"
    if not address:
        raise UsageError("--vary: empty address; expected e.g. 'bodies.tip.mass'")
    tokens: list[PathKey] = []
    for seg in address.split("."):
        m = _SEGMENT.fullmatch(seg)
        if m is None or (m["key"] is None and not m["idx"]):
            raise UsageError(
                f"{where}: cannot read the address at {seg!r}; expected names separated by "
                "'.' with optional [index], e.g. 'joints.j1.points[1][2]'"
            )
        if m["key"] is not None:
            tokens.append(m["key"])
        tokens.extend(int(i) for i in _INDEX.findall(m["idx"] or ""))
    node: object = raw
    path: list[PathKey] = []
    field = ""
    k = 0
    while k < len(tokens):
        tok = tokens[k]
        if isinstance(node, Mapping) and isinstance(tok, str):
            if (
                not path
                and tok in ("bodies", "joints")
                and k + 1 < len(tokens)
                and isinstance(tokens[k + 1], str)
            ):
                items = node.get(tok)
                if not isinstance(items, list):
                    raise UsageError(f"{where}: the file has no list '{tok}'")
                index = _find_named(where, tok, items, tokens[k + 1])
                path += [tok, index]
                field = f"{tok}[{index}]"
                node = items[index]
                k += 2
                continue
            if tok not in node:
                if (
                    len(path) == 2
                    and path[0] in OPTIONAL_NUMBERS
                    and tok in OPTIONAL_NUMBERS[path[0]]
                    and k == len(tokens) - 1
                ):
                    return (*path, tok), f"{field}.{tok}", None
                close = difflib.get_close_matches(tok, [str(x) for x in node], n=1)
                hint = (
                    f" (did you mean '{close[0]}'?)"
                    if close
                    else f"; it has {', '.join(map(str, node)) or 'no fields'}"
                )
                raise UsageError(f"{where}: {field or 'the file'} has no field '{tok}'{hint}")
            path.append(tok)
            field = f"{field}.{tok}" if field else tok
            node = node[tok]
        elif isinstance(node, list) and isinstance(tok, int):
            if not -len(node) <= tok < len(node):
                raise UsageError(f"{where}: index [{tok}] out of range: {field} has {len(node)} entries")
            tok = tok % len(node)
            path.append(tok)
            field = f"{field}[{tok}]"
            node = node[tok]
        elif isinstance(tok, int):
            raise UsageError(f"{where}: {field} is not a list; it cannot take the index [{tok}]")
        else:
            raise UsageError(f"{where}: {field} is {_kind(node)}; it has no field '{tok}'")
        k += 1
    value = _as_number(node)
    if value is None:
        raise UsageError(
            f"{where}: {field} is {_kind(node)}, not a number"
            + (" (address one entry with [index])" if isinstance(node, list) else "")
        )
    return tuple(path), field, value


def _find_named(where: str, section: str, items: list, name: str) -> int:
    names = []
    for i, item in enumerate(items):
        default = f"j{i + 1}" if section == "joints" else None
        given = item.get("name", default) if isinstance(item, Mapping) else None
        names.append(str(given) if given is not None else f"#{i}")
        if given is not None and str(given) == name:
            return i
    kind = "body" if section == "bodies" else "joint"
    close = difflib.get_close_matches(name, names, n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else f"; {section}: {', '.join(names) or 'none'}"
    raise UsageError(f"{where}: no {kind} named '{name}'{hint}")


def _kind(node: object) -> str:
    if isinstance(node, Mapping):
        return "a mapping"
    if isinstance(node, list):
        return f"a list of {len(node)}"
    return f"{node!r}"


def _as_number(node: object) -> float | None:
    if isinstance(node, bool):
        return None
    if isinstance(node, (int, float)):
        return float(node)
    if isinstance(node, str) and _NUMBER_TEXT.fullmatch(node.strip()):
        return float(node)
    return None


def with_values(raw: Mapping, params: Sequence[Parameter], values: Sequence[float]) -> dict:
    """A deep copy of ``raw`` with every parameter's field set to its value.

    Parameters
    ----------
    raw : mapping
        The parsed (unvalidated) YAML mapping of the configuration.
    params : sequence of Parameter
        The swept parameters.
    values : sequence of float
        One value per parameter.

    Returns
    -------
    dict
        The sample's YAML mapping.
    """
    out = copy.deepcopy(dict(raw))
    for p, v in zip(params, values, strict=True):
        node: object = out
        for key in p.path[:-1]:
            node = node[key]  # type: ignore[index]
        node[p.path[-1]] = float(v)  # type: ignore[index]
    return out


def sample_config(raw: Mapping, source: str, params: Sequence[Parameter], values: Sequence[float]):
    """The validated configuration of one sample.

    Parameters
    ----------
    raw : mapping
        The parsed (unvalidated) YAML mapping of the configuration.
    source : str
        The file's name, for messages.
    params : sequence of Parameter
        The swept parameters.
    values : sequence of float
        One value per parameter.

    Returns
    -------
    SystemConfig
        The sample's configuration.

    Raises
    ------
    ConfigError
        When the values make it invalid.
    """
    from nbody_eq.config import parse_config

    return parse_config(with_values(raw, params, values), source)


def sample_system(raw: Mapping, source: str, params: Sequence[Parameter], values: Sequence[float]):
    """The system of one sample.

    Parameters
    ----------
    raw : mapping
        The parsed (unvalidated) YAML mapping of the configuration.
    source : str
        The file's name, for messages.
    params : sequence of Parameter
        The swept parameters.
    values : sequence of float
        One value per parameter.

    Returns
    -------
    System
        The sample's system.

    Raises
    ------
    ConfigError
        When the values make it invalid.
    """
    from nbody_eq.model import System

    return System.from_config(sample_config(raw, source, params, values))


def load_raw(path: str) -> tuple[dict, str]:
    """The parsed YAML mapping of a configuration file, after checking that the file itself is a valid
    configuration (so every later error is the sweep's, not the file's).

    Parameters
    ----------
    path : str
        The configuration file.

    Returns
    -------
    tuple
        (mapping, source name).
    """
    from pathlib import Path

    import yaml

    from nbody_eq.config import load_config

    load_config(Path(path))  # the file's own errors first, with the usual message
    return yaml.safe_load(Path(path).read_text(encoding="utf-8")), str(path)
