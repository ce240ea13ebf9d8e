"""Error types with a stable mapping to exit codes (see README, "Exit codes")."""

from __future__ import annotations

EXIT_OK = 0
EXIT_INCOMPLETE = 1  # a numerical failure or an enumeration that could not be certified complete
EXIT_INVALID = 2  # invalid input or usage
EXIT_GATE = 3  # a --require gate failed


class NbodyEqError(Exception):
    """Base class of every error this package raises on purpose."""

    exit_code = EXIT_INVALID


class ConfigError(NbodyEqError):
    """An invalid configuration: names the file, the field path, what was found and what was expected."""

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        self.file = file
        self.field = field
        self.detail = message
        super().__init__(self.one_line())

    def one_line(self) -> str:
        """The message without the program's prefix: ``FILE: field: what was expected``.

        Returns
        -------
        str
            One line.
        """
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join([*parts, self.detail])


class UsageError(NbodyEqError):
    """A call that cannot be carried out as asked: an unknown family, equilibrium id or joint name, a
    saved result that belongs to another system, …"""
