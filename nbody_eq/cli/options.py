"""What every command shares: the option decorators (same names and choices everywhere), the one error
policy (one line ``nbody-eq: error: …`` on stderr, the exit codes of :mod:`nbody_eq.errors`), output
to stdout or an atomically written file, and ``-`` for standard input."""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, NoReturn

import click

from nbody_eq.errors import EXIT_INCOMPLETE, EXIT_INVALID, NbodyEqError, error_text
from nbody_eq.render.emit import emit  # noqa: F401 - the commands' one way to write an output

PREFIX = "nbody-eq"
ROW_FORMATS = ("table", "json", "jsonl", "csv")
FAMILY_NAMES = ("single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear", "spatial")


_EXCERPT_LINE = re.compile(r" +\d* \| ")  # a source line or its caret under an error (config.source_excerpt)


def error(message: str) -> None:
    """Print ``nbody-eq: error: …`` on stderr, one line per error.

    Parameters
    ----------
    message : str
        The message: each of its lines is one error (its runs of blanks joined); a source excerpt under
        an error (`` 3 | text`` and its caret) is kept as it is.
    """
    for line in str(message).splitlines() or [""]:
        if _EXCERPT_LINE.match(line):
            click.echo(line.rstrip(), err=True)
        elif line.strip():
            click.echo(f"{PREFIX}: error: {' '.join(line.split())}", err=True)


def warn(message: str) -> None:
    """One line ``nbody-eq: warning: …`` on stderr.

    Parameters
    ----------
    message : str
        The message (its lines and runs of blanks are joined into one line).
    """
    click.echo(f"{PREFIX}: warning: {' '.join(str(message).split())}", err=True)


def note(message: str) -> None:
    """One line ``nbody-eq: …`` on stderr (information, not a problem).

    Parameters
    ----------
    message : str
        The message (its lines and runs of blanks are joined into one line).
    """
    click.echo(f"{PREFIX}: {' '.join(str(message).split())}", err=True)


def fail(message: str, code: int = EXIT_INVALID) -> NoReturn:
    """Leave with one line on stderr and ``code``.

    Parameters
    ----------
    message : str
        Why (:func:`error`).
    code : int
        The exit code (default EXIT_INVALID).
    """
    error(message)
    sys.exit(code)


@contextmanager
def translated_warnings() -> Iterator[None]:
    """Every Python warning raised while a command runs (numpy's overflow or invalid-value RuntimeWarning, a
    library's UserWarning), also in its worker processes, leaves as one diagnostic line
    ``nbody-eq: warning: numerical problem: …`` (README, "Diagnostics"), once per place in the code —
    never as Python's two-line warning with a source line.

    Yields
    ------
    None
        While the command runs.
    """
    import warnings

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = " ".join(str(message).split())
        if issubclass(category, RuntimeWarning):
            text = f"numerical problem: {text}; values that depend on it may be inaccurate"
        warn(text)

    with warnings.catch_warnings():
        if not sys.warnoptions:  # python -W ... (e.g. -W error) decides for itself
            warnings.simplefilter("default")
        warnings.showwarning = show
        yield


class OneLineCommand(click.Command):
    """A command whose usage errors and library errors leave as one line on stderr (exit 2, or the
    error's own code), never as a usage block or a traceback."""

    def main(self, *args: Any, **kwargs: Any) -> Any:  # pragma: no cover - used by the console script
        """Run the command as the console script does (click's ``main``).

        Parameters
        ----------
        *args, **kwargs
            As for :meth:`click.Command.main`.

        Returns
        -------
        object
            What the command returns (it usually exits).
        """
        return super().main(*args, **kwargs)

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        """Parse the command line; a usage error leaves as one line (exit 2), never as a usage block.

        Parameters
        ----------
        ctx : click.Context
            The command's context.
        args : list of str
            The arguments.

        Returns
        -------
        list of str
            What click leaves unparsed.
        """
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            fail(exc.format_message())

    def invoke(self, ctx: click.Context) -> Any:
        """Run the command with warnings translated (:func:`translated_warnings`); every usage, library, file
        and numerical error leaves as one line with its exit code, an interrupt with 130.

        Parameters
        ----------
        ctx : click.Context
            The command's context.

        Returns
        -------
        object
            What the command returns.
        """
        try:
            with translated_warnings():
                return super().invoke(ctx)
        except click.UsageError as exc:
            fail(exc.format_message())
        except NbodyEqError as exc:
            fail(error_text(exc), exc.exit_code)
        except OSError as exc:  # a file that cannot be read or written
            fail(f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": "))
        except (ArithmeticError, ValueError) as exc:  # numerics out of range: still one line, exit 2
            fail(f"cannot evaluate: {type(exc).__name__}: {exc}")
        except Warning as exc:  # a warning made an error by python -W error
            fail(f"numerical problem: {exc}", EXIT_INCOMPLETE)
        except KeyboardInterrupt:
            click.echo("", err=True)
            error("interrupted")
            sys.exit(130)


def command(name: str, **kwargs: Any) -> Callable:
    """``click.command`` with the project's one-line error policy and ``-h``.

    Parameters
    ----------
    name : str
        The command's name.
    **kwargs
        As for :func:`click.command`.

    Returns
    -------
    callable
        The decorator.
    """
    kwargs.setdefault("context_settings", {"help_option_names": ["-h", "--help"]})
    return click.command(name, cls=OneLineCommand, **kwargs)


# ------------------------------------------------------------------------------------------ options
class FiniteFloat(click.ParamType):
    """A finite float (NaN and ±inf refused), optionally bounded below: ``minimum`` itself allowed unless
    ``open_minimum``.  The one type of every float option."""

    name = "float"

    def __init__(self, minimum: float | None = None, *, open_minimum: bool = False) -> None:
        self.minimum = minimum
        self.open_minimum = open_minimum

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        """The option's value as a finite float within the bounds.

        Parameters
        ----------
        value : object
            As typed (or a float already).
        param : click.Parameter or None
            The option, for the message.
        ctx : click.Context or None
            The context, for the message.

        Returns
        -------
        float
            The value (a usage error otherwise).
        """
        if isinstance(value, float):
            x = value
        else:
            try:
                x = float(value)
            except (TypeError, ValueError):
                self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(x):
            self.fail(f"{value!r} is not finite", param, ctx)
        if self.minimum is not None and (x < self.minimum or (self.open_minimum and x == self.minimum)):
            self.fail(f"must be {'>' if self.open_minimum else '>='} {self.minimum:g}, got {x:g}", param, ctx)
        return x


FLOAT = FiniteFloat()
POSITIVE = FiniteFloat(0.0, open_minimum=True)


FORMAT_WORDS = {"table": "a table for people", "json": "one JSON document", "jsonl": "JSON lines",
                "csv": "CSV"}
OUTPUT_HELP = ("Write to FILE instead of stdout (atomically: a killed run leaves the old file; a device or "
               "FIFO is written in place; checked before any work).")
FIGURE_HELP = ("Write the figure to FILE, in the format of its extension: .png, .svg or .pdf (atomically: a "
               "killed run leaves the old file; checked before any work).")
QUIET_HELP = "No progress messages on stderr (errors, warnings and notes are still printed)."


def output_options(formats: tuple[str, ...] = ROW_FORMATS, default: str = "table",
                   schemas: str = "docs/schema.md") -> Callable:
    """``--format`` and ``-o/--output``, worded the same in every command.

    Parameters
    ----------
    formats : tuple of str
        The formats offered.
    default : str
        The default format.
    schemas : str
        Where the formats' schemas are documented.

    Returns
    -------
    callable
        A decorator adding both options.
    """
    def decorate(f: Callable) -> Callable:
        f = output_path_option("-o", "--output", metavar="FILE", stdout=True, help=OUTPUT_HELP)(f)
        words = "; ".join(FORMAT_WORDS.get(name, name) for name in formats)
        return click.option("--format", "fmt", type=click.Choice(formats), default=default,
                            show_default=True, help=f"Output format: {words} (schemas: {schemas}).")(f)
    return decorate


class AliasedOption(click.Option):
    """An option with old names that are still accepted but not shown in ``--help`` (``hidden``)."""

    def __init__(self, *args: Any, hidden_names: tuple[str, ...] = (), **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.hidden_names = hidden_names

    def get_help_record(self, ctx: click.Context) -> tuple[str, str] | None:
        shown = self.opts
        self.opts = [o for o in self.opts if o not in self.hidden_names]
        try:
            return super().get_help_record(ctx)
        finally:
            self.opts = shown


def stable_only_option(help: str) -> Callable:
    """``--stable-only``, the one name of "only the stable equilibria" (``plot --stable`` still accepted)."""
    return click.option("--stable-only", "--stable", "stable_only", is_flag=True, cls=AliasedOption,
                        hidden_names=("--stable",), help=help)


def output_path_option(*names: str, metavar: str, help: str, required: bool = False,
                       stdout: bool = False) -> Callable:
    """An output-path option, checked as soon as the command line is read, before any work
    (:func:`nbody_eq.outputs.check_output`: no directory, its directory exists and is writable, …).

    Parameters
    ----------
    *names : str
        The option's names.
    metavar : str
        Its metavariable in ``--help``.
    help : str
        Its help text.
    required : bool
        Whether it must be given.
    stdout : bool
        The option's absence (or ``-``) means standard output, which must then be open.

    Returns
    -------
    callable
        A decorator adding the option.
    """
    def check(ctx: click.Context, param: click.Parameter, value: str | None) -> str | None:
        from nbody_eq.outputs import OutputError, check_output

        if value is None and not stdout:  # an optional extra output (--plot) that was not asked for
            return value
        try:
            check_output(value, option=param.opts[0])
        except OutputError as exc:
            raise click.UsageError(str(exc)) from None
        return value

    return click.option(*names, type=click.Path(), metavar=metavar, required=required, help=help,
                        callback=check)


def seed_option(f: Callable) -> Callable:
    """``--seed``: the seed of the homotopy solver (the equilibria and their ids do not depend on it).

    Parameters
    ----------
    f : callable
        The command function.

    Returns
    -------
    callable
        ``f`` with the option added.
    """
    return click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True,
                        help="Seed of the homotopy solver (the equilibria and their ids do not depend on "
                             "it).")(f)


def seed_given() -> bool:
    """Whether the running command's ``--seed`` was given on the command line (not its default).

    Returns
    -------
    bool
        Whether it was.
    """
    ctx = click.get_current_context(silent=True)
    return ctx is not None and ctx.get_parameter_source("seed") is click.core.ParameterSource.COMMANDLINE


def check_ids(ids: tuple[str, ...]) -> None:
    """Refuse, before any work, an ``--equilibrium`` that is no equilibrium id at all (whether it is listed
    is known only after the solve).

    Parameters
    ----------
    ids : tuple of str
        The ids given.

    Raises
    ------
    UsageError
        For the first that is no id.
    """
    from nbody_eq.equilibria.enumerate import id_of
    from nbody_eq.errors import UsageError

    for wanted in ids:
        if id_of(wanted) is None:
            raise UsageError(f"--equilibrium: '{wanted}' is not an equilibrium id (E0018, e18 or 18)")


def family_options(f: Callable) -> Callable:
    """``--family`` (repeatable listing filter), ``--spatial/--no-spatial`` and ``--skip``.

    Parameters
    ----------
    f : callable
        The command function.

    Returns
    -------
    callable
        ``f`` with the option added.
    """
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
    """``--max-equilibria``: the most attitude tuples a solve may build.

    Parameters
    ----------
    f : callable
        The command function.

    Returns
    -------
    callable
        ``f`` with the option added.
    """
    from nbody_eq.equilibria.budget import MAX_EQUILIBRIA

    return click.option("--max-equilibria", type=click.IntRange(1), default=None, metavar="N",
                        help=f"Most attitude tuples a solve may build, over all families (default "
                             f"{MAX_EQUILIBRIA:,}, lowered to what fits the memory); a family that would "
                             "exceed it is not enumerated: a diagnostic and exit 1.")(f)


def quiet_option(f: Callable) -> Callable:
    """``-q/--quiet``: no progress messages on stderr.

    Parameters
    ----------
    f : callable
        The command function.

    Returns
    -------
    callable
        ``f`` with the option added.
    """
    return click.option("-q", "--quiet", is_flag=True, help=QUIET_HELP)(f)


def proof_budget_option(f: Callable) -> Callable:
    """``--proof-budget N``: box evaluations the as-built proof of completeness may spend.

    Parameters
    ----------
    f : callable
        The command function.

    Returns
    -------
    callable
        ``f`` with the option added.
    """
    return click.option("--proof-budget", "proof_budget", type=click.IntRange(1, 10**9), default=None,
                        metavar="N",
                        help="A file with a joint 'built': boxes of joint angles the proof of completeness "
                             "may evaluate (default 150000; the proof says when it ran out, and the search's "
                             "points are listed instead).")(f)


def from_option(f: Callable) -> Callable:
    """``--from``: reuse a saved ``solve --format json`` result instead of solving again.

    Parameters
    ----------
    f : callable
        The command function.

    Returns
    -------
    callable
        ``f`` with the option added.
    """
    return click.option("--from", "saved", type=click.Path(dir_okay=False), metavar="RESULTS.json",
                        help="Reuse a saved 'nbody-eq solve --format json' result instead of solving again "
                             "(refused when it belongs to another system; every equilibrium in it is "
                             "verified against the config first).")(f)


PROGRESS_DELAY_ENV = "NBODY_EQ_PROGRESS_DELAY"
PROGRESS_DELAY = 5.0  # seconds of work before the first progress line: quick work stays silent


def progress_delay() -> float:
    """The delay before the first progress line: ``$NBODY_EQ_PROGRESS_DELAY`` seconds, default
    ``PROGRESS_DELAY``.

    Returns
    -------
    float
        Seconds.

    Raises
    ------
    UsageError
        When the variable is not a number ≥ 0.
    """
    import os

    from nbody_eq.errors import UsageError

    text = os.environ.get(PROGRESS_DELAY_ENV)
    if text is None or not text.strip():
        return PROGRESS_DELAY
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value >= 0.0:
        raise UsageError(f"{PROGRESS_DELAY_ENV}: expected a number of seconds >= 0, found {text!r}")
    return value


class Progress:
    """Progress messages on stderr: nothing during the first ``delay`` seconds (default
    :func:`progress_delay`), then a rewritten line when stderr is a terminal, or plain lines when it
    is not — a message of a new kind (another stage of the work) at once, repeats of one kind (the
    same words, other numbers) at most one per ``min_interval``; nothing with ``quiet``.  Never on
    stdout.  ``clock`` (seconds, monotonic) is for tests."""

    def __init__(self, quiet: bool = False, *, min_interval: float = 2.0, delay: float | None = None,
                 clock: Callable[[], float] | None = None):
        import time

        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.min_interval = min_interval
        self.delay = progress_delay() if delay is None else float(delay)
        self._clock = clock or time.monotonic
        self._start = self._clock()
        self._last: float | None = None  # when the last plain line was written
        self._kind: str | None = None  # and its kind
        self._open = False

    def __call__(self, message: str) -> None:
        if self.quiet:
            return
        now = self._clock()
        if now - self._start < self.delay:
            return
        if self.tty:
            click.echo(f"\r\033[K{PREFIX}: {message}", err=True, nl=False)
            self._open = True
        else:
            import re

            kind = re.sub(r"\d+(\.\d*)?", "#", message)
            if kind != self._kind or self._last is None or now - self._last >= self.min_interval:
                click.echo(f"{PREFIX}: {message}", err=True)
                self._last, self._kind = now, kind

    def done(self) -> None:
        if self._open:
            click.echo("\r\033[K", err=True, nl=False)
            self._open = False
