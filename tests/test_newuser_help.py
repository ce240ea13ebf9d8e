"""Issue 23, item 7: help and conventions the same in every command."""

import json
import re

import click
import pytest
from click.testing import CliRunner

from nbody_eq.cli import COMMANDS, main
from nbody_eq.cli.options import FIGURE_HELP, OUTPUT_HELP, QUIET_HELP


def commands() -> dict[str, click.Command]:
    ctx = click.Context(main)
    return {name: main.get_command(ctx, name) for name in COMMANDS}


def option(cmd: click.Command, name: str) -> click.Option | None:
    return next((p for p in cmd.params if isinstance(p, click.Option) and name in p.opts), None)


def run(*args, **kwargs):
    return CliRunner().invoke(main, [str(a) for a in args], **kwargs)


def test_quiet_format_and_output_are_worded_the_same_in_every_command():
    formats = []
    for name, cmd in commands().items():
        quiet = option(cmd, "--quiet")
        assert quiet is not None and "-q" in quiet.opts and quiet.help == QUIET_HELP, name
        out = option(cmd, "-o")
        assert out is not None and "--output" in out.opts, name
        assert out.help == (FIGURE_HELP if name == "plot" else OUTPUT_HELP), name
        fmt = option(cmd, "--format")
        if name != "plot":
            assert fmt is not None, name
            formats.append(re.sub(r"\(schemas: [^)]*\)", "", fmt.help))
    assert len(set(formats)) == 1 and formats[0].startswith("Output format: a table for people")


def test_the_quiet_option_is_shown_in_every_help():
    for name in COMMANDS:
        text = run(name, "--help").output
        assert re.search(r"-q, --quiet\s+No progress messages", text), name


def test_exit_codes_in_every_help():
    for name in [*COMMANDS, None]:
        text = " ".join(run(*([name] if name else []), "--help").output.split())
        m = re.search(r"Exit codes[^:]*: (.+?)(\.|$)", text)
        assert m, name
        codes = {int(c) for c in re.findall(r"(?:^|; )(\d+) ", m[1])}
        assert {0, 2} <= codes, (name, m[1])


def test_plot_and_solve_share_the_name_stable_only_and_plot_stable_still_works(tmp_path):
    cmds = commands()
    for name in ("plot", "solve"):
        opt = option(cmds[name], "--stable-only")
        assert opt is not None and opt.name == "stable_only"
    plot_help = run("plot", "--help").output
    assert "--stable-only" in plot_help and not re.search(r"--stable(?![-\w])", plot_help)  # alias hidden
    out = tmp_path / "g.png"
    for flag in ("--stable", "--stable-only"):  # the old name parses to the same parameter
        ctx = cmds["plot"].make_context("plot", ["configs/paper-3.3.yaml", flag, "-o", str(out)])
        assert ctx.params["stable_only"] is True


def test_unknown_command_suggests_the_nearest():
    result = run("solv", "configs/paper-3.3.yaml")
    assert result.exit_code == 2
    assert result.stderr.strip() == "nbody-eq: error: no such command 'solv' (did you mean 'solve'?)"
    far = run("zzzz")
    assert far.exit_code == 2 and "the commands are describe, validate, solve" in far.stderr


BOWL = "r,h\n" + "".join(f"{r / 20},{(r / 20) ** 2}\n" for r in range(21))


def test_profile_table_dash_reads_stdin(tmp_path):
    path = tmp_path / "bowl.csv"
    path.write_text(BOWL)
    base = ["shell", "--surface", "profile", "--r", "0.4", "--format", "json"]
    from_file = run(*base, "--profile-table", path)
    from_stdin = run(*base, "--profile-table", "-", input=BOWL)
    assert from_file.exit_code == 0 and from_stdin.exit_code == 0, from_stdin.output
    a, b = json.loads(from_file.stdout), json.loads(from_stdin.stdout)
    assert a["rows"] == b["rows"] and a["rows"][0]["rpm"] > 0
    assert run(*base, "--profile-table", "-", input="r,h\n").exit_code == 2  # checked like a file


@pytest.mark.parametrize("short,long,value", [
    (["--r"], ["--contact-radius"], "0.1"),
    (["--g"], ["--gravity"], "3.7"),
])
def test_one_letter_long_options_have_descriptive_names(short, long, value):
    base = ["shell", "--surface", "paraboloid", "--focal-length", "0.25", "--format", "json"]
    extra = [] if short == ["--r"] else ["--r", "0.1"]
    a = run(*base, *extra, *short, value)
    b = run(*base, *extra, *long, value)
    assert a.exit_code == 0 and a.stdout == b.stdout
    default = run(*base, "--r", "0.1")
    assert (a.stdout != default.stdout) == (short != ["--r"] or value != "0.1")


def test_semi_axes_have_descriptive_names():
    base = ["shell", "--surface", "ellipsoid", "--r", "0.1", "--format", "json"]
    a = run(*base, "--a", "0.2", "--b", "0.3")
    b = run(*base, "--semi-axis-a", "0.2", "--semi-axis-b", "0.3")
    assert a.exit_code == 0 and a.stdout == b.stdout
    assert "--semi-axis-a" in run("shell", "--help").output
    wrong = run("shell", "--surface", "profile", "--profile-poly", "0,0,1", "--r", "0.1", "--semi-axis-a", "1")
    assert wrong.exit_code == 2 and "--semi-axis-a does not apply" in wrong.stderr
