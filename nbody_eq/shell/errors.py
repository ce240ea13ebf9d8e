"""The one error type of :mod:`nbody_eq.shell`: bad input, or a question without an answer."""

from __future__ import annotations

from nbody_eq.errors import EXIT_INVALID, NbodyEqError


class ShellError(NbodyEqError):
    """Bad input or a question without an answer; the message is one line meant for the user.

    Exit code 2 (``nbody_eq.errors.EXIT_INVALID``) like every invalid-input error of the package."""

    exit_code = EXIT_INVALID


#: What evaluating the physics at one radius raises where it has no answer there: no orbit
#: (:class:`ShellError`), a value beyond the floating-point range (``ArithmeticError``: numpy's
#: FloatingPointError under ``np.errstate(**RAISE)``, OverflowError, ZeroDivisionError), a math
#: domain error (``ValueError``).
NO_VALUE = (ShellError, ValueError, ArithmeticError)

#: numpy's error state while the shell computes: overflow, invalid values and division by zero raise
#: (and are then one of NO_VALUE); underflow to zero is harmless and stays silent, as numpy's default.
RAISE = {"over": "raise", "invalid": "raise", "divide": "raise", "under": "ignore"}


def no_value(exc: Exception, r: float | None = None) -> ShellError:
    """``exc`` (one of :data:`NO_VALUE`) as the one-line :class:`ShellError` the user sees."""
    if isinstance(exc, ShellError):
        return exc
    where = f" at r = {r:g} m" if r is not None else ""
    if isinstance(exc, ArithmeticError):
        detail = exc.args[-1] if exc.args and isinstance(exc.args[-1], str) else str(exc)  # (34, '...')
        return ShellError(f"cannot evaluate{where}: a value is beyond the floating-point range ({detail}); "
                          "the inputs are too large or too small")
    return ShellError(f"cannot evaluate{where}: {exc}")
