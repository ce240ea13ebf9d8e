"""Gates (``--require``): regression checks on a result, one grammar for ``solve`` and ``sweep``.

A gate is a *token* (``stable``, ``complete``, ``complete:searched``, ``certified``) or a *count*
``count:FAMILY<op>N``
(``op`` one of ``>= <= == > <``; FAMILY a family name or ``any``).  A sweep gate may add a range of its
first parameter, ``GATE@lo:hi``.  :class:`Gate` checks one file's
:class:`~nbody_eq.equilibria.enumerate.SolveResult`, :class:`SweepGate` every sample of a sweep.

To add a token: one entry in :data:`TOKENS` (its meaning), one check in ``Gate._CHECKS`` (on a
SolveResult) and one in ``SweepGate._CHECKS`` (on a sample record).
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from nbody_eq.sweep.records import SampleRecord

GATE_FAMILIES = ("single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear", "spatial", "any")
"""The FAMILY of ``count:FAMILY<op>N``: a family name, or ``any`` (every equilibrium)."""

TOKENS: dict[str, str] = {
    "stable": "a feasible stable equilibrium",
    "complete": "every family searched and certified",
    "complete:searched": "every searched family certified",
    "certified": "every family proven: each solution α- or closed-form certified, pairwise distinct",
}
"""The gate tokens and what each requires of a file's result."""

_OPS: dict[str, Callable[[int, int], bool]] = {
    ">=": operator.ge, "<=": operator.le, "==": operator.eq, ">": operator.gt, "<": operator.lt}
_COUNT = re.compile(r"count:(?P<family>[a-z0-9-]+)(?P<op>>=|<=|==|>|<)(?P<n>\d+)")
_RANGE = re.compile(r"(?P<gate>[^@]+)@(?P<lo>[^:]+):(?P<hi>[^:]+)")


@dataclass(frozen=True)
class Count:
    """A parsed ``count:FAMILY<op>N`` gate."""

    family: str
    op: str
    n: int

    @classmethod
    def of(cls, text: str) -> Count | None:
        """The count gate ``text`` spells.

        Parameters
        ----------
        text : str
            A gate, normalised (no blanks).

        Returns
        -------
        Count or None
            The parsed gate, or None when ``text`` spells no count gate.
        """
        m = _COUNT.fullmatch(text)
        return cls(m["family"], m["op"], int(m["n"])) if m else None

    def why(self, count: int) -> str | None:
        """None when ``count`` equilibria of :attr:`family` pass, else why not.

        Parameters
        ----------
        count : int
            The number of equilibria of the family (of every family for ``any``).

        Returns
        -------
        str or None
            The failure reason, or None when the gate passes.
        """
        if _OPS[self.op](count, self.n):
            return None
        return f"count of {self.family} is {count}, required {self.op}{self.n}"


def parse_gate(text: str) -> str:
    """The normalised text of the gate ``text`` (blanks removed from a count gate).

    Parameters
    ----------
    text : str
        A gate as typed after ``--require`` (without a sweep range).

    Returns
    -------
    str
        The gate's canonical text.

    Raises
    ------
    ValueError
        When ``text`` is no gate; the message lists the grammar.
    """
    text = text.strip()
    if text in TOKENS:
        return text
    compact = text.replace(" ", "")
    count = Count.of(compact)
    if count is None or count.family not in GATE_FAMILIES:
        tokens = ", ".join(repr(t) for t in TOKENS)
        raise ValueError(f"unknown gate {text!r}; expected {tokens} or "
                         f"'count:FAMILY>=N' with FAMILY one of {', '.join(GATE_FAMILIES)}")
    return compact


# ------------------------------------------------------------------------------------------ one file
def _file_stable(result: Any) -> str | None:
    from nbody_eq.stability import Verdict

    eqs = result.equilibria
    if any(e.verdict is Verdict.STABLE and e.feasible for e in eqs):
        return None
    return "no stable equilibrium" + (" without interference" if any(
        e.verdict is Verdict.STABLE for e in eqs) else "")


def _file_complete(result: Any) -> str | None:
    return None if result.complete else f"not complete: {result.incompleteness.removeprefix('incomplete: ')}"


def _file_complete_searched(result: Any) -> str | None:
    return None if result.complete_searched else \
        "a searched (or requested) family is not certified complete (see diagnostics)"


def _file_certified(result: Any) -> str | None:
    if result.proven:
        return None
    weak = [f"{s.family} ({s.proof})" for s in result.scope if s.proof != "proven"]
    return "not proven: " + (", ".join(weak) if weak else "not complete")


@dataclass(frozen=True)
class Gate:
    """A regression check on one file's result: ``stable``, ``complete`` (every family searched and
    certified), ``complete:searched`` (every searched family certified), ``certified`` (every family
    proven, docs/physics.md) or ``count:FAMILY>=N`` (also <=, ==, >, <; FAMILY may be ``any``)."""

    text: str

    _CHECKS = {"stable": _file_stable, "complete": _file_complete,
               "complete:searched": _file_complete_searched, "certified": _file_certified}

    @classmethod
    def parse(cls, text: str) -> Gate:
        """The gate ``text`` spells.

        Parameters
        ----------
        text : str
            As typed after ``solve --require``.

        Returns
        -------
        Gate
            The gate, its text normalised.

        Raises
        ------
        ValueError
            When ``text`` is no gate; the message names the grammar.
        """
        return cls(parse_gate(text))

    def check(self, result: Any) -> str | None:
        """Whether this gate passes on one file's result.  ``stable`` counts only feasible equilibria
        (no two bodies with shapes passing through each other).

        Parameters
        ----------
        result : SolveResult
            The file's equilibria (:class:`~nbody_eq.equilibria.enumerate.SolveResult`).

        Returns
        -------
        str or None
            None when the gate passes, else why it failed.
        """
        if self.text in self._CHECKS:
            return self._CHECKS[self.text](result)
        count = Count.of(self.text)
        eqs = result.equilibria
        return count.why(len(eqs) if count.family == "any" else sum(count.family in e.families for e in eqs))


# ------------------------------------------------------------------------------------------ sweeps
def _sample_stable(s: SampleRecord) -> str | None:
    return None if s.counts.verdict("stable") > 0 else "no stable equilibrium"


def _sample_complete(s: SampleRecord) -> str | None:
    return None  # a sample that is ok was solved or tracked and certified


def _sample_certified(s: SampleRecord) -> str | None:
    return "not proven: a sweep sample keeps no certificates (solve the file with --require certified)"


@dataclass(frozen=True)
class SweepGate:
    """A ``--require`` gate checked on every sample (or on those whose first parameter lies in
    ``[lo, hi]``): ``stable`` (a stable equilibrium), ``complete`` (solved or tracked and certified) or
    ``count:FAMILY>=N`` (also <=, ==, >, <; FAMILY may be ``any``), optionally ``@lo:hi``."""

    text: str
    gate: str
    lo: float | None = None
    hi: float | None = None

    _CHECKS = {"stable": _sample_stable, "complete": _sample_complete, "complete:searched": _sample_complete,
               "certified": _sample_certified}

    @classmethod
    def parse(cls, text: str) -> SweepGate:
        """The sweep gate ``text`` spells (a gate, optionally ``@lo:hi``).

        Parameters
        ----------
        text : str
            As typed after ``sweep --require``.

        Returns
        -------
        SweepGate
            The gate with its range (``lo``, ``hi`` None when it has none).

        Raises
        ------
        ValueError
            When ``text`` is no gate or its range is not two finite numbers lo <= hi.
        """
        raw = "".join(text.split())
        lo = hi = None
        m = _RANGE.fullmatch(raw)
        if m:
            try:
                lo, hi = float(m["lo"]), float(m["hi"])
            except ValueError:
                raise ValueError(f"gate {text!r}: the range after '@' must be lo:hi (numbers)") from None
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"gate {text!r}: the range after '@' must be finite numbers lo:hi")
            if lo > hi:
                raise ValueError(f"gate {text!r}: the range {lo:g}:{hi:g} is reversed; expected lo <= hi "
                                 f"(@{hi:g}:{lo:g})")
            raw = m["gate"]
        return cls(text.strip(), parse_gate(raw), lo, hi)

    def applies(self, s: SampleRecord) -> bool:
        """Whether a sample lies in this gate's range (every sample when it has none).

        Parameters
        ----------
        s : SampleRecord
            A sample of the sweep.

        Returns
        -------
        bool
            Whether its first parameter lies in [lo, hi].
        """
        return self.lo is None or self.lo <= s.values[0] <= self.hi

    def why(self, s: SampleRecord) -> str | None:
        """Whether one sample passes.

        Parameters
        ----------
        s : SampleRecord
            A sample of the sweep.

        Returns
        -------
        str or None
            None when the sample passes, else why not (a failed sample fails every gate).
        """
        if not s.ok or s.counts is None:
            return f"sample is {s.status}"
        if self.gate in self._CHECKS:
            return self._CHECKS[self.gate](s)
        count = Count.of(self.gate)
        return count.why(s.counts.total if count.family == "any" else s.counts.family(count.family))

    def check(self, samples: Sequence[SampleRecord]) -> str | None:
        """Whether this gate passes on a sweep.

        Parameters
        ----------
        samples : sequence of SampleRecord
            Every sample of the sweep (those outside the range are not looked at).

        Returns
        -------
        str or None
            None when every sample in the range passes, else the failure: how many fail, and the
            first.
        """
        chosen = [s for s in samples if self.applies(s)]
        if not chosen:
            return f"{self.text}: no sample in the range"
        failed = [(s, w) for s in chosen if (w := self.why(s))]
        if not failed:
            return None
        s, w = failed[0]
        return (
            f"{self.text}: fails at {len(failed)} of {len(chosen)} samples (first: sample {s.index} at "
            f"{', '.join(f'{v:.12g}' for v in s.values)}: {w})"
        )
