"""``nbody-eq sweep CONFIG --vary ADDRESS=lo:hi:count``: how the equilibria and their stability change
with one or two design parameters (docs/sweep.md)."""

from __future__ import annotations

import sys

import click

from nbody_eq.cli.options import (
    POSITIVE,
    Progress,
    command,
    error,
    note,
    output_options,
    output_path_option,
    proof_budget_option,
    quiet_option,
    seed_option,
    warn,
)


@command("sweep")
@click.argument("config", type=click.Path(dir_okay=False))
@click.option(
    "--vary",
    "varies",
    multiple=True,
    required=True,
    metavar="ADDRESS=lo:hi:count[:log]",
    help="A numeric field of the file by name and its range, e.g. 'bodies.tip.mass=1:20:96', "
    "'joints.j1.points[1][2]=0.5:3:64', 'orbit.period=5000:7000:11', "
    "'bodies.b1.inertia[0]=1:100:50:log'. Once or twice.",
)
@output_options()
@output_path_option(
    "--plot",
    "plot",
    metavar="FILE.png",
    help="Draw the bifurcation diagram (one parameter) or the map of stable counts (two); "
    "needs pip install 'nbody-eq[plot]'.",
)
@click.option(
    "--coordinate",
    default=None,
    metavar="COORD",
    help="What the curves show against the parameter: tilt:BODY[:eK] (default: tilt of the first "
    "body's e1 from the local vertical), roll|pitch|yaw:BODY, R:BODY[r][c].",
)
@click.option(
    "--no-track",
    "no_track",
    is_flag=True,
    help="Solve every sample from scratch instead of tracking between solved samples.",
)
@click.option(
    "--anchor-every",
    type=click.IntRange(1, 10_000),
    default=None,
    metavar="K",
    help="Solve every K-th sample from scratch and track the ones between (default 16).",
)
@click.option("--no-events", "no_events", is_flag=True, help="Do not locate events between samples.")
@click.option(
    "--event-tol",
    type=POSITIVE,
    default=None,
    metavar="X",
    help="Locate events to X (parameter units); default: 1e-3 of the gap between two samples.",
)
@click.option(
    "--jobs", "-j", type=click.IntRange(1, 64), default=1, show_default=True, help="Local worker processes."
)
@click.option(
    "--dask-scheduler",
    "dask_scheduler",
    default=None,
    metavar="ADDRESS",
    help="Farm the samples out to an existing Dask cluster (tcp://host:8786); needs "
    "pip install 'nbody-eq[cluster]'.",
)
@click.option(
    "--resume",
    is_flag=True,
    help="Continue an interrupted '--format jsonl -o FILE' sweep: keep its finished samples whose "
    "records are intact (their digests), compute the rest.",
)
@click.option(
    "--require",
    "require",
    multiple=True,
    metavar="GATE[@lo:hi]",
    help="Gate on every sample (or those with the first parameter in lo..hi): 'stable', 'complete' "
    "or 'count:FAMILY>=N'. A failed gate makes the exit code 3.",
)
@seed_option
@click.option(
    "--spatial/--no-spatial",
    "spatial",
    default=None,
    help="Search (or skip) the fully three-dimensional equilibria at every solved sample; default: as solve.",
)
@proof_budget_option
@quiet_option
def sweep(
    config: str,
    varies: tuple[str, ...],
    fmt: str,
    output: str | None,
    plot: str | None,
    coordinate: str | None,
    no_track: bool,
    anchor_every: int | None,
    no_events: bool,
    event_tol: float | None,
    jobs: int,
    dask_scheduler: str | None,
    resume: bool,
    require: tuple[str, ...],
    seed: int,
    spatial: bool | None,
    proof_budget: int | None,
    quiet: bool,
) -> None:
    """Follow every equilibrium of CONFIG while one or two numeric fields vary: per sample the number
    of equilibria per family and per verdict and whether the enumeration is complete; for one
    parameter also the curves (a coordinate against the parameter, by verdict) and the events — folds,
    pitchforks, stability changes — located by bisection.

    Samples are solved from scratch on a coarse grid and where tracking fails; the samples between are
    tracked by continuation and accepted only when certified against the solved neighbours
    (docs/sweep.md). JSON lines and CSV stream out as samples finish; --resume continues a killed
    '--format jsonl -o FILE' run.

    Exit codes: 0 every sample complete and every gate passed; 1 some sample incomplete or failed
    numerically; 2 invalid input (or a sample whose values make the file invalid); 3 a gate failed;
    130 interrupted.

    \b
    Examples:
      nbody-eq sweep configs/paper-3.6.yaml --vary 'joints.j1.points[0][1]=0:2:41'
      nbody-eq sweep sat.yaml --vary 'bodies.tip.mass=1:20:96' --format csv -o map.csv --plot map.png
      nbody-eq sweep sat.yaml --vary 'bodies.tip.mass=1:20:32' --vary 'joints.j1.points[1][2]=0.5:3:16'
      nbody-eq sweep sat.yaml --vary 'orbit.period=5000:7000:5' --require 'stable@5000:6000'
      nbody-eq sweep sat.yaml --vary 'bodies.tip.mass=1:20:200' --format jsonl -o map.jsonl --resume
    """
    from nbody_eq.errors import UsageError
    from nbody_eq.gates import SweepGate
    from nbody_eq.sweep.executors import make_executor
    from nbody_eq.sweep.output import STREAMED, Resumable, Stream, read_partial
    from nbody_eq.sweep.run import DEFAULT_ANCHOR_EVERY, Settings, first_recomputed, make_sweep, run_sweep

    try:
        gates = tuple(SweepGate.parse(g) for g in require)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--require") from None
    if dask_scheduler is not None and not dask_scheduler.strip():
        raise UsageError("--dask-scheduler: expected the address of a Dask scheduler (tcp://host:8786); "
                         "found an empty string (leave the option out to run locally)")
    if dask_scheduler and jobs > 1:
        raise UsageError("give either --jobs or --dask-scheduler, not both")
    if no_track and anchor_every is not None:
        raise UsageError("--anchor-every has no meaning with --no-track")
    if no_events and event_tol is not None:
        raise UsageError("--event-tol has no meaning with --no-events")
    if resume and (fmt != "jsonl" or not output or output == "-"):
        raise UsageError("--resume needs --format jsonl and -o FILE (the partial output to continue)")
    if plot:
        from nbody_eq.render.figures import output_format, pyplot

        output_format(plot)
        pyplot()  # a missing matplotlib is an error before the work, not after
    settings = Settings(
        track=not no_track,
        anchor_every=anchor_every or DEFAULT_ANCHOR_EVERY,
        events=not no_events,
        event_tol=event_tol,
        coordinate=coordinate,
        seed=seed,
        spatial=spatial,
        proof_budget=proof_budget,
    )
    sw = make_sweep(config, varies, settings)
    resumed = read_partial(output, sw) if resume else Resumable()
    if resume and not resumed.found:
        note(f"{output}: nothing to resume; starting the sweep afresh")
    if resumed.stopped:
        note(f"{output}: {resumed.stopped}; it and the samples after it are computed again")
    # the samples from the resume anchor on are computed again and replace the file's
    first = first_recomputed(sw, len(resumed.kept))
    progress = Progress(quiet)
    stream = Stream(sw, fmt, output, resume_from=resumed.offsets[first] if resumed.found else None)
    try:
        with make_executor(jobs, dask_scheduler) as ex:
            result = run_sweep(sw, ex, on_sample=stream.sample, progress=progress, kept=resumed.kept)
    except KeyboardInterrupt:
        progress.done()
        stream.close()
        error(
            "interrupted"
            + (
                f"; the finished samples are in {output} (continue with --resume)"
                if fmt in STREAMED and output
                else ""
            )
        )
        sys.exit(130)
    progress.done()
    failures = [w for g in gates if (w := g.check(result.samples))]
    code = result.exit_code(failures)
    for s in result.samples:
        if s.error:
            warn(f"sample {s.index} ({', '.join(f'{v:.12g}' for v in s.values)}) {s.status}: {s.error}")
    for n in result.notes:
        note(n)
    for f in failures:
        note(f"gate failed: {f}")
    try:
        stream.finish(result, failures, code)
    finally:
        stream.close()
    if plot:
        from nbody_eq.render.sweep_figures import draw_sweep

        draw_sweep(result, plot)
    sys.exit(code)
