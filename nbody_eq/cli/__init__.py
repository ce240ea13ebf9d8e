"""Command-line interface: ``nbody-eq describe | validate | solve | stability | plot | shell``.

Every command is a thin layer over the library (:mod:`nbody_eq.api`), imported only when it runs, so
that ``nbody-eq --help`` stays fast.  Exit codes (README, "Exit codes"): 0 complete and every gate
passed; 1 numerical failure or incomplete enumeration; 2 invalid input or usage; 3 a gate failed;
130 interrupted.  Results go to stdout (or ``-o``); progress and diagnostics to stderr.
"""

from __future__ import annotations

import importlib

import click

from nbody_eq import __version__

# name -> (module:attribute, one-line help shown by `nbody-eq --help` without importing the module)
COMMANDS = {
    "describe": ("nbody_eq.cli.describe:describe",
                 "The derived quantities: barycentres, B_ik, augmented inertias K(i), matrix A."),
    "validate": ("nbody_eq.cli.validate:validate", "Check configuration files; nothing is solved."),
    "solve": ("nbody_eq.cli.solve:solve", "Every equilibrium, with its stability verdict."),
    "stability": ("nbody_eq.cli.stability:stability",
                  "Explain the stability of equilibria: eigenvalues, frequencies, forces, springs."),
    "plot": ("nbody_eq.cli.plot:plot", "Draw an equilibrium (or the stable ones) in the orbit frame."),
    "sweep": ("nbody_eq.cli.sweep:sweep", "How the equilibria and their stability change with parameters."),
    "shell": ("nbody_eq.cli.shell:shell", "Speeds of a ball circling inside a rotating shell."),
}


class LazyGroup(click.Group):
    """A group whose subcommands are imported only when used (light start-up)."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        """The command names, in the order of ``--help``.

        Parameters
        ----------
        ctx : click.Context
            The group's context.

        Returns
        -------
        list of str
            The names.
        """
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        """A command, its module imported only now (``nbody-eq --help`` imports none of them).

        Parameters
        ----------
        ctx : click.Context
            The group's context.
        name : str
            The command's name.

        Returns
        -------
        click.Command or None
            The command, or None for an unknown name.
        """
        if name not in COMMANDS:
            return None
        module, attr = COMMANDS[name][0].split(":")
        return getattr(importlib.import_module(module), attr)

    def resolve_command(self, ctx: click.Context, args: list[str]):
        """The command named by ``args[0]``; an unknown name is a usage error naming the nearest command."""
        import difflib

        name = args[0] if args else ""
        if name not in COMMANDS and not name.startswith("-"):
            close = difflib.get_close_matches(name, list(COMMANDS), n=1, cutoff=0.6)
            hint = f"did you mean '{close[0]}'?" if close else f"the commands are {', '.join(COMMANDS)}"
            raise click.UsageError(f"no such command '{name}' ({hint})", ctx)
        return super().resolve_command(ctx, args)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The "Commands" section of ``--help`` from the short descriptions, without importing the commands.

        Parameters
        ----------
        ctx : click.Context
            The group's context.
        formatter : click.HelpFormatter
            The help being written.
        """
        with formatter.section("Commands"):
            formatter.write_dl([(name, short) for name, (_, short) in COMMANDS.items()])

    def invoke(self, ctx: click.Context):
        """Usage errors of the group itself (an unknown command, …) leave as one line, exit 2.

        Parameters
        ----------
        ctx : click.Context
            The group's context.

        Returns
        -------
        object
            What the command returns.
        """
        try:
            return super().invoke(ctx)
        except click.UsageError as exc:
            click.echo(f"nbody-eq: error: {' '.join(exc.format_message().split())}", err=True)
            ctx.exit(2)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="nbody-eq")
def main() -> None:
    """Equilibrium attitudes of multibody satellites in circular orbit (gravity gradient), their
    stability, and speeds of a ball in a rotating shell.

    Exit codes (every command): 0 success; 1 a numerical failure or an enumeration that could not be
    certified complete; 2 invalid input or usage; 3 a --require gate failed (solve, sweep); 130
    interrupted.  Each command's --help says which apply.

    \b
    Examples:
      nbody-eq describe configs/paper-3.3.yaml
      nbody-eq solve configs/paper-3.3.yaml
      nbody-eq solve configs/paper-3.3-all-branches.yaml --format json -o eq.json
      nbody-eq stability configs/paper-3.3-all-branches.yaml --from eq.json -e E0109
      nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1
    """
