"""``nbody-eq describe CONFIG``: the derived quantities of Wittenburg's Sätze 1–7."""

from __future__ import annotations

import click

from nbody_eq.cli.options import command, emit, output_options, quiet_option


@command("describe")
@click.argument("config", type=click.Path(dir_okay=False, allow_dash=True))
@output_options()
@quiet_option
def describe(config: str, fmt: str, output: str | None, quiet: bool) -> None:
    """Show the derived quantities of CONFIG (a file, or - for stdin): barycentres b_i, B_ik, augmented
    inertias K(i), matrix A (2.1-4).

    JSON holds everything (schema nbody-eq/describe/1); JSON lines and CSV give one record per body.
    Nothing is solved (--quiet is accepted for symmetry with the other commands: there is no progress).

    Exit codes: 0 written; 2 invalid input or usage.

    \b
    Example:
      nbody-eq describe configs/paper-3.3.yaml --format json
    """
    from nbody_eq.api import load_system
    from nbody_eq.render import documents, tables

    system = load_system(config)
    if fmt == "table":
        text = tables.describe_table(system)
    else:
        doc = documents.describe_dict(system)
        if fmt == "json":
            text = documents.dumps(doc)
        else:
            records = [{"record": "body", "system": doc["system"]["name"], **b} for b in doc["bodies"]]
            if fmt == "jsonl":
                text = documents.lines(records)
            else:
                header = ["body", "mass", "I11", "I22", "I33", "b1", "b2", "b3", "K11", "K22", "K33",
                          "K12", "K13", "K23"]
                rows = [[b["name"], b["mass"], *(b["inertia"][k][k] for k in range(3)), *b["barycentre"],
                         *(b["augmented_inertia"][k][k] for k in range(3)),
                         *(b["augmented_inertia"][r][c] for r, c in ((0, 1), (0, 2), (1, 2)))]
                        for b in doc["bodies"]]
                text = documents.csv_text(header, rows)
    emit(text, output)
