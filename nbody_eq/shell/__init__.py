"""Speeds of a ball circling inside a rotating shell of revolution (Schröer 2013)."""

from nbody_eq.shell.physics import *  # noqa: F401,F403
from nbody_eq.shell.physics import __doc__ as _physics_doc  # noqa: F401
