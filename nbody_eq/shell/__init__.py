"""Speeds of a ball circling inside a rotating shell of revolution (Schröer 2013; docs/physics.md §5-6).

Layers, all pure (no click; the only I/O is the bounded reading of a profile table):

* :mod:`~nbody_eq.shell.surfaces` -- h, s, h'', closed forms, parallel surfaces of a finite ball
* :mod:`~nbody_eq.shell.field` -- homogeneous gravity or a planet (ch. 4-5)
* :mod:`~nbody_eq.shell.fluid` -- buoyancy, co-rotating pressure gradient, added mass
* :mod:`~nbody_eq.shell.friction` -- the band of a ball held at rest in the rotating shell (ch. 2)
* :mod:`~nbody_eq.shell.rolling` -- the steady orbit of a ball rolling around a resting shell
* :mod:`~nbody_eq.shell.dynamics` -- the rolling ball's non-holonomic equations of motion
* :mod:`~nbody_eq.shell.physics` -- :class:`Setup` (theory, motion) and one row per radius
* :mod:`~nbody_eq.shell.inversions` -- radii and intervals for a rate or speed (ch. 3)
* :mod:`~nbody_eq.shell.report` -- the output document (schema ``nbody-eq/shell/2``) and its formats
* :mod:`~nbody_eq.shell.tables` -- reading a profile table
"""

from nbody_eq.shell.constants import (
    G_NEWTON,
    G_STANDARD,
    INERTIA_HOLLOW,
    INERTIA_SOLID,
    PLANETS,
    SCHEMA,
)
from nbody_eq.shell.errors import ShellError
from nbody_eq.shell.field import Field, macro_sphere, make_field
from nbody_eq.shell.fluid import FLUID_KINDS, Fluid, make_fluid
from nbody_eq.shell.friction import FRICTIONLESS, Friction, band_accel, decide_friction, slope_limits
from nbody_eq.shell.inversions import (
    POSITIONS,
    Interval,
    Position,
    Solution,
    allowed_intervals,
    band_edge_radii,
    invert,
    range_radii,
    solve,
)
from nbody_eq.shell.physics import (
    MOTIONS,
    THEORIES,
    Setup,
    centripetal,
    limit_radii,
    locate,
    orbit,
    quantity,
)
from nbody_eq.shell.rolling import RollingContact, rolling_contact
from nbody_eq.shell.surfaces import (
    EVERY,
    Cone,
    Ellipsoid,
    Hyperboloid,
    Paraboloid,
    Profile,
    Sphere,
    Surface,
    make_surface,
    polynomial_profile,
    table_profile,
)
from nbody_eq.shell.tables import parse_profile_table, read_profile_table

__all__ = [
    "EVERY", "FLUID_KINDS", "FRICTIONLESS", "G_NEWTON", "G_STANDARD", "INERTIA_HOLLOW", "INERTIA_SOLID",
    "MOTIONS", "PLANETS", "POSITIONS", "SCHEMA", "THEORIES", "Cone", "Ellipsoid", "Field", "Fluid",
    "Friction", "Hyperboloid", "Interval", "Paraboloid", "Position", "Profile", "RollingContact", "Setup",
    "ShellError", "Solution", "Sphere", "Surface", "allowed_intervals", "band_accel", "band_edge_radii",
    "centripetal", "decide_friction", "invert", "limit_radii", "locate", "macro_sphere", "make_field",
    "make_fluid", "make_surface", "orbit", "parse_profile_table", "polynomial_profile", "quantity",
    "range_radii", "read_profile_table", "rolling_contact", "slope_limits", "solve", "table_profile",
]
