"""Emission of a rendered output: standard output or a file, by the rules of :mod:`nbody_eq.outputs`."""

from __future__ import annotations


def emit(text: str, output: str | None) -> None:
    """Write ``text`` to stdout (``output`` None or ``-``) or to the file ``output``.

    A regular file is written atomically, a device or FIFO in place, never over a directory
    (:mod:`nbody_eq.outputs`).

    Parameters
    ----------
    text : str
        The whole rendered output.
    output : str or None
        The output path; None or ``-`` for standard output.

    Raises
    ------
    OutputError
        When the output cannot be written (:class:`~nbody_eq.outputs.OutputError`).
    """
    from nbody_eq.outputs import write_output, write_stdout

    if not output or output == "-":
        write_stdout(text)
    else:
        write_output(output, text)
