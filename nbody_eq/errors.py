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
    """An invalid configuration: names the file, the position in it (line and column, from 1, when the
    text was YAML), the field path, what was found and what was expected.  One error, or several
    (``errors``, sorted by position: every error of a file found in one pass)."""

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None,
                 line: int | None = None, column: int | None = None, excerpt: tuple[str, ...] = ()):
        self.file = file
        self.field = field
        self.detail = message
        self.line = line
        self.column = column
        self.excerpt = excerpt  # the source line and a caret under the column (YAML syntax errors)
        self.errors: tuple[ConfigError, ...] = (self,)
        super().__init__(self.one_line())

    @classmethod
    def several(cls, errors: list[ConfigError], more: int = 0) -> ConfigError:
        """One error that stands for ``errors`` (the first gives file, field and detail) and, when
        ``more`` > 0, says how many more were found and not listed."""
        if len(errors) == 1 and not more:
            return errors[0]
        first = errors[0]
        combined = cls(first.detail, file=first.file, field=first.field, line=first.line,
                       column=first.column, excerpt=first.excerpt)
        if more:
            errors = [*errors, cls(f"{more} more error(s) not listed", file=first.file)]
        combined.errors = tuple(errors)
        combined.args = ("\n".join(e.one_line() for e in errors),)
        return combined

    def one_line(self) -> str:
        """The message without the program's prefix: ``FILE:LINE:COL: field: detail``.

        Returns
        -------
        str
            One line, without the parts that are not known.
        """
        where = self.file or ""
        if where and self.line is not None:
            where += f":{self.line}:{self.column}"
        return ": ".join(p for p in (where, self.field, self.detail) if p)

    def report(self) -> str:
        """Every error, one line each, each followed by its source excerpt when it has one."""
        return "\n".join("\n".join((e.one_line(), *e.excerpt)) for e in self.errors)


def error_text(exc: BaseException) -> str:
    """What the command line prints for ``exc``: :meth:`ConfigError.report` for a configuration error
    (one line per error, with excerpts), ``str(exc)`` otherwise."""
    return exc.report() if isinstance(exc, ConfigError) else str(exc)


class UsageError(NbodyEqError):
    """A call that cannot be carried out as asked: an unknown family, equilibrium id or joint name, a
    saved result that belongs to another system, …"""
