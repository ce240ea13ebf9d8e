"""Configuration format v1: YAML text -> validated, plain data (:class:`SystemConfig`).

Every refusal is a :class:`~nbody_eq.errors.ConfigError` naming the file, the field path
(``bodies[1].inertia``), what was found and what was expected.  YAML is read with ``safe_load`` only.
The format is documented in ``docs/config.md``.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from nbody_eq.errors import ConfigError
from nbody_eq.model.inertia import eigenspaces, is_principal_axis
from nbody_eq.model.joints import JOINT_TYPES
from nbody_eq.tolerances import GIMBAL_LOCK_RTOL, INERTIA_REL_TOL, NORMAL_AXIS_TOL, NORMAL_SNAP_TOL

MAX_FILE_BYTES = 1_000_000  # bytes read from a file at most (one more is read to detect a bigger one)
MAX_YAML_NODES = 200_000  # YAML nodes after alias expansion (a 342-byte alias bomb expands to 10^9)
MAX_BODIES = 64
MAX_ABS_VALUE = 1e12  # any number in the file, in its own units
MIN_POSITIVE = 1e-30  # masses and principal moments (their products must not underflow)
MAX_MEAN_MOTION = 1e12  # rad/s, the orbit's ω0 after derivation (ω0² and forces stay finite)
MIN_MEAN_MOTION = 1e-30  # rad/s
EARTH_MU = 3.986004418e14  # m^3/s^2
REL_TOL = INERTIA_REL_TOL

TOP_KEYS = ("name", "bodies", "joints", "orbit")
BODY_KEYS = ("name", "mass", "inertia", "shape", "normal")
JOINT_KEYS = ("name", "bodies", "points", "type", "axis", "axes", "stiffness", "damping", "built", "rest")
ORBIT_KEYS = ("period", "mean_motion", "radius", "mu")
SHAPE_KINDS = ("box", "cylinder", "sphere")


@dataclass(frozen=True)
class BodyConfig:
    """One rigid body: mass, central inertia matrix in body axes, optional planar normal."""

    name: str
    mass: float
    inertia: np.ndarray  # 3x3, about the CM, body axes
    normal: np.ndarray | None = None  # unit vector in body axes
    shape: dict | None = None  # the homogeneous shape it came from, if any


@dataclass(frozen=True)
class JointConfig:
    """A joint coupling point ``points[0]`` of ``bodies[0]`` with ``points[1]`` of ``bodies[1]``."""

    name: str
    bodies: tuple[int, int]  # indices into SystemConfig.bodies
    points: tuple[np.ndarray, np.ndarray]  # body axes, from each body's CM
    type: str = "ball"
    axes: tuple[np.ndarray, ...] = ()  # hinge: (axis in body 0); universal: (axis in body 0, axis in body 1)
    stiffness: tuple[float, ...] = ()  # one per free axis
    damping: tuple[float, ...] = ()
    built: np.ndarray | None = None  # as built (config_as_built.py): second body's axes in the first's at 0
    rest: tuple[float, ...] = ()  # as built: the angles (radians) at which the springs are unloaded


@dataclass(frozen=True)
class SystemConfig:
    """A validated configuration."""

    name: str
    bodies: tuple[BodyConfig, ...]
    joints: tuple[JointConfig, ...]
    mean_motion: float | None = None  # omega0 in rad/s, when an orbit is given
    source: str = "<string>"


# --------------------------------------------------------------------------------------------- helpers
MAX_CONFIG_ERRORS = 20  # errors listed for one file at most (the count of the others is given)


class _Ctx:
    """What the checks of one file share: its name (every error names it), where each field is in the
    YAML text (``positions``: field path -> marks of its key and its value), and the errors found so far
    (every error of a file is reported in one pass, :meth:`attempt`)."""

    def __init__(self, source: str, positions: dict[str, tuple[Any, Any]] | None = None):
        self.source = source
        self.positions = positions or {}
        self.errors: list[ConfigError] = []
        self.suggested: set[str] = set()  # fields an unknown key was taken for ("did you mean 'mass'?")

    def fail(self, path: str, message: str, *, at_key: bool = False) -> ConfigError:
        """The error at field ``path``, placed at its value (its key with ``at_key``), or at the nearest
        enclosing field the text has (a missing key: at its mapping)."""
        line, column = self._position(path, at_key)
        return ConfigError(message, file=self.source, field=path or None, line=line, column=column)

    def missing(self, path: str, message: str) -> ConfigError:
        """The error for a missing required field; a silent one when an unknown key of the same mapping
        was already reported as a misspelling of it."""
        return _Reported(message) if path in self.suggested else self.fail(path, message)

    def attempt(self, check: Callable[..., T], *args: Any) -> T | None:
        """``check(*args)``, or None when it fails (its error recorded: the other checks go on)."""
        try:
            return check(*args)
        except _Reported:
            return None
        except ConfigError as exc:
            self.errors.append(exc)
            return None

    def raise_errors(self) -> None:
        """Raise the errors found, sorted by position (at most MAX_CONFIG_ERRORS of them), if any."""
        if not self.errors:
            return
        order = sorted(self.errors, key=lambda e: (e.line is None, e.line or 0, e.column or 0))
        raise ConfigError.several(order[:MAX_CONFIG_ERRORS], more=max(0, len(order) - MAX_CONFIG_ERRORS))

    def _position(self, path: str, at_key: bool) -> tuple[int | None, int | None]:
        field = path
        while True:
            if field in self.positions:
                key_mark, value_mark = self.positions[field]
                mark = key_mark if at_key and field == path and key_mark is not None else value_mark
                return mark.line + 1, mark.column + 1
            if not field:
                return None, None
            shorter = _LAST_STEP.sub("", field)
            field = shorter if shorter != field else ""


class _Reported(ConfigError):
    """An error already reported in other words (not listed again); only ends the check it stops."""


_LAST_STEP = re.compile(r"(\[\d+\]|\.[^.\[\]]*|^[^.\[\]]*)$")  # the last step of a field path
T = TypeVar("T")


def _describe(value: Any, limit: int = 60) -> str:
    """A short repr of a YAML value, built piece by piece so that a huge (or alias-shared, exponentially
    large) value costs no more than ``limit`` characters."""
    out: list[str] = []
    size = 0

    def emit(text: str) -> bool:
        nonlocal size
        out.append(text)
        size += len(text)
        return size <= limit

    def walk(v: Any, depth: int) -> bool:
        if depth > 8:
            return emit("...")
        if isinstance(v, dict):
            if not emit("{"):
                return False
            for k, (key, item) in enumerate(v.items()):
                if (k and not emit(", ")) or not walk(key, depth + 1) or not emit(": ") \
                        or not walk(item, depth + 1):
                    return False
            return emit("}")
        if isinstance(v, (list, tuple)):
            if not emit("["):
                return False
            for k, item in enumerate(v):
                if (k and not emit(", ")) or not walk(item, depth + 1):
                    return False
            return emit("]")
        if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 200:
            return emit(f"<integer of about {int(v.bit_length() * 0.30103) + 1} digits>")
        if isinstance(v, str) and len(v) > limit:
            return emit(repr(v[:limit]))
        return emit(repr(v))

    walk(value, 0)
    text = "".join(out)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _check_keys(ctx: _Ctx, path: str, mapping: Any, allowed: tuple[str, ...]) -> dict:
    """``mapping``, when it is one; each unknown key in it is an error (recorded: the known keys are
    still checked), with the key it was probably meant to be, or the valid keys."""
    if not isinstance(mapping, dict):
        raise ctx.fail(path, f"expected a mapping with keys {', '.join(allowed)}; found {_describe(mapping)}")
    for key in mapping:
        if not isinstance(key, str) or key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f"; valid keys: {', '.join(allowed)}"
            where = f"{path}.{key}" if path else str(key)
            if close:
                ctx.suggested.add(f"{path}.{close[0]}" if path else close[0])
            ctx.errors.append(ctx.fail(where, f"unknown key{hint}", at_key=True))
    return mapping


_NUMBER_TEXT = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def _number(ctx: _Ctx, path: str, value: Any, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, str) and _NUMBER_TEXT.fullmatch(value.strip()):
        value = float(value)  # YAML 1.1 reads 1e3 (no dot) as text; accept it as the number it spells
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ctx.fail(path, f"expected a number; found {_describe(value)}")
    if isinstance(value, int) and abs(value) > MAX_ABS_VALUE:  # before float(): no OverflowError
        raise ctx.fail(path, f"number {_describe(value)} is out of range (|x| <= {MAX_ABS_VALUE:g})")
    x = float(value)
    if not math.isfinite(x):
        raise ctx.fail(path, f"expected a finite number; found {value}")
    if abs(x) > MAX_ABS_VALUE:
        raise ctx.fail(path, f"number {value} is out of range (|x| <= {MAX_ABS_VALUE:g})")
    if positive and x <= 0:
        raise ctx.fail(path, f"expected a number > 0; found {value}")
    if nonneg and x < 0:
        raise ctx.fail(path, f"expected a number >= 0; found {value}")
    return x


def _vector(ctx: _Ctx, path: str, value: Any, length: int = 3) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise ctx.fail(path, f"expected a list of {length} numbers; found {_describe(value)}")
    return np.array([_number(ctx, f"{path}[{k}]", v) for k, v in enumerate(value)])


def _unit_vector(ctx: _Ctx, path: str, value: Any) -> np.ndarray:
    v = _vector(ctx, path, value)
    norm = float(np.linalg.norm(v))
    if norm == 0.0:
        raise ctx.fail(path, "expected a non-zero direction; found the zero vector")
    return v / norm


def _name(ctx: _Ctx, path: str, value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (str, int)) or str(value).strip() == "":
        raise ctx.fail(path, f"expected a non-empty name; found {_describe(value)}")
    text = str(value)
    if len(text) > 200 or any(ch in text for ch in "\n\r\t"):
        raise ctx.fail(path, "expected a single-line name of at most 200 characters")
    return text


# --------------------------------------------------------------------------------------------- inertia
def parse_shape(kind: str, params: Any, ctx: _Ctx, path: str) -> Any:
    """The validated sizes of a homogeneous shape, as floats (box: [a, b, c]; cylinder: {radius,
    length}; sphere: {radius})."""
    if kind == "box":
        if not isinstance(params, (list, tuple)) or len(params) != 3:
            raise ctx.fail(f"{path}.box", f"expected a list of 3 edge lengths; found {_describe(params)}")
        return [_number(ctx, f"{path}.box[{k}]", v, positive=True) for k, v in enumerate(params)]
    keys = {"cylinder": ("radius", "length"), "sphere": ("radius",)}[kind]
    p = _check_keys(ctx, f"{path}.{kind}", params, keys)
    missing = [k for k in keys if k not in p]
    if missing and all(f"{path}.{kind}.{k}" in ctx.suggested for k in missing):
        raise _Reported(f"{path}.{kind}")
    if missing:
        raise ctx.fail(f"{path}.{kind}", f"expected {' and '.join(repr(k) for k in keys)}; "
                       f"missing {', '.join(missing)}")
    return {k: _number(ctx, f"{path}.{kind}.{k}", p[k], positive=True) for k in keys}


def shape_inertia(kind: str, size: Any, mass: float) -> np.ndarray:
    """Central principal inertia of a homogeneous shape of the given mass (body axes)."""
    if kind == "box":  # edges a, b, c along e1, e2, e3
        a, b, c = size
        return np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 12.0
    if kind == "cylinder":  # axis along e1
        r, length = size["radius"], size["length"]
        transverse = mass * (3 * r * r + length * length) / 12.0
        return np.diag([mass * r * r / 2.0, transverse, transverse])
    return np.eye(3) * 0.4 * mass * size["radius"] ** 2  # sphere


def check_physical_inertia(ctx: _Ctx, path: str, inertia: np.ndarray) -> None:
    """Refuse inertia matrices that no mass distribution has: symmetric, positive definite, triangle."""
    scale = float(np.max(np.abs(inertia)))
    if scale == 0.0:
        raise ctx.fail(path, "inertia is zero; expected a positive definite matrix")
    if np.max(np.abs(inertia - inertia.T)) > REL_TOL * scale:
        raise ctx.fail(path, "inertia matrix is not symmetric")
    moments = np.linalg.eigvalsh(inertia)
    if moments[0] <= REL_TOL * scale:
        raise ctx.fail(path, f"inertia is not positive definite (principal moments {_fmt(moments)})")
    if moments[0] < MIN_POSITIVE:
        raise ctx.fail(path, f"principal moments {_fmt(moments)} are below the limit of {MIN_POSITIVE:g}")
    if moments[0] + moments[1] < moments[2] * (1 - REL_TOL):
        raise ctx.fail(path, f"principal moments {_fmt(moments)} violate the triangle inequality "
                       "I1 + I2 >= I3 (no real mass distribution has them)")


def _fmt(values: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


# --------------------------------------------------------------------------------------------- sections
def _parse_body(ctx: _Ctx, path: str, raw: Any) -> BodyConfig:
    """One body; its name, mass, inertia (or shape) and normal are checked independently (every error
    recorded); a body with any error raises an already reported error."""
    raw = _check_keys(ctx, path, raw, BODY_KEYS)
    found = len(ctx.errors)
    name = ctx.attempt(_body_name, ctx, path, raw)
    mass = ctx.attempt(_body_mass, ctx, path, raw)
    inertia_shape = ctx.attempt(_body_inertia, ctx, path, raw, 1.0 if mass is None else mass)
    normal = None
    if "normal" in raw and inertia_shape is not None:
        normal = ctx.attempt(_body_normal, ctx, f"{path}.normal", raw["normal"], inertia_shape[0])
    if len(ctx.errors) > found or name is None or mass is None or inertia_shape is None:
        raise _Reported(path)
    inertia, shape = inertia_shape
    return BodyConfig(name=name, mass=mass, inertia=inertia, normal=normal, shape=shape)


def _body_name(ctx: _Ctx, path: str, raw: dict) -> str:
    if "name" not in raw:
        raise ctx.missing(f"{path}.name", "missing; every body needs a unique name")
    return _name(ctx, f"{path}.name", raw["name"])


def _body_mass(ctx: _Ctx, path: str, raw: dict) -> float:
    if "mass" not in raw:
        raise ctx.missing(f"{path}.mass", "missing; expected a number > 0")
    mass = _number(ctx, f"{path}.mass", raw["mass"], positive=True)
    if mass < MIN_POSITIVE:
        raise ctx.fail(f"{path}.mass", f"mass {mass:g} is below the limit of {MIN_POSITIVE:g}")
    return mass


def _body_inertia(ctx: _Ctx, path: str, raw: dict, mass: float) -> tuple[np.ndarray, dict | None]:
    """(central inertia, the shape it came from or None); ``mass`` only scales a shape's inertia (1
    when the body's own mass is invalid: the shape's sizes are checked all the same)."""
    has_inertia, has_shape = "inertia" in raw, "shape" in raw
    if has_inertia and has_shape:
        raise ctx.fail(path, "give either 'inertia' or 'shape', not both")
    if not (has_inertia or has_shape):
        raise ctx.missing(f"{path}.inertia", "missing; give 'inertia' (3 moments or a 3x3 matrix) or 'shape'")
    if has_inertia:
        value = raw["inertia"]
        ipath = f"{path}.inertia"
        if isinstance(value, (list, tuple)) and len(value) == 3 and all(
                isinstance(row, (list, tuple)) for row in value):
            inertia = np.array([_vector(ctx, f"{ipath}[{k}]", row) for k, row in enumerate(value)])
        elif isinstance(value, (list, tuple)) and len(value) == 3:
            inertia = np.diag(_vector(ctx, ipath, value))
        else:
            raise ctx.fail(ipath, f"expected 3 principal moments or a 3x3 matrix; found {_describe(value)}")
        check_physical_inertia(ctx, ipath, inertia)
        return 0.5 * (inertia + inertia.T), None
    spath = f"{path}.shape"
    value = raw["shape"]
    if not isinstance(value, dict) or len(value) != 1:
        raise ctx.fail(spath, f"expected one of {{box: [a, b, c]}}, {{cylinder: {{radius, length}}}}, "
                       f"{{sphere: {{radius}}}}; found {_describe(value)}")
    _check_keys(ctx, spath, value, SHAPE_KINDS)
    kind, params = next(iter(value.items()))
    if kind not in SHAPE_KINDS:
        raise _Reported(spath)
    size = parse_shape(kind, params, ctx, spath)
    inertia = shape_inertia(kind, size, mass)
    check_physical_inertia(ctx, spath, inertia)
    return inertia, {kind: size}


def _body_normal(ctx: _Ctx, path: str, value: Any, inertia: np.ndarray) -> np.ndarray:
    normal = _unit_vector(ctx, path, value)
    if not is_principal_axis(inertia, normal, tol=NORMAL_AXIS_TOL):
        raise ctx.fail(path, f"{_fmt(normal)} is not a principal axis of this body's inertia; "
                       "a plane normal must be one")
    return _nearest_principal_axis(inertia, normal)


def _nearest_principal_axis(inertia: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The principal axis nearest to the unit vector v (its projection onto the eigenspace it is closest
    to), so that a typed ``normal`` is exactly principal; v itself when it already is, to round-off."""
    best = max(eigenspaces(inertia), key=lambda space: float(np.linalg.norm(space.T @ v)))
    w = best @ (best.T @ v)
    w = w / np.linalg.norm(w)
    return v if np.max(np.abs(w - v)) <= NORMAL_SNAP_TOL else w


def _per_axis(ctx: _Ctx, path: str, raw: Any, count: int) -> tuple[float, ...]:
    if isinstance(raw, (list, tuple)):
        if len(raw) != count:
            raise ctx.fail(path, f"expected one number or a list of {count} (one per free axis); "
                           f"found {len(raw)} values")
        return tuple(_number(ctx, f"{path}[{k}]", v, nonneg=True) for k, v in enumerate(raw))
    return (_number(ctx, path, raw, nonneg=True),) * count


def _parse_joint(ctx: _Ctx, path: str, raw: Any, index: int, body_index: dict[str, int] | None
                 ) -> JointConfig:
    """One joint; its name, bodies (each), points, build and as-built keys are checked independently
    (every error recorded); ``body_index`` None: the bodies are invalid, the joint's body names are not
    checked.  A joint with any error raises an already reported error."""
    raw = _check_keys(ctx, path, raw, JOINT_KEYS)
    found = len(ctx.errors)
    name = ctx.attempt(_name, ctx, f"{path}.name", raw["name"]) if "name" in raw else f"j{index + 1}"
    ids = ctx.attempt(_joint_bodies, ctx, path, raw.get("bodies"), body_index)
    points = raw.get("points")
    if not isinstance(points, (list, tuple)) or len(points) != 2:
        ctx.errors.append(ctx.fail(f"{path}.points", "expected two points [[x, y, z], [x, y, z]] (one per "
                                   f"body, in its axes from its CM); found {_describe(points)}"))
        points = ()
    pts = tuple(ctx.attempt(_vector, ctx, f"{path}.points[{k}]", p) for k, p in enumerate(points))
    build = ctx.attempt(_parse_build, ctx, path, raw)
    as_built = None
    if build is not None:
        from nbody_eq.config_as_built import parse_as_built  # the as-built keys (issue 20), own module

        jtype, axes, stiffness, _ = build
        as_built = ctx.attempt(parse_as_built, ctx, path, raw, jtype, axes, stiffness, "stiffness" in raw)
    if len(ctx.errors) > found or len(pts) != 2 or any(x is None for x in (name, ids, build, as_built, *pts)):
        raise _Reported(path)
    jtype, axes, stiffness, damping = build
    built, rest = as_built
    return JointConfig(name=name, bodies=ids, points=pts, type=jtype, axes=axes, stiffness=stiffness,
                       damping=damping, built=built, rest=rest)


def _joint_bodies(ctx: _Ctx, path: str, pair: Any, body_index: dict[str, int] | None) -> tuple[int, int]:
    """The indices of the two bodies a joint couples (each name checked)."""
    if not isinstance(pair, (list, tuple)) or len(pair) != 2:
        raise ctx.fail(f"{path}.bodies", f"expected a list of two body names; found {_describe(pair)}")
    ids = [ctx.attempt(_body_id, ctx, f"{path}.bodies[{k}]", body, body_index) for k, body in enumerate(pair)]
    if any(i is None for i in ids):
        raise _Reported(f"{path}.bodies")
    if ids[0] == ids[1]:
        raise ctx.fail(f"{path}.bodies", f"a joint must couple two different bodies; found '{pair[0]}' twice")
    return ids[0], ids[1]


def _body_id(ctx: _Ctx, path: str, body: Any, body_index: dict[str, int] | None) -> int:
    bname = _name(ctx, path, body)
    if body_index is None:
        raise _Reported(path)  # the bodies themselves are invalid (reported): nothing to look it up in
    if bname not in body_index:
        close = difflib.get_close_matches(bname, list(body_index), n=1)
        hint = f"did you mean '{close[0]}'? " if close else ""
        known = ", ".join(f"'{b}'" for b in body_index)
        raise ctx.fail(path, f"unknown body '{bname}' ({hint}the bodies are {known})")
    return body_index[bname]


JointBuild = tuple[str, tuple[np.ndarray, ...], tuple[float, ...], tuple[float, ...]]
"""How a joint is built: type, free axes (unit vectors), stiffness and damping per free axis."""


def _parse_build(ctx: _Ctx, path: str, raw: dict) -> JointBuild:
    """A joint's ``type``, ``axis``/``axes``, ``stiffness`` and ``damping``: the one check of how a joint
    is built, for joints in a file and for ``stability --joint`` alike."""
    jtype = raw.get("type", "ball")
    if not isinstance(jtype, str) or jtype not in JOINT_TYPES:
        raise ctx.fail(f"{path}.type", f"expected one of {', '.join(JOINT_TYPES)}; found {_describe(jtype)}")
    axes: tuple[np.ndarray, ...] = ()
    if jtype == "hinge":
        if "axes" in raw or "axis" not in raw:
            raise ctx.fail(f"{path}.axis", "a hinge needs 'axis' (its free axis, in the first body's axes)")
        axes = (_unit_vector(ctx, f"{path}.axis", raw["axis"]),)
    elif jtype == "universal":
        value = raw.get("axes")
        if "axis" in raw or not isinstance(value, (list, tuple)) or len(value) != 2:
            raise ctx.fail(f"{path}.axes", "a universal joint needs 'axes': two directions, the first fixed "
                           "in the first body, the second in the second")
        axes = tuple(_unit_vector(ctx, f"{path}.axes[{k}]", v) for k, v in enumerate(value))
    elif "axis" in raw or "axes" in raw:
        key = "axis" if "axis" in raw else "axes"
        raise ctx.fail(f"{path}.{key}", "a ball joint has no axes; set type: hinge or universal")
    count = JOINT_TYPES[jtype].free
    stiffness = _per_axis(ctx, f"{path}.stiffness", raw.get("stiffness", 0.0), count)
    damping = _per_axis(ctx, f"{path}.damping", raw.get("damping", 0.0), count)
    return jtype, axes, stiffness, damping


JOINT_SPEC = ("NAME=TYPE[,axis=X:Y:Z | ,axes=X:Y:Z/X:Y:Z][,k=K[:K...]][,c=C[:C...]]; TYPE ball, hinge or "
              "universal; hinge axis in the first body's axes, universal axes: first in the first body, "
              "second in the second; k (stiffness), c (damping) one value or one per free axis")
_SPEC_KEYS = {"axis": "axis", "axes": "axes", "k": "stiffness", "c": "damping"}


def parse_joint_spec(spec: str, names: list[str] | tuple[str, ...]) -> tuple[int, JointBuild]:
    """``NAME=hinge,axis=0:0:1,k=2,c=0.1`` (``stability --joint``) -> (index of joint NAME in ``names``,
    how it is built), checked exactly as a joint in a file is (:func:`_parse_build`)."""
    from nbody_eq.errors import UsageError

    name, sep, rest = spec.partition("=")
    if not sep or not rest:
        raise UsageError(f"--joint {spec!r}: expected {JOINT_SPEC}")
    if name not in names:
        raise UsageError(f"--joint: unknown joint '{name}' (joints: {', '.join(names) or 'none'})")
    jtype, *parts = rest.split(",")
    raw: dict[str, Any] = {"type": jtype.strip()}
    for part in parts:
        key, eq, value = (x.strip() for x in part.partition("="))
        if not eq or key not in _SPEC_KEYS or _SPEC_KEYS[key] in raw:
            raise UsageError(f"--joint {spec!r}: bad or repeated field {part!r}; expected {JOINT_SPEC}")
        if key == "axis":
            raw["axis"] = value.split(":")
        elif key == "axes":
            raw["axes"] = [a.split(":") for a in value.split("/")]
        else:
            values = value.split(":")
            raw[_SPEC_KEYS[key]] = values[0] if len(values) == 1 else values
    return names.index(name), _parse_build(_Ctx(f"--joint {spec!r}"), name, raw)


def _check_joint_count(ctx: _Ctx, n: int, count: int) -> None:
    if count != n - 1:
        raise ctx.fail("joints", f"a tree of {n} bodies needs exactly {n - 1} joints; found {count}")


def _check_tree(ctx: _Ctx, n: int, joints: list[JointConfig], names: list[str]) -> None:
    _check_joint_count(ctx, n, len(joints))
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, joint in enumerate(joints):
        i, k = (root(b) for b in joint.bodies)
        if i == k:
            first, second = (names[b] for b in joint.bodies)
            raise ctx.fail(f"joints[{a}]", f"joint '{joint.name}' closes a loop between '{first}' and "
                           f"'{second}'; the joints must form a tree")
        parent[i] = k
    # n - 1 edges without a cycle on n vertices is connected; nothing more to check.


def _parse_orbit(ctx: _Ctx, raw: Any) -> float:
    raw = _check_keys(ctx, "orbit", raw, ORBIT_KEYS)
    given = [k for k in ("period", "mean_motion", "radius") if k in raw]
    if not given and any(f"orbit.{k}" in ctx.suggested for k in ("period", "mean_motion", "radius")):
        raise _Reported("orbit")  # a misspelt 'period' (or other) was reported as such
    if len(given) != 1:
        raise ctx.fail("orbit", "give exactly one of 'period' (s), 'mean_motion' (rad/s) or 'radius' (m)")
    if "mu" in raw and given[0] != "radius":
        raise ctx.fail("orbit.mu", "'mu' is only used with 'radius'")
    key = given[0]
    value = _number(ctx, f"orbit.{key}", raw[key], positive=True)
    if key == "period":
        omega = 2 * math.pi / value
    elif key == "mean_motion":
        omega = value
    else:
        mu = _number(ctx, "orbit.mu", raw["mu"], positive=True) if "mu" in raw else EARTH_MU
        cube = value**3
        if not (math.isfinite(cube) and cube > 0):
            raise ctx.fail("orbit.radius", f"radius {value:g} cubed is not a positive finite number "
                           f"({cube!r})")
        omega = math.sqrt(mu / cube) if math.isfinite(mu / cube) else math.inf
    if not (math.isfinite(omega) and MIN_MEAN_MOTION <= omega <= MAX_MEAN_MOTION):
        raise ctx.fail(f"orbit.{key}", f"gives a mean motion ω0 = {omega:.3g} rad/s, outside the range "
                       f"[{MIN_MEAN_MOTION:g}, {MAX_MEAN_MOTION:g}]")
    return omega


def parse_config(data: Any, source: str = "<string>", positions: dict[str, tuple[Any, Any]] | None = None
                 ) -> SystemConfig:
    """Validate an already-loaded YAML document; every error in it is reported at once (up to
    MAX_CONFIG_ERRORS, sorted by position), placed by ``positions`` (field path -> the marks of its key
    and value, from :func:`parse_yaml`) when given."""
    ctx = _Ctx(source, positions)
    if not isinstance(data, dict):
        found = "an empty document" if data is None else type(data).__name__
        raise ctx.fail("", f"expected a YAML mapping with keys {', '.join(TOP_KEYS)}; found {found}")
    _check_keys(ctx, "", data, TOP_KEYS)
    name = ctx.attempt(_name, ctx, "name", data["name"]) if "name" in data else Path(source).stem
    bodies = ctx.attempt(_parse_bodies, ctx, data.get("bodies"))
    raw_joints = data.get("joints", [])
    if raw_joints is None:
        raw_joints = []
    joints = None
    if not isinstance(raw_joints, list):
        ctx.errors.append(ctx.fail("joints", f"expected a list of joints; found {_describe(raw_joints)}"))
    else:
        joints = ctx.attempt(_parse_joints, ctx, raw_joints, _body_names(data.get("bodies")))
    if bodies is not None and joints is not None:
        ctx.attempt(_check_tree, ctx, len(bodies), joints, [b.name for b in bodies])
    elif _body_names(data.get("bodies")) is not None and isinstance(raw_joints, list):
        ctx.attempt(_check_joint_count, ctx, len(data["bodies"]), len(raw_joints))
    mean_motion = ctx.attempt(_parse_orbit, ctx, data["orbit"]) if data.get("orbit") is not None else None
    ctx.raise_errors()
    return SystemConfig(name=name, bodies=tuple(bodies), joints=tuple(joints), mean_motion=mean_motion,
                        source=source)


def _parse_bodies(ctx: _Ctx, raw_bodies: Any) -> list[BodyConfig]:
    """Every body (each checked, every error recorded) and their names unique."""
    if not isinstance(raw_bodies, list) or not raw_bodies:
        raise ctx.fail("bodies", f"expected a non-empty list of bodies; found {_describe(raw_bodies)}")
    if len(raw_bodies) > MAX_BODIES:
        raise ctx.fail("bodies", f"{len(raw_bodies)} bodies is more than the limit of {MAX_BODIES}")
    bodies = [ctx.attempt(_parse_body, ctx, f"bodies[{i}]", b) for i, b in enumerate(raw_bodies)]
    index: dict[str, int] = {}
    for i, body in enumerate(bodies):
        if body is not None and body.name in index:
            ctx.errors.append(ctx.fail(f"bodies[{i}].name", f"duplicate body name '{body.name}'"))
        elif body is not None:
            index[body.name] = i
    if any(b is None for b in bodies) or len(index) < len(bodies):
        raise _Reported("bodies")
    return bodies


def _body_names(raw_bodies: Any) -> dict[str, int] | None:
    """The index of each body by name, for the joints, from the bodies as written (a body with another
    error still has its name), or None when the bodies are not a list of named bodies."""
    if not isinstance(raw_bodies, list) or not raw_bodies or len(raw_bodies) > MAX_BODIES:
        return None
    index: dict[str, int] = {}
    for i, raw in enumerate(raw_bodies):
        name = raw.get("name") if isinstance(raw, dict) else None
        if isinstance(name, bool) or not isinstance(name, (str, int)) or str(name).strip() == "":
            return None
        index.setdefault(str(name), i)
    return index


def _parse_joints(ctx: _Ctx, raw_joints: list, body_index: dict[str, int] | None) -> list[JointConfig]:
    """Every joint (each checked, every error recorded) and their names unique."""
    joints = [ctx.attempt(_parse_joint, ctx, f"joints[{a}]", j, a, body_index)
              for a, j in enumerate(raw_joints)]
    seen: dict[str, int] = {}
    for a, joint in enumerate(joints):
        if joint is not None and joint.name in seen:
            ctx.errors.append(ctx.fail(f"joints[{a}].name", f"duplicate joint name '{joint.name}'"))
        elif joint is not None:
            seen[joint.name] = a
    if any(j is None for j in joints) or len(seen) < len(joints):
        raise _Reported("joints")
    return joints


def read_config_text(path: str | Path) -> str:
    """The text of a configuration file, read safely (:func:`read_bounded_text`, at most
    MAX_FILE_BYTES)."""
    return read_bounded_text(path, limit=MAX_FILE_BYTES, what="YAML file")


def read_bounded_text(path: str | Path, *, limit: int, what: str) -> str:
    """The UTF-8 text of the file at ``path``, read safely (:func:`read_bounded_bytes`)."""
    data = read_bounded_bytes(path, limit=limit, what=what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not UTF-8 text (byte {exc.start}: {exc.reason})", file=str(path)) from None


def read_bounded_bytes(path: str | Path, *, limit: int, what: str) -> bytes:
    """The bytes of the file at ``path`` (``what`` it should be, for the messages: "YAML file",
    "JSON document"), read safely: only regular files (a FIFO, a device, a socket is refused without
    blocking on it), at most ``limit`` bytes (counted in bytes actually read: a file whose size the
    system reports as 0, like /dev/zero, cannot make it read more; a bigger one, sparse or not, is
    refused from its reported size before anything is read).  Every refusal is a ConfigError naming
    the file."""
    source = str(path)
    ctx = _Ctx(source)
    try:
        info = os.stat(source)
    except FileNotFoundError:
        raise ctx.fail("", "no such file") from None
    except OSError as exc:
        raise ctx.fail("", f"cannot read file ({exc.__class__.__name__}: {exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise ctx.fail("", f"is a directory, expected a {what}")
    if not stat.S_ISREG(info.st_mode):
        mode = info.st_mode
        kind = ("a FIFO" if stat.S_ISFIFO(mode) else "a character device" if stat.S_ISCHR(mode)
                else "a block device" if stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode)
                else "not a regular file")
        raise ctx.fail("", f"is {kind}, expected a regular {what}")
    if info.st_size > limit:
        raise ctx.fail("", f"file is {info.st_size} bytes, more than the limit of {limit}")
    try:  # O_NONBLOCK: should the path have become a FIFO since the stat, opening it does not block
        fd = os.open(source, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise ctx.fail("", f"cannot read file ({exc.__class__.__name__}: {exc.strerror or exc})") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise ctx.fail("", f"is not a regular file, expected a {what}")
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(1 << 16, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except OSError as exc:
        raise ctx.fail("", f"cannot read file ({exc.__class__.__name__}: {exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if total > limit:
        raise ctx.fail("", f"file is more than the limit of {limit} bytes")
    return b"".join(chunks)


def load_config(path: str | Path) -> SystemConfig:
    """Read and validate a configuration file (:func:`read_config_text`, :func:`parse_yaml`)."""
    return parse_yaml(read_config_text(path), str(path))


def _unique_key_loader():
    """yaml.SafeLoader, except that

    - a mapping with a repeated key is an error (not 'last one wins'); merge keys (``<<: *anchor``) are
      accepted, and a key given explicitly overrides a merged one, as YAML specifies;
    - a document whose node graph, with every alias expanded, has more than MAX_YAML_NODES nodes is
      refused before anything is constructed (alias bombs)."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def compose_document(self):
            node = super().compose_document()
            _check_expanded_size(node, yaml)
            return node

        def construct_mapping(self, node, deep=False):
            if isinstance(node, yaml.MappingNode):
                seen = set()
                for key_node, _ in node.value:
                    if key_node.tag == "tag:yaml.org,2002:merge":
                        continue
                    key = self.construct_object(key_node, deep=True)
                    try:
                        duplicate = key in seen
                    except TypeError:  # an unhashable key: let the safe constructor refuse it
                        break
                    if duplicate:
                        raise yaml.constructor.ConstructorError(
                            None, None, f"duplicate key {_describe(key)}", key_node.start_mark)
                    seen.add(key)
            return super().construct_mapping(node, deep=deep)

    return UniqueKeyLoader


def _check_expanded_size(root: Any, yaml: Any) -> None:
    """Raise yaml.YAMLError when the node graph under ``root``, aliases expanded, exceeds MAX_YAML_NODES
    nodes (counted on the shared graph with memoisation: linear in its real size)."""
    if root is None:
        return
    size: dict[int, int] = {}
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if key in size and not done:
            continue
        children = []
        if isinstance(node, yaml.SequenceNode):
            children = list(node.value)
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        if not done:
            size[key] = -1  # in progress (YAML graphs from aliases are acyclic)
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in size)
            continue
        total = 1 + sum(max(size.get(id(c), 1), 1) for c in children)
        size[key] = total
        if total > MAX_YAML_NODES:
            raise yaml.YAMLError(f"the document expands to more than {MAX_YAML_NODES} YAML nodes "
                                 "(aliases expanded); refusing it")


_PLAIN_YAML = (  # PyYAML's problem (a fragment of it) -> the same in plain words
    ("found character '\\t' that cannot start", "a tab character: YAML indents with spaces only"),
    ("that cannot start any token", "{char}: this character cannot begin a value here (YAML indents with "
                                    "spaces only, and a value beginning with '@', '`' or '%' needs quotes)"),
    ("mapping values are not allowed here", "a ':' where no 'key: value' can begin (a value that "
                                            "contains ': ' needs quotes, or the line is indented too far)"),
    ("could not find expected ':'", "a line without ':' inside a mapping (expected 'key: value')"),
    ("did not find expected key", "the indentation does not match the lines above (or a '- ' item "
                                  "is mixed into a mapping)"),
    ("expected <block end>", "the indentation does not match the lines above"),
    ("',' or ']'", "a '[' list is not closed by ']' (or an item lacks its ',')"),
    ("',' or '}'", "a '{' mapping is not closed by '}' (or an item lacks its ',')"),
    ("found unexpected end of stream", "the file ends inside a quoted text or a bracket (not closed)"),
    ("found unknown escape character", "an unknown escape sequence (\\…) inside double quotes"),
    ("found undefined alias", "an alias '*name' with no anchor '&name' before it"),
    ("found duplicate anchor", "the same anchor '&name' is defined twice"),
    ("expected alphabetic or numeric character", "an anchor or alias ('&' or '*') without a name"),
    ("found a tab character", "a tab character: YAML indents with spaces only"),
)


def _plain_yaml_problem(problem: str) -> str:
    """PyYAML's description of a syntax error in plain words (its own words when they are plain)."""
    for fragment, words in _PLAIN_YAML:
        if fragment in problem:
            char = re.search(r"found character (.+?) that", problem)
            return words.replace("{char}", f"a {char.group(1)} character" if char else "a character")
    return problem


def _yaml_error_parts(exc: Exception, text: str) -> tuple[int | None, int | None, str]:
    """(line, column, problem in plain words) of any YAML error, ReaderError included (which has a
    position and no mark)."""
    import yaml

    if isinstance(exc, yaml.reader.ReaderError):
        pos = int(getattr(exc, "position", 0))
        line = text.count("\n", 0, pos) + 1
        column = pos - (text.rfind("\n", 0, pos) + 1) + 1
        char = exc.character
        what = f"#x{char:04x}" if isinstance(char, int) else repr(char)
        return line, column, f"unacceptable character {what} ({exc.reason})"
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or (str(exc) if type(exc) is yaml.YAMLError else None) \
        or exc.__class__.__name__
    if mark is None:
        return None, None, problem
    line, column = mark.line + 1, mark.column + 1
    lines = text.splitlines()
    if lines and line > len(lines):  # at the end of the text: just after its last character
        line, column = len(lines), len(lines[-1]) + 1
    return line, column, _plain_yaml_problem(problem)


EXCERPT_WIDTH = 100  # characters of a source line shown under a YAML syntax error at most


def source_excerpt(text: str, line: int, column: int) -> tuple[str, ...]:
    """The ``line`` of ``text`` (from 1) and a caret under ``column`` (from 1), ruff-style; tabs and
    other control characters shown as spaces so that the caret stays under its character."""
    lines = text.splitlines()
    if not 1 <= line <= len(lines):
        return ()
    source = "".join(ch if ch.isprintable() else " " for ch in lines[line - 1])
    start = max(0, column - EXCERPT_WIDTH // 2) if len(source) > EXCERPT_WIDTH else 0
    shown = source[start:start + EXCERPT_WIDTH]
    gutter = " " * len(str(line))
    return (f" {line} | {shown}", f" {gutter} | {' ' * (column - 1 - start)}^")


def _node_positions(root: Any) -> dict[str, tuple[Any, Any]]:
    """Field path (``bodies[0].mass``) -> (mark of its key or None, mark of its value) for every node
    under ``root`` (merge keys resolved as YAML does: a key given explicitly wins over a merged one)."""
    from collections import deque

    import yaml

    def pairs(node: Any, depth: int = 0) -> list[tuple[Any, Any]]:
        """A mapping's (key, value) nodes: its own first, then those it merges (``<<: *anchor``)."""
        own, merged = [], []
        for key, value in node.value:
            if key.tag != "tag:yaml.org,2002:merge":
                own.append((key, value))
            elif depth < MAX_MERGE_DEPTH:
                sources = value.value if isinstance(value, yaml.SequenceNode) else [value]
                merged += [p for m in sources if isinstance(m, yaml.MappingNode) for p in pairs(m, depth + 1)]
        return own + merged

    positions: dict[str, tuple[Any, Any]] = {}
    queue = deque([("", None, root)] if root is not None else [])
    while queue and len(positions) <= MAX_YAML_NODES:  # (a recursive alias makes the graph cyclic)
        path, key_node, node = queue.popleft()
        if path in positions:  # a merged key that the mapping gives itself
            continue
        positions[path] = (None if key_node is None else key_node.start_mark, node.start_mark)
        if isinstance(node, yaml.SequenceNode):
            queue.extend((f"{path}[{k}]", None, child) for k, child in enumerate(node.value))
        elif isinstance(node, yaml.MappingNode):
            queue.extend((f"{path}.{key.value}" if path else str(key.value), key, value)
                         for key, value in pairs(node) if isinstance(key, yaml.ScalarNode))
    return positions


MAX_MERGE_DEPTH = 32  # merge keys followed this deep at most when placing fields (YAML allows chains)


def parse_yaml(text: str, source: str = "<string>") -> SystemConfig:
    """Parse YAML text (a safe loader only) and validate it; every error is placed at its line and
    column."""
    import yaml

    ctx = _Ctx(source)
    if len(text) > MAX_FILE_BYTES:
        raise ctx.fail("", f"text is more than the limit of {MAX_FILE_BYTES} characters")
    loader = None
    try:
        loader = _unique_key_loader()(text)  # a SafeLoader that refuses duplicate keys
        root = loader.get_single_node()
        data = loader.construct_document(root) if root is not None else None
    except yaml.YAMLError as exc:
        line, column, problem = _yaml_error_parts(exc, text)
        excerpt = source_excerpt(text, line, column) if line is not None else ()
        raise ConfigError(f"malformed YAML: {problem}", file=source, line=line, column=column,
                          excerpt=excerpt) from None
    except (RecursionError, MemoryError) as exc:
        raise ctx.fail("", f"malformed YAML: nested too deeply ({exc.__class__.__name__})") from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of more than 4300 digits
        detail = f"{exc.__class__.__name__}: {str(exc)[:80]}"
        if "integer string conversion" in str(exc):
            detail = "an integer literal with more digits than Python converts (4300)"
        raise ctx.fail("", f"malformed YAML ({detail})") from None
    finally:
        if loader is not None:
            loader.dispose()
    return parse_config(data, source, _node_positions(root) if data is not None else None)


def plausibility_warnings(cfg: SystemConfig) -> list[str]:
    """Physics-plausibility checks that do not make a file invalid but usually mean a mistake."""
    warnings = []
    for a, joint in enumerate(cfg.joints):
        for k, body_index in enumerate(joint.bodies):
            body = cfg.bodies[body_index]
            point = joint.points[k]
            where = f"joints[{a}].points[{k}]"
            if body.shape:
                kind, params = next(iter(body.shape.items()))
                if kind == "box":
                    outside = np.any(np.abs(point) > 0.5 * np.asarray(params, float) * 1.01)
                elif kind == "cylinder":
                    outside = (abs(point[0]) > 0.505 * params["length"]
                               or np.hypot(point[1], point[2]) > 1.01 * params["radius"])
                else:
                    outside = np.linalg.norm(point) > 1.01 * params["radius"]
                if outside:
                    size = _fmt(params) if kind == "box" else \
                        ", ".join(f"{k} {v:.6g}" for k, v in params.items())
                    warnings.append(f"{cfg.source}: {where}: joint point {_fmt(point)} lies outside body "
                                    f"'{body.name}''s {kind} ({size}, centred on its CM)")
            else:
                gyration = math.sqrt(float(np.max(np.linalg.eigvalsh(body.inertia))) / body.mass)
                if np.linalg.norm(point) > 20 * gyration:
                    warnings.append(f"{cfg.source}: {where}: joint point is {np.linalg.norm(point):.3g} from "
                                    f"the CM of '{body.name}', over 20 radii of gyration (units?)")
    for a, joint in enumerate(cfg.joints):
        if joint.type == "universal" and np.linalg.norm(np.cross(*joint.axes)) < GIMBAL_LOCK_RTOL:
            first, second = (cfg.bodies[k].name for k in joint.bodies)
            warnings.append(f"{cfg.source}: joints[{a}].axes: the universal joint '{joint.name}' has the "
                            f"same axis in '{first}' and '{second}' axes: it is in gimbal lock wherever the "
                            "two bodies are aligned, and those equilibria get the verdict 'undetermined'")
    masses = [b.mass for b in cfg.bodies]
    if max(masses) > 1e9 * min(masses):
        warnings.append(f"{cfg.source}: bodies: masses span more than 9 orders of magnitude (units?)")
    return warnings
