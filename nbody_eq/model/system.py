"""The system model: topology of the tree and the derived quantities of Wittenburg's Sätze 1–7.

Conventions (docs/physics.md §1): every body vector is in that body's own axes, measured from its CM.
``B[i][k]`` is the vector in body-i axes from the *barycentre* of body i to its CM (k = i) or to the
joint point of i on the path towards k (k != i).  ``R_i`` maps body-i components to orbit components.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from nbody_eq.model.joints import Mechanism
from nbody_eq.model.shapes import Shape
from nbody_eq.model.units import Units, units_of

if TYPE_CHECKING:
    from nbody_eq.config import SystemConfig


@dataclass(frozen=True)
class Body:
    """A rigid body as the theory sees it."""

    name: str
    mass: float
    inertia: np.ndarray  # I(i), 3x3 about the CM, body axes
    normal: np.ndarray | None
    shape: Shape | None = None  # the solid, when the config gives one (interference tests)


@dataclass(frozen=True)
class Joint:
    """Joint a: point ``points[0]`` of body ``bodies[0]`` coincides with ``points[1]`` of ``bodies[1]``;
    ``mechanism`` is how it is built (type, free axes, springs, dampers), ``built`` and ``rest`` its
    assembly as built (:mod:`nbody_eq.model.as_built`)."""

    name: str
    bodies: tuple[int, int]
    points: tuple[np.ndarray, np.ndarray]
    mechanism: Mechanism = Mechanism()
    built: np.ndarray | None = None  # as built: C, the second body's axes in the first's at angle 0
    rest: tuple[float, ...] = ()  # as built: angles (radians) at which the springs are unloaded

    @property
    def type(self) -> str:
        """The joint type's name: ball, hinge or universal."""
        return self.mechanism.type

    @property
    def axes(self) -> tuple[np.ndarray, ...]:
        """The free axes as the config gives them (none for a ball joint)."""
        return self.mechanism.axes

    @property
    def stiffness(self) -> tuple[float, ...]:
        """Spring constants per free axis (empty: none)."""
        return self.mechanism.stiffness

    @property
    def damping(self) -> tuple[float, ...]:
        """Damper constants per free axis (empty: none)."""
        return self.mechanism.damping

    def point_on(self, body: int) -> np.ndarray:
        """The joint point in the axes of one of the two bodies it couples.

        Parameters
        ----------
        body : int
            One of :attr:`bodies`.

        Returns
        -------
        numpy.ndarray
            (3,) from that body's CM, in its axes.
        """
        return self.points[self.bodies.index(body)]

    def other(self, body: int) -> int:
        """The body the joint couples ``body`` to.

        Parameters
        ----------
        body : int
            One of :attr:`bodies`.

        Returns
        -------
        int
            The other one.
        """
        return self.bodies[1 - self.bodies.index(body)]


@dataclass(frozen=True, eq=False)
class System:
    """A tree of rigid bodies with its derived quantities (reference body: body 0).  Immutable: built
    once, by :meth:`from_config` or by the factories of :mod:`nbody_eq.model.scaling`
    (:func:`~nbody_eq.model.scaling.nondimensionalise`, :func:`~nbody_eq.model.scaling.idealise`,
    :func:`~nbody_eq.model.scaling.rescaled`); the derived quantities are computed on first use.

    >>> sys = System.from_config(cfg)          # doctest: +SKIP
    >>> sys.augmented_inertia[0]               # K(1) of the paper, body-1 axes
    """

    name: str
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    mean_motion: float | None = None
    config: SystemConfig | None = field(default=None, repr=False)  # what the file said, for outputs
    units_from_original: Units | None = None  # by nondimensionalise(): this system's units in the original's
    idealised: bool = False  # by idealise(): geometry within the structural tolerances of special is special
    idealisation_notes: tuple[str, ...] = ()  # what idealise() changed, one note per change

    def __post_init__(self) -> None:
        for name in ("bodies", "joints", "idealisation_notes"):  # lists given are frozen into tuples
            object.__setattr__(self, name, tuple(getattr(self, name)))

    @classmethod
    def from_config(cls, cfg: SystemConfig) -> System:
        """The system a validated configuration describes (:func:`nbody_eq.config.load_config`).

        Parameters
        ----------
        cfg : SystemConfig
            The validated configuration.

        Returns
        -------
        System
            In the configuration's units; it keeps ``cfg`` (shapes, source) for the outputs that show it.
        """
        bodies = [Body(b.name, b.mass, np.asarray(b.inertia, float), b.normal, Shape.from_config(b.shape))
                  for b in cfg.bodies]
        joints = [Joint(j.name, j.bodies, j.points, Mechanism(j.type, j.axes, j.stiffness, j.damping),
                        j.built, j.rest) for j in cfg.joints]
        return cls(cfg.name, bodies, joints, cfg.mean_motion, config=cfg)

    @property
    def n(self) -> int:
        """Number of bodies."""
        return len(self.bodies)

    @property
    def as_built(self) -> bool:
        """Whether some joint is built (fixed in both bodies): then the mechanism as built is the model
        of the whole solve (:mod:`nbody_eq.model.as_built`)."""
        return any(j.built is not None for j in self.joints)

    # ----------------------------------------------------------------------------------- topology
    @cached_property
    def masses(self) -> np.ndarray:
        return np.array([b.mass for b in self.bodies])

    @cached_property
    def total_mass(self) -> float:
        return float(self.masses.sum())

    @cached_property
    def inertias(self) -> np.ndarray:
        """I(i) stacked, shape (n, 3, 3)."""
        return np.array([b.inertia for b in self.bodies]).reshape(self.n, 3, 3)

    @cached_property
    def joints_of(self) -> tuple[tuple[int, ...], ...]:
        """Indices of the joints at each body."""
        return tuple(tuple(a for a, j in enumerate(self.joints) if i in j.bodies) for i in range(self.n))

    @cached_property
    def via_joint(self) -> np.ndarray:
        """``via_joint[i, k]``: the joint of body i on the path from i to k (-1 for k = i)."""
        via = -np.ones((self.n, self.n), dtype=int)
        for i in range(self.n):
            for a in self.joints_of[i]:
                stack, seen = [self.joints[a].other(i)], {i}
                while stack:  # every body in the subtree behind joint a
                    k = stack.pop()
                    seen.add(k)
                    via[i, k] = a
                    stack.extend(self.joints[b].other(k) for b in self.joints_of[k]
                                 if self.joints[b].other(k) not in seen)
        return via

    @cached_property
    def incidence(self) -> np.ndarray:
        """S (n x (n-1)): +1 where body i is a joint's first body, -1 where it is its second."""
        S = np.zeros((self.n, len(self.joints)))
        for a, j in enumerate(self.joints):
            S[j.bodies[0], a], S[j.bodies[1], a] = 1.0, -1.0
        return S

    @cached_property
    def path_matrix(self) -> np.ndarray:
        """T ((n-1) x n) relative to body 0: T_ai = +-1 when joint a lies on the path from body 0 to i,
        the sign telling whether its first (+) or second (-) body is the one farther out.  T S = E."""
        T = np.zeros((len(self.joints), self.n))
        for i in range(1, self.n):
            k = 0
            while k != i:  # walk from the reference body towards i
                a = self.via_joint[k, i]
                farther = self.joints[a].other(k)
                T[a, i] = 1.0 if self.joints[a].bodies[0] == farther else -1.0
                k = farther
        return T

    def mass_beyond(self, body: int, joint: int) -> float:
        """Mass of all bodies reached from ``body`` through ``joint``.

        Parameters
        ----------
        body : int
            The body looked out from.
        joint : int
            One of its joints.

        Returns
        -------
        float
            The mass of the subtree behind the joint.
        """
        return float(self.masses[self.via_joint[body] == joint].sum())

    # ----------------------------------------------------------------------------------- Sätze 1–7
    @cached_property
    def barycentres(self) -> np.ndarray:
        """b_i = (1/M) sum_a M_a c_ia: CM of the augmented body i, body-i axes, shape (n, 3)."""
        b = np.zeros((self.n, 3))
        for i in range(self.n):
            for a in self.joints_of[i]:
                b[i] += self.mass_beyond(i, a) * self.joints[a].point_on(i)
        return b / self.total_mass

    @cached_property
    def B(self) -> np.ndarray:
        """B[i, k] (body-i axes): barycentre of i -> CM of i (k = i) or -> joint point towards k."""
        B = np.zeros((self.n, self.n, 3))
        for i in range(self.n):
            for k in range(self.n):
                point = np.zeros(3) if k == i else self.joints[self.via_joint[i, k]].point_on(i)
                B[i, k] = point - self.barycentres[i]
        return B

    @cached_property
    def augmented_inertia(self) -> np.ndarray:
        """K(i) = I(i) + sum_k m_k (|B_ik|^2 E - B_ik B_ik^T), shape (n, 3, 3)."""
        B, m = self.B, self.masses
        sq = np.einsum("ikx,ikx->ik", B, B)
        outer = np.einsum("k,ikx,iky->ixy", m, B, B)
        return self.inertias + np.einsum("k,ik->i", m, sq)[:, None, None] * np.eye(3) - outer

    @cached_property
    def A(self) -> np.ndarray:
        """A (3n x 3n, symmetric), (2.1-4): A_ii = K(i), A_ij = M B_ij B_ji^T."""
        blocks = self.total_mass * np.einsum("ijx,jiy->ijxy", self.B, self.B)
        idx = np.arange(self.n)
        blocks[idx, idx] = self.augmented_inertia
        return blocks.transpose(0, 2, 1, 3).reshape(3 * self.n, 3 * self.n)

    @cached_property
    def A_blocks(self) -> np.ndarray:
        """A as blocks, shape (n, n, 3, 3)."""
        return self.A.reshape(self.n, 3, self.n, 3).transpose(0, 2, 1, 3)

    @cached_property
    def points_of(self) -> tuple[np.ndarray, ...]:
        """Per body: its CM (origin) and its joint points, body axes, shape (1 + joints, 3)."""
        return tuple(np.vstack([np.zeros(3)] + [self.joints[a].point_on(i) for a in self.joints_of[i]])
                     for i in range(self.n))

    @cached_property
    def length_scale(self) -> float:
        """A typical length: the largest of the B's and the bodies' radii of gyration (> 0: every body
        has a positive definite inertia).  The length unit of :attr:`dimensionless`."""
        gyration = np.sqrt(np.max(np.linalg.eigvalsh(self.inertias), axis=1) / self.masses)
        return float(max(float(np.max(np.linalg.norm(self.B, axis=2), initial=0.0)),
                         float(np.max(gyration, initial=0.0))))

    # ----------------------------------------------------------------------------------- units
    @property
    def units(self) -> Units:
        """Mass and length units chosen from the data (total mass, :attr:`length_scale`)."""
        return units_of(self)

    @cached_property
    def dimensionless(self) -> System:
        """This system in the units of :attr:`units` (total mass 1, length scale 1): what every solver
        works on, so that no answer depends on the units of the configuration.  A system made by
        :func:`~nbody_eq.model.scaling.nondimensionalise` (it has ``units_from_original``) is its own."""
        from nbody_eq.model.scaling import nondimensionalise  # the factories build on this module

        return self if self.units_from_original is not None else nondimensionalise(self)

    @cached_property
    def canonical(self) -> System:
        """What the solvers and the equivalence classes work on: :attr:`dimensionless`, with geometry
        within the structural tolerances of special made exactly special (notes in its
        ``idealisation_notes``).  An idealised system is its own."""
        from nbody_eq.model.scaling import canonical_form

        return self if self.idealised else canonical_form(self)

    # ----------------------------------------------------------------------------------- positions
    def cm_positions(self, rotations: np.ndarray) -> np.ndarray:
        """CM of each body relative to the system CM in orbit axes, Satz 6: R(i) = sum_k R_k B_ki.

        Parameters
        ----------
        rotations : numpy.ndarray
            Attitudes (..., n, 3, 3), body axes to orbit axes.

        Returns
        -------
        numpy.ndarray
            (..., n, 3).
        """
        return np.einsum("...kxy,kiy->...ix", rotations, self.B, optimize=True)

    def system_inertia(self, rotations: np.ndarray) -> np.ndarray:
        """Inertia tensor of the whole system about its CM, orbit axes.

        Parameters
        ----------
        rotations : numpy.ndarray
            Attitudes (..., n, 3, 3).

        Returns
        -------
        numpy.ndarray
            (..., 3, 3); diagonal at every equilibrium (4.3-5).
        """
        rho = self.cm_positions(rotations)
        own = (rotations @ self.inertias @ np.swapaxes(rotations, -1, -2)).sum(axis=-3)
        sq = np.einsum("i,...ix,...ix->...", self.masses, rho, rho, optimize=True)
        outer = np.einsum("i,...ix,...iy->...xy", self.masses, rho, rho, optimize=True)
        return own + sq[..., None, None] * np.eye(3) - outer
