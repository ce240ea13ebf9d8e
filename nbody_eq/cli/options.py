"""What every command shares: the option decorators (same names and choices everywhere), the one error
policy (one line ``nbody-eq: error: …`` on stderr, the exit codes of :mod:`nbody_eq.errors`), output
to stdout or an atomically written file, and ``-`` for standard input."""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

import click

from nbody_eq.errors import EXIT_INVALID, NbodyEqError

PREFIX = "nbody-eq"
ROW_FORMATS = ("table", "json", "jsonl", "csv")
FAMILY_NAMES = ("single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear", "spatial")


def error(message: str) -> None:
    """One line on stderr with the project's prefix (several lines are joined)."""
    click.echo(f"{PREFIX}: error: {' '.join(str(message).split())}", err=True)


def warn(message: str) -> None:
    click.echo(f"{PREFIX}: warning: {' '.join(str(message).split())}", err=True)


def note(message: str) -> None:
    click.echo(f"{PREFIX}: {' '.join(str(message).split())}", err=True)


def fail(message: str, code: int = EXIT_INVALID) -> NoReturn:
    """Leave with one line on stderr and ``code``."""
    error(message)
    sys.exit(code)


class OneLineCommand(click.Command):
    """A command whose usage errors and library errors leave as one line on stderr (exit 2, or the
    error's own code), never as a usage block or a traceback."""

    def main(self, *args: Any, **kwargs: Any) -> Any:  # pragma: no cover - used by the console script
        return super().main(*args, **kwargs)

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            fail(exc.format_message())

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except click.UsageError as exc:
            fail(exc.format_message())
        except NbodyEqError as exc:
            fail(str(exc), exc.exit_code)
        except OSError as exc:  # a file that cannot be read or written
            fail(f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": "))
        except (ArithmeticError, ValueError) as exc:  # numerics out of range: still one line, exit 2
            fail(f"cannot evaluate: {type(exc).__name__}: {exc}")
        except KeyboardInterrupt:
            click.echo("", err=True)
            error("interrupted")
            sys.exit(130)


def command(name: str, **kwargs: Any) -> Callable:
    """``click.command`` with the project's one-line error policy and ``-h``."""
    kwargs.setdefault("context_settings", {"help_option_names": ["-h", "--help"]})
    return click.command(name, cls=OneLineCommand, **kwargs)


# ------------------------------------------------------------------------------------------ options
def output_options(formats: tuple[str, ...] = ROW_FORMATS, default: str = "table") -> Callable:
    """``--format`` and ``-o/--output``."""
    def decorate(f: Callable) -> Callable:
        f = click.option("-o", "--output", type=click.Path(dir_okay=False), metavar="FILE",
                         help="Write to FILE (atomically: a killed run leaves the old file) instead of "
                              "stdout.")(f)
        return click.option("--format", "fmt", type=click.Choice(formats), default=default,
                            show_default=True, help="Tables for people; JSON, JSON lines or CSV for "
                                                    "machines (schemas: docs/schema.md).")(f)
    return decorate


def seed_option(f: Callable) -> Callable:
    return click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True,
                        help="Seed of the homotopy solver (the equilibria and their ids do not depend on "
                             "it).")(f)


def seed_given() -> bool:
    """Whether the running command's ``--seed`` was given on the command line (not its default)."""
    ctx = click.get_current_context(silent=True)
    return ctx is not None and ctx.get_parameter_source("seed") is click.core.ParameterSource.COMMANDLINE


def check_ids(ids: tuple[str, ...]) -> None:
    """Refuse, before any work, an ``--equilibrium`` that is no equilibrium id at all (whether it is
    listed is known only after the solve)."""
    from nbody_eq.equilibria.enumerate import id_of
    from nbody_eq.errors import UsageError

    for wanted in ids:
        if id_of(wanted) is None:
            raise UsageError(f"--equilibrium: '{wanted}' is not an equilibrium id (E0018, e18 or 18)")


def family_options(f: Callable) -> Callable:
    """``--family`` (repeatable listing filter) and ``--spatial/--no-spatial``."""
    f = click.option("--skip", "skip", multiple=True, type=click.Choice(FAMILY_NAMES[1:]),
                     help="Do not search this family at all (repeatable), to save time; ids are then "
                          "numbered over the searched families (skipping spatial changes no other id).")(f)
    f = click.option("--spatial/--no-spatial", "spatial", default=None,
                     help="Search (or skip) the fully three-dimensional equilibria; default: searched for "
                          "2 bodies (and for 3 when --family spatial is given); 3 bodies take minutes.")(f)
    return click.option("--family", "families", multiple=True, type=click.Choice(FAMILY_NAMES),
                        help="List only equilibria of this family (repeatable). Ids stay those of the "
                             "full set.")(f)


def limit_option(f: Callable) -> Callable:
    from nbody_eq.equilibria.budget import MAX_EQUILIBRIA

    return click.option("--max-equilibria", type=click.IntRange(1), default=None, metavar="N",
                        help=f"Most attitude tuples a solve may build, over all families (default "
                             f"{MAX_EQUILIBRIA:,}, lowered to what fits the memory); a family that would "
                             "exceed it is not enumerated: a diagnostic and exit 1.")(f)


def quiet_option(f: Callable) -> Callable:
    return click.option("-q", "--quiet", is_flag=True, help="No progress messages on stderr.")(f)


def from_option(f: Callable) -> Callable:
    return click.option("--from", "saved", type=click.Path(dir_okay=False), metavar="RESULTS.json",
                        help="Reuse a saved 'nbody-eq solve --format json' result instead of solving again "
                             "(refused when it belongs to another system; every equilibrium in it is "
                             "verified against the config first).")(f)


# ------------------------------------------------------------------------------------------ output
def emit(text: str, output: str | None) -> None:
    """Write ``text`` to stdout, or to ``output`` atomically (temporary file in the same directory,
    then a rename): a killed run never leaves a 0-byte or half-written file in place of the old one."""
    if not output or output == "-":
        click.echo(text, nl=False)
        return
    target = Path(output)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or ".")
    except OSError as exc:
        fail(f"cannot write output file {output}: {exc.strerror}")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        fail(f"cannot write output file {output}: {exc.strerror}")
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class Progress:
    """Progress messages on stderr: a rewritten line when stderr is a terminal, sparse plain lines when
    it is not, nothing with ``quiet``.  Never on stdout."""

    def __init__(self, quiet: bool = False, *, min_interval: float = 2.0):
        import time

        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.min_interval = min_interval
        self._clock = time.monotonic
        self._last = self._clock()  # plain lines only once the work has taken min_interval
        self._open = False

    def __call__(self, message: str) -> None:
        if self.quiet:
            return
        now = self._clock()
        if self.tty:
            click.echo(f"\r\033[K{PREFIX}: {message}", err=True, nl=False)
            self._open = True
        elif now - self._last >= self.min_interval:
            click.echo(f"{PREFIX}: {message}", err=True)
            self._last = now

    def done(self) -> None:
        if self._open:
            click.echo("\r\033[K", err=True, nl=False)
            self._open = False
