"""The solid of a body with a ``shape`` (box, cylinder, sphere), in body axes with its centre at the CM
(the shapes are homogeneous), as the interference tests need it.

Conventions as in the configuration (``config.shape_inertia``): a box's edges a, b, c lie along e1,
e2, e3; a cylinder's axis is e1.  A cylinder is also offered as its *inscribed* regular prism
(:data:`PRISM_SIDES` sides), a convex polytope inside it: an overlap of that prism is an overlap of the
cylinder, while overlaps shallower than 1 − cos(π / PRISM_SIDES) of the radius may be missed.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property
from typing import Any

import numpy as np

PRISM_SIDES = 32  # sides of the prism inscribed in a cylinder: misses overlaps < 0.5 % of the radius


class ShapeKind(StrEnum):
    """The homogeneous solids a body may be given."""

    BOX = "box"
    CYLINDER = "cylinder"
    SPHERE = "sphere"


@dataclass(frozen=True)
class Shape:
    """A solid in body axes, centred on the CM.  ``half`` holds the half-sizes along e1, e2, e3: a box's
    half edges; a cylinder's (half length, radius, radius); a sphere's (radius, radius, radius)."""

    kind: ShapeKind
    half: tuple[float, float, float]

    @classmethod
    def from_config(cls, shape: dict[str, Any] | None) -> Shape | None:
        """A shape from the configuration.

        Parameters
        ----------
        shape : dict or None
            ``{box: [a, b, c]}``, ``{cylinder: {radius, length}}`` or ``{sphere: {radius}}``.

        Returns
        -------
        Shape or None
            The solid (None stays None).
        """
        if not shape:
            return None
        kind, size = next(iter(shape.items()))
        kind = ShapeKind(kind)
        if kind is ShapeKind.BOX:
            a, b, c = (0.5 * float(x) for x in size)
            return cls(kind, (a, b, c))
        r = float(size["radius"])
        if kind is ShapeKind.CYLINDER:
            return cls(kind, (0.5 * float(size["length"]), r, r))
        return cls(kind, (r, r, r))

    @property
    def radius(self) -> float:
        """A cylinder's or a sphere's radius."""
        return self.half[1]

    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest ball about the centre that holds the solid."""
        if self.kind is ShapeKind.SPHERE:
            return self.half[0]
        if self.kind is ShapeKind.CYLINDER:
            return float(np.hypot(self.half[0], self.half[1]))
        return float(np.linalg.norm(self.half))

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether points lie inside the solid shrunk by ``margin`` (exact).

        Parameters
        ----------
        points : numpy.ndarray
            (..., 3) in body axes, from the centre.
        margin : float
            How much the solid is shrunk.

        Returns
        -------
        numpy.ndarray
            (...,) boolean.
        """
        p = np.asarray(points, float)
        h = np.asarray(self.half)
        if self.kind is ShapeKind.BOX:
            return np.all(np.abs(p) <= h - margin, axis=-1)
        if self.kind is ShapeKind.CYLINDER:
            return (np.abs(p[..., 0]) <= h[0] - margin) & (np.hypot(p[..., 1], p[..., 2]) <= h[1] - margin)
        return np.linalg.norm(p, axis=-1) <= h[0] - margin

    def depth(self, points: np.ndarray) -> np.ndarray:
        """Distance from points inside to the surface — for tests and diagnostics.

        Parameters
        ----------
        points : numpy.ndarray
            (..., 3) in body axes, from the centre.

        Returns
        -------
        numpy.ndarray
            (...,); negative outside: minus the distance for a sphere or a cylinder's side, a lower
            bound of it otherwise.
        """
        p = np.asarray(points, float)
        h = np.asarray(self.half)
        if self.kind is ShapeKind.BOX:
            return np.min(h - np.abs(p), axis=-1)
        if self.kind is ShapeKind.CYLINDER:
            return np.minimum(h[0] - np.abs(p[..., 0]), h[1] - np.hypot(p[..., 1], p[..., 2]))
        return h[0] - np.linalg.norm(p, axis=-1)

    @cached_property
    def polytope(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(vertices (V, 3), face normals (F, 3), edge directions (E, 3)) of the box, or of the prism
        inscribed in the cylinder; opposite faces and parallel edges listed once.  Not for spheres."""
        h = np.asarray(self.half)
        if self.kind is ShapeKind.BOX:
            signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
            return signs * h, np.eye(3), np.eye(3)
        if self.kind is ShapeKind.CYLINDER:
            k = PRISM_SIDES
            ang = 2 * np.pi * np.arange(k) / k
            ring = np.column_stack([np.zeros(k), h[1] * np.cos(ang), h[1] * np.sin(ang)])
            vertices = np.vstack([ring + [h[0], 0, 0], ring - [h[0], 0, 0]])
            mid = ang[: k // 2] + np.pi / k  # side-face normals (k even: opposite faces parallel)
            normals = np.vstack([[1.0, 0, 0], np.column_stack([np.zeros(k // 2), np.cos(mid), np.sin(mid)])])
            edges = np.vstack([[1.0, 0, 0], np.column_stack([np.zeros(k // 2), -np.sin(mid), np.cos(mid)])])
            return vertices, normals, edges
        raise ValueError("a sphere is not a polytope")
