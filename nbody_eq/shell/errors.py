"""The one error type of :mod:`nbody_eq.shell`: bad input, or a question without an answer."""

from __future__ import annotations

from nbody_eq.errors import EXIT_INVALID, NbodyEqError


class ShellError(NbodyEqError):
    """Bad input or a question without an answer; the message is one line meant for the user.

    Exit code 2 (``nbody_eq.errors.EXIT_INVALID``) like every invalid-input error of the package."""

    exit_code = EXIT_INVALID
