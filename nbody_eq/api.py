"""The public Python API (re-exported by :mod:`nbody_eq`): load a system, solve it, explain one
equilibrium.  Commands are thin layers over these functions; nothing here prints or exits.

>>> import nbody_eq as nq                                         # doctest: +SKIP
>>> result = nq.solve(nq.load_system("configs/paper-3.3.yaml"))  # doctest: +SKIP
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from nbody_eq.model import System
from nbody_eq.stability.verdict import StabilityVerdict

STDIN = "-"
STDIN_NAME = "<stdin>"  # how standard input is named in messages and documents


def load_system(source: str | os.PathLike | None = None, *, text: str | None = None) -> System:
    """The system described by a configuration file.

    Parameters
    ----------
    source : str or os.PathLike, optional
        Its path (any string, line breaks included, is a path) or ``"-"`` for standard input; with
        ``text``, the name of the text in messages (default ``"<string>"``).
    text : str, optional
        YAML text itself (given only by keyword: ``load_system(text=yaml_text)``).

    Returns
    -------
    System
        The validated system, in the configuration's units.

    Raises
    ------
    ConfigError
        Naming the file, the field and what was expected.
    """
    from nbody_eq.config import load_config, parse_yaml

    if text is not None:
        if not isinstance(text, str):
            raise TypeError(f"load_system(text=...) takes the YAML text as str, not {type(text).__name__}")
        return System.from_config(parse_yaml(text, "<string>" if source is None else str(source)))
    if source is None:
        raise TypeError("load_system() needs a path, '-' for standard input, or text=YAML")
    if str(source) == STDIN:
        return System.from_config(parse_yaml(read_stdin(), STDIN_NAME))
    return System.from_config(load_config(Path(source)))


def read_stdin() -> str:
    """Standard input as text, with the limits of a configuration file (at most MAX_FILE_BYTES of UTF-8, a
    byte-order mark allowed).

    Returns
    -------
    str
        The text.

    Raises
    ------
    ConfigError
        When standard input is closed, too long or not UTF-8.
    """
    from nbody_eq.config import MAX_FILE_BYTES
    from nbody_eq.errors import ConfigError

    if sys.stdin is None:
        raise ConfigError("standard input is closed", file=STDIN_NAME)
    data = sys.stdin.buffer.read(MAX_FILE_BYTES + 1) if hasattr(sys.stdin, "buffer") else \
        sys.stdin.read(MAX_FILE_BYTES + 1).encode()
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(f"more than the limit of {MAX_FILE_BYTES} bytes", file=STDIN_NAME)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"cannot read: not UTF-8 text ({exc.reason})", file=STDIN_NAME) from None


@dataclass(frozen=True)
class StabilityReport:
    """Everything known about the stability of one equilibrium (``nbody-eq stability``)."""

    id: str | None
    verdict: StabilityVerdict
    gamma_eigenvalues: tuple[float, ...]
    pencil: Mapping  # eigenvalues, frequencies and growth rates (units of ω0; Hz and s with an orbit)
    inertia: Mapping  # the system's moments about x1, x2, x3 and the criterion I22 > I11 > I33 (4.3)
    joint_forces: Mapping  # (2.2-1), orbit axes
    coordinates: Mapping | None = None  # the verdict's coordinates: free ones, removed spins
    mechanisms: Mapping | None = None  # with hinges / universal joints / springs / dampers (§4.5)
    min_stiffness: Mapping | None = None
    modes: tuple[Mapping, ...] | None = None
    as_built: Mapping | None = None  # the mechanism as built: its matrices and joint reactions

    def as_dict(self) -> dict:
        """The report as the ``nbody-eq/stability/3`` document holds it for one equilibrium (docs/schema.md).

        Returns
        -------
        dict
            ``stability``, ``gamma_eigenvalues``, ``pencil``, ``inertia``, ``joint_forces``, and
            ``coordinates``, ``mechanisms``, ``min_stiffness``, ``modes`` when present.
        """
        out = {"stability": self.verdict.as_dict(), "gamma_eigenvalues": list(self.gamma_eigenvalues),
               "pencil": dict(self.pencil), "inertia": dict(self.inertia),
               "joint_forces": dict(self.joint_forces)}
        for key in ("coordinates", "mechanisms", "min_stiffness", "as_built"):
            if getattr(self, key) is not None:
                out[key] = dict(getattr(self, key))
        if self.modes is not None:
            out["modes"] = [dict(m) for m in self.modes]
        return out


def check_as_built_options(joints: bool, min_stiffness: bool) -> None:
    """The options of the ball-joint report that do not apply to the mechanism as built: a
    :class:`~nbody_eq.errors.UsageError` naming them."""
    from nbody_eq.errors import UsageError

    given = [name for name, on in (("--joint", joints), ("--min-stiffness", min_stiffness)) if on]
    if given:
        raise UsageError(f"{' and '.join(given)}: not available for the mechanism as built (a joint has "
                         "'built': the joints, springs and dampers are those of the file; change them there, "
                         "or sweep them with 'nbody-eq sweep --vary joints.NAME.stiffness=…')")


def analyse(system: System, equilibrium, *, mechanisms=None, min_stiffness: str | None = None,
            per_axis: bool = False, modes: bool = False) -> StabilityReport:
    """The stability of one equilibrium (an :class:`~nbody_eq.equilibria.enumerate.Equilibrium` or its
    rotations (n, 3, 3)) explained: verdict, γ eigenvalues, pencil, inertia criterion, joint forces, the
    joint mechanisms (``mechanisms``: one :class:`~nbody_eq.stability.Mechanism` per joint; default: as
    configured) and, with ``min_stiffness`` (a joint name), the smallest stabilising spring there.
    For the mechanism as built (a joint has ``built``) the report is in its own coordinates, with its
    matrices and joint reactions (``as_built``); ``mechanisms`` and ``min_stiffness`` do not apply."""
    import numpy as np

    from nbody_eq.errors import UsageError
    from nbody_eq.stability.analyse import analyse as detailed

    rotations = getattr(equilibrium, "rotations", equilibrium)
    if system.as_built:
        check_as_built_options(mechanisms is not None, min_stiffness is not None)
        from nbody_eq.stability.as_built_report import analyse_as_built

        d = analyse_as_built(system, rotations, modes=modes)
        return StabilityReport(getattr(equilibrium, "id", None), StabilityVerdict.from_dict(d["stability"]),
                               tuple(d["gamma_eigenvalues"]), d["pencil"], d["inertia"], d["joint_forces"],
                               d["coordinates"], None, None, None if "modes" not in d else tuple(d["modes"]),
                               d["as_built"])
    joint = None
    if min_stiffness is not None:
        names = [j.name for j in system.joints]
        if min_stiffness not in names:
            raise UsageError(f"unknown joint '{min_stiffness}' (joints: {', '.join(names) or 'none'})")
        joint = names.index(min_stiffness)
    d = detailed(system, np.asarray(rotations, float), modes=modes, mechanisms=mechanisms,
                 min_stiffness_joint=joint, per_axis=per_axis)
    st = d["stability"]
    verdict = st if isinstance(st, StabilityVerdict) else StabilityVerdict.from_dict(st)
    return StabilityReport(getattr(equilibrium, "id", None), verdict, tuple(d["gamma_eigenvalues"]),
                           d["pencil"], d["inertia"], d["joint_forces"], d.get("coordinates"),
                           d.get("mechanisms"), d.get("min_stiffness"),
                           None if "modes" not in d else tuple(d["modes"]))
