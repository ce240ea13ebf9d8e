"""A sweep's outputs (docs/sweep.md): the JSON document ``nbody-eq/sweep/1``, JSON lines and CSV
streamed as samples finish, a table for people; reading a partial JSON-lines output back for
``--resume``.  The ``--require`` gates on sweeps are :class:`nbody_eq.gates.SweepGate`."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from nbody_eq.errors import UsageError
from nbody_eq.sweep.records import SCHEMA, SampleRecord
from nbody_eq.sweep.run import Sweep, SweepResult
from nbody_eq.sweep.tasks import FAMILY_ORDER
from nbody_eq.sweep.track import VERDICTS

STREAMED = ("jsonl", "csv")


# ------------------------------------------------------------------------------------------ documents
def curves(result: SweepResult) -> list[dict]:
    """One entry per branch of a one-parameter sweep: its points (parameter, coordinate, verdict).

    Parameters
    ----------
    result : SweepResult
        The sweep's result.

    Returns
    -------
    list of dict
        ``branch`` and ``points``, by branch.
    """
    from nbody_eq.render.documents import number

    by: dict[str, list] = {}
    for s in result.samples:
        for p in s.points or ():
            by.setdefault(p.branch, []).append([number(s.values[0]), number(p.value), p.verdict])
    return [{"branch": b, "points": pts} for b, pts in sorted(by.items())]


def summary(result: SweepResult) -> dict:
    """What the samples came to: how many, by which method, which failed, the events, completeness.

    Parameters
    ----------
    result : SweepResult
        The sweep's result.

    Returns
    -------
    dict
        The ``summary`` of the document and of the end record.
    """
    samples = result.samples
    method = {
        m: [s.index for s in samples if s.method == m] for m in ("anchor", "re-solved", "tracked", "solved")
    }
    return {
        "samples": len(samples),
        "solved": sum(len(method[m]) for m in ("anchor", "re-solved", "solved")),
        "tracked": len(method["tracked"]),
        "re_solved": method["re-solved"],
        "failed": [s.index for s in samples if not s.ok],
        "events": len(result.events),
        "complete": result.complete,
    }


def document(result: SweepResult, gate_failures: Sequence[str], code: int) -> dict:
    """The ``nbody-eq/sweep/1`` JSON document.

    Parameters
    ----------
    result : SweepResult
        The sweep's result.
    gate_failures : sequence of str
        The failed ``--require`` gates.
    code : int
        The exit code.

    Returns
    -------
    dict
        The document (docs/sweep.md).
    """
    head = result.sweep.header()
    head.pop("record")
    return {
        **head,
        "samples": [s.as_dict() for s in result.samples],
        "events": [e.as_dict() for e in result.events],
        "curves": curves(result) if result.sweep.points else [],
        "summary": summary(result),
        "notes": list(result.notes),
        "gate_failures": list(gate_failures),
        "exit_code": code,
    }


def end_record(result: SweepResult, gate_failures: Sequence[str], code: int) -> dict:
    """The last record of a JSON-lines output.

    Parameters
    ----------
    result : SweepResult
        The sweep's result.
    gate_failures : sequence of str
        The failed ``--require`` gates.
    code : int
        The exit code.

    Returns
    -------
    dict
        The summary, notes, gate failures and exit code.
    """
    return {
        "record": "end",
        **summary(result),
        "notes": list(result.notes),
        "gate_failures": list(gate_failures),
        "exit_code": code,
    }


def csv_header(sweep: Sweep) -> list[str]:
    """The CSV columns of a sweep.

    Parameters
    ----------
    sweep : Sweep
        The sweep.

    Returns
    -------
    list of str
        Index, grid, parameters, status, method, counts per family and verdict, certificate, error.
    """
    grid = ["i"] if len(sweep.params) == 1 else ["i", "j"]
    return [
        "index",
        *grid,
        *(p.address for p in sweep.params),
        "status",
        "method",
        "complete",
        "total",
        *(f"family:{f}" for f in FAMILY_ORDER),
        *VERDICTS,
        "certified_by",
        "error",
        "reason",
    ]


def csv_row(s: SampleRecord) -> list:
    """One sample as a CSV row (columns :func:`csv_header`).

    Parameters
    ----------
    s : SampleRecord
        The sample.

    Returns
    -------
    list
        The row.
    """
    from nbody_eq.render.documents import number

    c = s.counts
    return [
        s.index,
        *s.grid,
        *(number(v) for v in s.values),
        s.status,
        s.method,
        s.complete,
        "" if c is None else c.total,
        *(("",) * len(FAMILY_ORDER) if c is None else c.families),
        *(("",) * len(VERDICTS) if c is None else c.verdicts),
        "" if s.certified_by is None else f"{s.certified_by[0]}-{s.certified_by[1]}",
        s.error or "",
        s.reason or "",
    ]


def _csv_line(row: list) -> str:
    import csv
    import io

    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(row)
    return buf.getvalue()


def table(result: SweepResult, gate_failures: Sequence[str]) -> str:
    """The sweep for people: ranges, a summary, and one row per sample.

    Parameters
    ----------
    result : SweepResult
        The sweep's result.
    gate_failures : sequence of str
        The failed ``--require`` gates.

    Returns
    -------
    str
        The text.
    """
    from tabulate import tabulate

    sw = result.sweep
    s = summary(result)
    ranges = "; ".join(f"{p.address} = {p.lo:g} … {p.hi:g} ({p.count}, {p.spacing})" for p in sw.params)
    lines = [
        f"Sweep of '{sw.system['name']}' ({sw.system['source']}): {ranges}",
        f"{s['samples']} samples: {s['solved']} solved from scratch ({len(s['re_solved'])} re-solved where "
        f"tracking could not be certified), {s['tracked']} tracked and certified; {len(s['failed'])} failed; "
        f"{s['events']} events",
        "",
    ]
    rows = []
    for r in result.samples:
        c = r.counts
        rows.append(
            [
                r.index,
                *(f"{v:.6g}" for v in r.values),
                *(("-",) * 5 if c is None else (c.total, *c.verdicts)),
                r.method,
                "yes" if r.complete else "no",
                r.status if r.error is None else f"{r.status}: {r.error}",
            ]
        )
    lines.append(
        tabulate(
            rows,
            headers=[
                "index",
                *(p.address for p in sw.params),
                "total",
                *VERDICTS,
                "method",
                "complete",
                "status",
            ],
            disable_numparse=True,
        )
    )
    if result.events:
        lines += ["", "events:"]
        ev = []
        for e in result.events:
            what = (
                f"{e.classes} class(es) {e.change[0]} -> {e.change[1]}"
                if e.change
                else f"total {e.below.total} -> {e.above.total}, stable {e.below.verdict('stable')} -> "
                f"{e.above.verdict('stable')}"
            )
            ev.append(
                [
                    e.kind,
                    f"{e.parameter:.9g}",
                    f"±{e.tolerance / 2:.2g}",
                    f"{e.between[0]}-{e.between[1]}",
                    what,
                    "yes" if e.confirmed else "no",
                    e.note or "",
                ]
            )
        lines.append(
            tabulate(
                ev,
                headers=["kind", "parameter", "within", "between", "change", "confirmed", "note"],
                disable_numparse=True,
            )
        )
    for n in result.notes:
        lines.append(f"note: {n}")
    for g in gate_failures:
        lines.append(f"gate failed: {g}")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------ streaming
class Stream:
    """Writes the streamed formats record by record (flushed: a killed sweep keeps what it finished)
    to stdout or straight to the output file; the other formats are written once, atomically."""

    def __init__(self, sweep: Sweep, fmt: str, output: str | None, *, resume_from: int | None = None):
        import sys

        self.sweep, self.fmt, self.output = sweep, fmt, output
        self.fh: IO[str] | None = None
        if fmt not in STREAMED:
            return
        if output and output != "-":
            try:
                if resume_from is not None:
                    self.fh = open(output, "r+", encoding="utf-8")  # noqa: SIM115 - closed in close()
                    self.fh.seek(resume_from)
                    self.fh.truncate()
                else:
                    self.fh = open(output, "w", encoding="utf-8")  # noqa: SIM115
            except OSError as exc:
                raise UsageError(f"cannot write output file {output}: {exc.strerror}") from None
        else:
            self.fh = sys.stdout
        if resume_from is None:
            if fmt == "jsonl":
                self._write(json.dumps(sweep.header(), ensure_ascii=False) + "\n")
            else:
                self._write(_csv_line(csv_header(sweep)))

    def _write(self, text: str) -> None:
        import sys

        from nbody_eq.outputs import write_stdout

        assert self.fh is not None
        if self.fh is sys.stdout:
            write_stdout(text)  # a closed stdout or pipe is an error, not a silent exit 0
            return
        self.fh.write(text)
        self.fh.flush()

    def sample(self, s: SampleRecord) -> None:
        """Write one finished sample (JSON lines with its digest, or a CSV row); nothing for other formats.

        Parameters
        ----------
        s : SampleRecord
            The sample.
        """
        if self.fh is None:
            return
        if self.fmt == "jsonl":
            record = {"record": "sample", **s.as_dict()}
            record["digest"] = digest(self.sweep, record)
            self._write(json.dumps(record, allow_nan=False, ensure_ascii=False) + "\n")
        else:
            self._write(_csv_line(csv_row(s)))

    def finish(self, result: SweepResult, gate_failures: Sequence[str], code: int) -> None:
        """Write the end of the output: the events and the end record (JSON lines), or the whole document or
        table (other formats).

        Parameters
        ----------
        result : SweepResult
            The sweep's result.
        gate_failures : sequence of str
            The failed ``--require`` gates.
        code : int
            The exit code.
        """
        if self.fmt == "jsonl":
            for e in result.events:
                self._write(
                    json.dumps({"record": "event", **e.as_dict()}, allow_nan=False, ensure_ascii=False) + "\n"
                )
            self._write(json.dumps(end_record(result, gate_failures, code), ensure_ascii=False) + "\n")
        elif self.fmt not in STREAMED:
            from nbody_eq.render.documents import dumps
            from nbody_eq.render.emit import emit

            text = (
                dumps(document(result, gate_failures, code))
                if self.fmt == "json"
                else table(result, gate_failures)
            )
            emit(text, self.output)

    def close(self) -> None:
        """Close the output file (never standard output)."""
        import sys

        if self.fh is not None and self.fh is not sys.stdout:
            self.fh.close()
        self.fh = None


MAX_RESUME_BYTES = 2**30  # a partial JSON-lines output read back for --resume


def digest(sweep: Sweep, record: dict) -> str:
    """The ``digest`` of a streamed sample record: SHA-256 of this sweep's header and the record (without
    its digest), both as canonical JSON.  It ties the record to its sweep and its index and shows any
    later change to it (``--resume`` keeps no record whose digest differs); it is a check against edits
    and damage, not a signature: whoever can run this code can compute it.

    Parameters
    ----------
    sweep : Sweep
        The sweep.
    record : dict
        The sample record.

    Returns
    -------
    str
        Hexadecimal SHA-256.
    """
    import hashlib

    body = {k: v for k, v in record.items() if k != "digest"}
    text = json.dumps([sweep.header(), body], sort_keys=True, separators=(",", ":"), allow_nan=False,
                      ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


STATUSES = ("ok", "incomplete", "invalid", "failed")
METHODS = ("anchor", "re-solved", "tracked", "solved")


def inconsistency(sweep: Sweep, s: SampleRecord) -> str | None:
    """Why a sample record read back cannot be one this sweep wrote: its grid and values are this sweep's
    at its index, its status, method and completeness agree, its counts add up (the verdicts to the
    total, no family above it) and, in a one-parameter sweep, its points are its classes with these
    verdicts.  A cheap check of what a record says, beside its digest.

    Parameters
    ----------
    sweep : Sweep
        The sweep.
    s : SampleRecord
        The record read back.

    Returns
    -------
    str or None
        Why not, or None when it can be.
    """
    from nbody_eq.render.documents import number

    if s.grid != sweep.grid(s.index) or [number(v) for v in s.values] != [number(v) for v in
                                                                          sweep.values(s.index)]:
        return "its grid or parameter values are not this sweep's at that index"
    if s.status not in STATUSES or s.method not in METHODS or s.complete != (s.status == "ok"):
        return f"status {s.status!r}, method {s.method!r} and complete {s.complete} do not agree"
    c = s.counts
    if c is None:
        return None if s.status in ("invalid", "failed") and not s.points else "it has no counts"
    if sum(c.verdicts) != c.total or any(not 0 <= f <= c.total for f in c.families) or c.total < 0:
        return f"its counts do not add up (total {c.total}, verdicts {list(c.verdicts)})"
    if sweep.points:
        tally = [sum(p.verdict == v for p in s.points or ()) for v in VERDICTS]
        if len(s.points or ()) != c.total or tally != list(c.verdicts):
            return "its points are not its classes with their verdicts"
    return None


@dataclass(frozen=True)
class Resumable:
    """What ``--resume`` keeps of an interrupted output: its sample records 0..k−1 (sealed by their
    digests), where each one's line begins in the file (``offsets[i]``; ``offsets[k]``: where they
    end), and why it stopped before the records that follow, if there were any."""

    kept: tuple[SampleRecord, ...] = ()
    offsets: tuple[int, ...] = ()
    stopped: str | None = None

    @property
    def found(self) -> bool:
        """Whether the file is a partial output of this sweep (its header is this sweep's)."""
        return bool(self.offsets)


def read_partial(path: str, sweep: Sweep) -> Resumable:
    """The finished samples of an interrupted ``--format jsonl`` output of this same sweep: the longest
    prefix, in sample order, of sample records whose digest is right (:func:`digest`) and whose content
    is consistent (:func:`inconsistency`).  Read with the limits of a configuration file (a regular
    file, at most MAX_RESUME_BYTES); refused when the file is another sweep's.

    Parameters
    ----------
    path : str
        The output of the interrupted run.
    sweep : Sweep
        The sweep resumed.

    Returns
    -------
    Resumable
        The kept records (``Resumable()`` when nothing is found: no file, no header).
    """
    from nbody_eq.config import read_bounded_bytes

    if not Path(path).exists():
        return Resumable()
    data = read_bounded_bytes(path, limit=MAX_RESUME_BYTES, what="JSON-lines sweep output")
    kept: list[SampleRecord] = []
    offsets: list[int] = []
    offset = 0
    header_ok = False
    stopped = None
    for line in data.splitlines(keepends=True):
        if not line.endswith(b"\n"):
            break  # a half-written last line
        try:
            rec = json.loads(line)
        except ValueError:
            stopped = f"line {len(offsets) + 1} is not JSON"
            break
        if not header_ok:
            if not isinstance(rec, dict) or rec.get("schema") != SCHEMA or rec.get("record") != "sweep":
                raise UsageError(f"--resume: {path} is not a '{SCHEMA}' JSON-lines output")
            if rec != json.loads(json.dumps(sweep.header())):
                raise UsageError(
                    f"--resume: {path} belongs to another sweep (its header differs: file, "
                    "parameters, settings or version)"
                )
            header_ok = True
        elif not isinstance(rec, dict) or rec.get("record") != "sample":
            break  # the events and the end record are computed again
        elif rec.get("index") != len(kept):
            stopped = f"the record after sample {len(kept) - 1} is not sample {len(kept)}"
            break
        elif rec.get("digest") != digest(sweep, rec):
            stopped = f"the record of sample {len(kept)} does not match its digest (edited or damaged)"
            break
        else:
            try:
                record = SampleRecord.from_dict(rec)
                why = inconsistency(sweep, record)
            except (KeyError, TypeError, ValueError, IndexError) as exc:
                why = f"it is damaged ({exc.__class__.__name__}: {exc})"
            if why is not None:
                stopped = f"the record of sample {len(kept)} is inconsistent: {why}"
                break
            kept.append(record)
        offset += len(line)
        offsets.append(offset)
    if not header_ok:
        return Resumable()
    # offsets[i]: where the line of sample i begins (the header's end for sample 0)
    return Resumable(tuple(kept), tuple(offsets), stopped)
