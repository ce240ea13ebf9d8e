"""The results of a sweep as frozen records, and their JSON form (schema ``nbody-eq/sweep/1``,
docs/sweep.md).  Records are what crosses module boundaries; ``as_dict`` is what the outputs render
and ``from_dict`` reads a partial JSON-lines output back (``--resume``)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from nbody_eq.sweep.tasks import FAMILY_ORDER
from nbody_eq.sweep.track import VERDICTS

SCHEMA = "nbody-eq/sweep/1"


def _num(x: float | None) -> float | None:
    from nbody_eq.render.documents import number

    return None if x is None else number(x)


@dataclass(frozen=True)
class Counts:
    """Equilibrium classes in all, per family (a class may be in several) and per verdict."""

    total: int
    families: tuple[int, ...]  # in FAMILY_ORDER
    verdicts: tuple[int, ...]  # in VERDICTS

    @classmethod
    def of(cls, total: int, families: Mapping[str, int], verdicts: Mapping[str, int]) -> Counts:
        """The counts of one sample from mappings.

        Parameters
        ----------
        total : int
            Classes in all.
        families : mapping
            Family name -> classes (missing families count 0).
        verdicts : mapping
            Verdict -> classes (missing verdicts count 0).

        Returns
        -------
        Counts
            In FAMILY_ORDER and VERDICTS order.
        """
        return cls(
            int(total),
            tuple(int(families.get(f, 0)) for f in FAMILY_ORDER),
            tuple(int(verdicts.get(v, 0)) for v in VERDICTS),
        )

    def family(self, name: str) -> int:
        """The number of classes in one family.

        Parameters
        ----------
        name : str
            A family name of FAMILY_ORDER.

        Returns
        -------
        int
            Its count.
        """
        return self.families[FAMILY_ORDER.index(name)]

    def verdict(self, name: str) -> int:
        """The number of classes with one verdict.

        Parameters
        ----------
        name : str
            One of VERDICTS.

        Returns
        -------
        int
            Its count.
        """
        return self.verdicts[VERDICTS.index(name)]

    def signature(self) -> tuple[int, ...]:
        """What a count event changes: the number of classes in all and per family.

        Returns
        -------
        tuple of int
            (total, per family in FAMILY_ORDER).
        """
        return (self.total, *self.families)

    def as_dict(self) -> dict:
        """The counts as a sample record holds them.

        Returns
        -------
        dict
            ``total``, ``families`` and ``verdicts`` (name -> count).
        """
        return {
            "total": self.total,
            "families": dict(zip(FAMILY_ORDER, self.families, strict=True)),
            "verdicts": dict(zip(VERDICTS, self.verdicts, strict=True)),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> Counts:
        """Inverse of :meth:`as_dict` (reading a partial output back for ``--resume``).

        Parameters
        ----------
        d : mapping
            What :meth:`as_dict` wrote.

        Returns
        -------
        Counts
            The counts.
        """
        return cls.of(d["total"], d["families"], d["verdicts"])


@dataclass(frozen=True)
class Point:
    """One equilibrium class at one sample: its branch, the chosen coordinate, its verdict and, at a
    solved sample, its canonical id in that sample's solve."""

    branch: str
    value: float
    verdict: str
    id: str | None = None

    def as_list(self) -> list:
        """The point as a sample record holds it.

        Returns
        -------
        list
            [branch, value (None when not finite), verdict, id].
        """
        return [self.branch, _num(self.value), self.verdict, self.id]

    @classmethod
    def from_list(cls, x: list) -> Point:
        """Inverse of :meth:`as_list`.

        Parameters
        ----------
        x : list
            What :meth:`as_list` wrote.

        Returns
        -------
        Point
            The point (a None value read as NaN).
        """
        return cls(
            str(x[0]),
            float("nan") if x[1] is None else float(x[1]),
            str(x[2]),
            None if x[3] is None else str(x[3]),
        )


@dataclass(frozen=True)
class SampleRecord:
    """One sample of the sweep.

    ``method``: ``anchor`` (solved from scratch on the coarse grid), ``re-solved`` (solved from scratch
    because tracking could not be certified there), ``tracked`` (continued from ``certified_by[0]`` and
    certified against the solve at ``certified_by[1]``), ``solved`` (every sample solved: --no-track)."""

    index: int
    grid: tuple[int, ...]
    values: tuple[float, ...]
    status: str  # ok | incomplete | invalid | failed
    method: str
    complete: bool
    counts: Counts | None
    error: str | None = None
    diagnostics: tuple[str, ...] = ()
    certified_by: tuple[int, int] | None = None
    points: tuple[Point, ...] | None = None
    reason: str | None = None  # re-solved: why tracking could not be certified there

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def as_dict(self) -> dict:
        """The sample as the outputs hold it (docs/sweep.md).

        Returns
        -------
        dict
            JSON-safe (non-finite numbers as None).
        """
        d = {
            "index": self.index,
            "grid": list(self.grid),
            "values": [_num(v) for v in self.values],
            "status": self.status,
            "method": self.method,
            "complete": self.complete,
        }
        d.update(
            self.counts.as_dict()
            if self.counts is not None
            else {"total": None, "families": None, "verdicts": None}
        )
        d.update(
            {
                "error": self.error,
                "diagnostics": list(self.diagnostics),
                "certified_by": None if self.certified_by is None else list(self.certified_by),
                "reason": self.reason,
            }
        )
        if self.points is not None:
            d["points"] = [p.as_list() for p in self.points]
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> SampleRecord:
        """Inverse of :meth:`as_dict` (reading a partial output back for ``--resume``).

        Parameters
        ----------
        d : mapping
            What :meth:`as_dict` wrote.

        Returns
        -------
        SampleRecord
            The sample.
        """
        counts = None if d.get("total") is None else Counts.from_dict(d)
        pts = d.get("points")
        return cls(
            int(d["index"]),
            tuple(int(x) for x in d["grid"]),
            tuple(float(v) for v in d["values"]),
            str(d["status"]),
            str(d["method"]),
            bool(d["complete"]),
            counts,
            d.get("error"),
            tuple(d.get("diagnostics") or ()),
            None if d.get("certified_by") is None else tuple(int(x) for x in d["certified_by"]),
            None if pts is None else tuple(Point.from_list(p) for p in pts),
            d.get("reason"),
        )


UNCONFIRMED = ("not confirmed", "not located")  # how the note of an event not confirmed begins


@dataclass(frozen=True)
class Event:
    """A parameter value where the equilibria change, located by bisection to ``tolerance``.

    ``kind``: ``fold`` (classes appear or vanish in pairs; no surviving class changes its Morse index),
    ``pitchfork`` (a surviving class changes its Morse index while classes appear or vanish beside it),
    ``bifurcation`` (the counts change otherwise), ``stability`` (the same classes on both sides, one or
    more change verdict).  ``below``/``above``: the counts solved from scratch at ``bracket[0]`` and
    ``bracket[1]``; ``confirmed``: those solves differ as the event says."""

    kind: str
    parameter: float
    bracket: tuple[float, float]
    tolerance: float
    between: tuple[int, int]  # the samples on either side
    below: Counts
    above: Counts
    confirmed: bool
    classes: int = 0  # stability: how many classes change verdict there
    change: tuple[str, str] | None = None  # stability: (verdict below, verdict above)
    value: float | None = None  # stability: the coordinate of the class(es) at the event
    note: str | None = None

    def __post_init__(self) -> None:
        """A row never says ``confirmed yes`` beside a note that says it is not (issue 23, item 1)."""
        if self.confirmed and self.note is not None and self.note.startswith(UNCONFIRMED):
            raise ValueError(f"a confirmed event with the note {self.note!r}")

    def as_dict(self) -> dict:
        """The event as the outputs hold it (docs/sweep.md).

        Returns
        -------
        dict
            JSON-safe (non-finite numbers as None).
        """
        return {
            "kind": self.kind,
            "parameter": _num(self.parameter),
            "bracket": [_num(self.bracket[0]), _num(self.bracket[1])],
            "tolerance": _num(self.tolerance),
            "between": list(self.between),
            "below": self.below.as_dict(),
            "above": self.above.as_dict(),
            "confirmed": self.confirmed,
            "classes": self.classes,
            "change": None if self.change is None else list(self.change),
            "value": _num(self.value),
            "note": self.note,
        }
