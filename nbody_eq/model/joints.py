"""Joint types and how a joint is built: the one table of free axes, used by the config layer, the
stability analysis and the mechanism as built alike.

- ``ball``: three free rotation axes (the first body's e1, e2, e3); no axes to give;
- ``hinge``: one free axis, given as ``axis`` in the first body's axes;
- ``universal``: two free axes, given as ``axes``: the first fixed in the first body, the second in the
  second.

Springs and dampers act per free axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointType:
    """A kind of joint and its free rotation axes.

    Attributes
    ----------
    name : str
        ``ball``, ``hinge`` or ``universal`` (the config's ``type``).
    free : int
        The number of free rotation axes (and of spring and damper constants, and of angles as built).
    given_axes : int
        How many axes the config gives (``axis`` for 1, ``axes`` for 2; none for a ball joint).
    """

    name: str
    free: int
    given_axes: int


BALL = JointType("ball", 3, 0)
HINGE = JointType("hinge", 1, 1)
UNIVERSAL = JointType("universal", 2, 2)

JOINT_TYPES: dict[str, JointType] = {t.name: t for t in (BALL, HINGE, UNIVERSAL)}
"""Every joint type by its name, in the order the documentation lists them."""

FREE_AXES: dict[str, int] = {name: t.free for name, t in JOINT_TYPES.items()}
"""Joint type name -> number of free rotation axes."""


def joint_type(name: str) -> JointType:
    """The joint type called ``name``.

    Parameters
    ----------
    name : str
        ``ball``, ``hinge`` or ``universal``.

    Returns
    -------
    JointType
        The type with its free axes.

    Raises
    ------
    ValueError
        For any other name.
    """
    try:
        return JOINT_TYPES[name]
    except KeyError:
        raise ValueError(f"unknown joint type '{name}'; expected one of {', '.join(JOINT_TYPES)}") from None


@dataclass(frozen=True)
class Mechanism:
    """How a joint is built: ``type`` ball | hinge | universal; ``axes`` as in the config (hinge: its
    axis in the first body's axes; universal: first axis in the first body, second in the second;
    ball: none — its three free axes are the first body's e1, e2, e3); ``stiffness`` and ``damping``
    per free axis, in N·m/rad and N·m·s/rad when the orbit is given, else in units of ω0²·mass·length²
    and ω0·mass·length²."""

    type: str = "ball"
    axes: tuple[np.ndarray, ...] = ()
    stiffness: tuple[float, ...] = ()
    damping: tuple[float, ...] = ()

    @classmethod
    def of(cls, joint) -> Mechanism:
        """The mechanism a model joint is built with (:attr:`nbody_eq.model.Joint.mechanism`)."""
        return joint.mechanism

    @property
    def kind(self) -> JointType:
        """The joint type, with its free axes."""
        return joint_type(self.type)

    @property
    def free(self) -> int:
        """Number of free rotation axes."""
        return self.kind.free

    @property
    def is_free_ball(self) -> bool:
        """A ball joint without springs: the joint of the equilibrium model (2.3-1)."""
        return self.type == BALL.name and not np.any(self.values("stiffness"))

    def values(self, which: str) -> np.ndarray:
        """Spring or damper constants per free axis (zeros when not given).

        Parameters
        ----------
        which : {'stiffness', 'damping'}
            Which constants.

        Returns
        -------
        numpy.ndarray
            Shape (:attr:`free`,).
        """
        raw = getattr(self, which)
        return np.zeros(self.free) if len(raw) == 0 else np.broadcast_to(np.asarray(raw, float), (self.free,))
