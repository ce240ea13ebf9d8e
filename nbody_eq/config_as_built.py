"""The joint keys of the mechanism as built (issue 20, docs/config.md "As built"): ``built`` and ``rest``.

``built``: a 3×3 rotation C whose columns are the second body's axes e1, e2, e3 in the first body's
axes at joint angle 0, or ``{axis: [x, y, z], angle: deg}`` for C = Rot(axis, angle).  ``rest``: the
joint angle(s) in degrees at which the joint's springs are unloaded (default 0).  Every rule is checked
here, before any work; a joint without ``built`` keeps the meaning it always had.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from nbody_eq.model.joints import FREE_AXES
from nbody_eq.model.so3 import rodrigues
from nbody_eq.tolerances import PERPENDICULAR_TOL, ROTATION_TOL

if TYPE_CHECKING:
    from nbody_eq.config import _Ctx



def parse_as_built(ctx: _Ctx, path: str, raw: dict, jtype: str, axes: tuple[np.ndarray, ...],
                   stiffness: tuple[float, ...], stiffness_given: bool
                   ) -> tuple[np.ndarray | None, tuple[float, ...]]:
    """(C, rest in radians) of one joint, or (None, ()) when it has no ``built``; refuses every bad
    input with the field path ``joints[k].built`` / ``joints[k].rest`` (``built`` and ``rest`` checked
    independently: the errors of both are recorded)."""
    from nbody_eq.config import _Reported

    if "built" not in raw:
        if "rest" in raw:
            raise ctx.fail(f"{path}.rest", "has no effect without 'built': a joint not built is relaxed at "
                           "every equilibrium (give 'built', the relative attitude at joint angle 0)")
        return None, ()
    C = ctx.attempt(_built, ctx, f"{path}.built", raw["built"], jtype, axes)
    rest = ctx.attempt(_checked_rest, ctx, f"{path}.rest", raw, jtype, stiffness, stiffness_given)
    if C is None or rest is None:
        raise _Reported(path)
    return C, rest


def _built(ctx: _Ctx, path: str, value: Any, jtype: str, axes: tuple[np.ndarray, ...]) -> np.ndarray:
    """The rotation ``built``, a universal joint's axes perpendicular in it."""
    C = _rotation(ctx, path, value)
    if jtype == "universal":
        a, b = axes
        dot = float(a @ (C @ b))
        if abs(dot) > PERPENDICULAR_TOL:
            raise ctx.fail(path, f"a universal joint's axes must be perpendicular as built: "
                           f"axes[0] . (built axes[1]) = {dot:.3g}, expected 0")
    return C


def _checked_rest(ctx: _Ctx, path: str, raw: dict, jtype: str, stiffness: tuple[float, ...],
                  stiffness_given: bool) -> tuple[float, ...]:
    """The angles ``rest`` (radians), each with a spring that it preloads."""
    if jtype == "ball" and "rest" in raw:
        raise ctx.fail(path, "a ball joint's spring is unloaded at 'built' itself (energy "
                       "½ k |φ|², φ the rotation vector of C^T Q); give the unloaded attitude as 'built'")
    rest = _rest(ctx, path, raw.get("rest", 0.0), FREE_AXES[jtype])
    k = np.broadcast_to(np.asarray(stiffness, float), (FREE_AXES[jtype],))
    if "rest" in raw and not np.any(k > 0):
        why = "no 'stiffness' is given" if not stiffness_given else "its stiffness is 0"
        raise ctx.fail(path, f"has no effect: {why}, so no spring is preloaded (give 'stiffness' "
                       "> 0, or leave 'rest' out)")
    for s, (angle, ks) in enumerate(zip(rest, k, strict=True)):
        if angle != 0.0 and ks == 0.0:
            raise ctx.fail(path, f"angle {s + 1} ({math.degrees(angle):g} deg) has no effect: "
                           f"the stiffness of that axis is 0")
    return rest


def _rotation(ctx: _Ctx, path: str, value: Any) -> np.ndarray:
    """A proper rotation matrix from a 3×3 matrix (checked to ROTATION_TOL, then made exactly
    orthonormal) or from ``{axis, angle}`` (degrees)."""
    from nbody_eq.config import _check_keys, _describe, _number, _Reported, _unit_vector, _vector

    if isinstance(value, dict):
        spec = _check_keys(ctx, path, value, ("axis", "angle"))
        missing = [key for key in ("axis", "angle") if key not in spec]
        if missing and all(f"{path}.{key}" in ctx.suggested for key in missing):
            raise _Reported(path)  # misspelt, and reported as such
        if missing:
            raise ctx.fail(path, "expected {axis: [x, y, z], angle: degrees}; missing " + ", ".join(missing))
        axis = _unit_vector(ctx, f"{path}.axis", spec["axis"])
        return rodrigues(axis, math.radians(_number(ctx, f"{path}.angle", spec["angle"])))
    if not (isinstance(value, (list, tuple)) and len(value) == 3
            and all(isinstance(row, (list, tuple)) for row in value)):
        raise ctx.fail(path, "expected a 3x3 rotation matrix (columns: the second body's e1, e2, e3 in the "
                       f"first body's axes) or {{axis, angle}}; found {_describe(value)}")
    C = np.array([_vector(ctx, f"{path}[{k}]", row) for k, row in enumerate(value)])
    error = float(np.max(np.abs(C.T @ C - np.eye(3))))
    if error > ROTATION_TOL:
        raise ctx.fail(path, f"not a rotation: its columns are not orthonormal (|C^T C - E| = {error:.3g}, "
                       f"expected <= {ROTATION_TOL:g})")
    det = float(np.linalg.det(C))
    if abs(det - 1.0) > ROTATION_TOL:
        raise ctx.fail(path, f"not a rotation: det = {det:.6g}, expected +1 (a reflection turns a "
                       "right-handed body frame into a left-handed one)")
    U, _, Vt = np.linalg.svd(C)  # the nearest rotation: exact to round-off
    return U @ Vt


def _rest(ctx: _Ctx, path: str, value: Any, count: int) -> tuple[float, ...]:
    """``count`` angles in degrees (one number is enough for one angle) -> radians."""
    from nbody_eq.config import _describe, _number

    if isinstance(value, (list, tuple)):
        if len(value) != count:
            raise ctx.fail(path, f"expected {count} angle(s) in degrees (one per joint angle); "
                           f"found {len(value)} values")
        degrees = [_number(ctx, f"{path}[{k}]", v) for k, v in enumerate(value)]
    elif count == 1 or value == 0.0:
        degrees = [_number(ctx, path, value)] * count
    else:
        raise ctx.fail(path, f"expected a list of {count} angles in degrees (one per joint angle); "
                       f"found {_describe(value)}")
    return tuple(math.radians(d) for d in degrees)
