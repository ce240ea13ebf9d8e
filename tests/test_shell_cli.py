"""The `nbody-eq shell` click command: output formats, honest inversion messages, one-line errors."""

import csv
import io
import json
import math

import pytest
from click.testing import CliRunner

from nbody_eq import shell as ph
from nbody_eq.cli.shell import shell

PAR = ["--surface", "paraboloid", "--focal-length", "0.25"]
RPM_PAR = math.sqrt(ph.G_STANDARD / 0.5) * 30 / math.pi  # 42.2909 rpm


def run(*args):
    return CliRunner().invoke(shell, list(args))


def test_help_shows_example():
    res = run("--help")
    assert res.exit_code == 0 and "Example:" in res.output
    assert "nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1" in res.output


def test_json_rows_have_the_contract_keys():
    res = run(*PAR, "--r-range", "0.05:0.2:4", "--ball-radius", "0.01", "--mu-static", "0.4",
              "--rolling-resistance", "0.0005", "--format", "json")
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)
    assert isinstance(rows, list) and len(rows) == 4
    must = {"r", "h", "slope", "v", "omega", "period", "rpm", "g_eff", "r_m", "v_m", "omega_m", "v_contact",
            "mode", "delta", "mu", "v_min", "v_max", "omega_min", "omega_max", "s_min", "s_max"}
    for row in rows:
        assert must <= row.keys()
        assert row["mode"] == "rolling" and math.isclose(row["mu"], 0.05)
        assert math.isclose(row["rpm"], RPM_PAR, rel_tol=1e-12)
    assert [row["r"] for row in rows] == pytest.approx([0.05, 0.1, 0.15, 0.2])


def test_planet_rows_carry_s_r_and_nulls_for_unbounded():
    res = run("--surface", "cone", "--half-angle", "5", "--r", "0.3", "--mu", "0.2", "--sliding",
              "--planet", "moon", "--format", "json")
    assert res.exit_code == 0, res.output
    (row,) = json.loads(res.stdout)
    assert "s_r" in row and row["v_max"] is None and row["omega_max"] is None  # tan 5° < μ/δ
    assert math.isclose(row["g_eff"], 1.62, rel_tol=0.01)


def test_csv_output():
    res = run(*PAR, "--r-range", "0.1:0.3:3", "--format", "csv")
    assert res.exit_code == 0
    rows = list(csv.DictReader(io.StringIO(res.stdout)))
    assert len(rows) == 3 and float(rows[2]["r"]) == 0.3


def test_table_output_and_file(tmp_path):
    out = tmp_path / "o.txt"
    res = run(*PAR, "--r", "0.1", "-o", str(out))
    assert res.exit_code == 0 and res.stdout == ""
    assert "42.2909" in out.read_text()


def test_paraboloid_rpm_60_no_radius():
    res = run(*PAR, "--rpm", "60")
    assert res.exit_code == 2
    assert "no radius" in res.stderr and "42.2909 rpm" in res.stderr and "every radius" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("fmt", ["table", "json"])
def test_paraboloid_exact_rpm_every_radius(fmt):
    res = run(*PAR, "--rpm", repr(RPM_PAR), "--format", fmt)
    assert res.exit_code == 0
    if fmt == "table":
        assert res.stdout.startswith("every radius works") and "42.2909" in res.stdout
    else:
        assert json.loads(res.stdout) == [] and "every radius works" in res.stderr


def test_general_profile_finds_every_radius_too():
    res = run("--surface", "profile", "--profile-poly", "0,0,1", "--rpm", repr(RPM_PAR))
    assert res.exit_code == 0 and "every radius works" in res.stdout


def test_inversion_lists_every_solution():
    # a quartic bowl with a bump in its slope: h = r^2 - r^3 + r^4/2 has s = 2r - 3r^2 + 2r^3 rising,
    # flattening and rising again, so v = sqrt(g r s) is monotone but ω = sqrt(g s / r) has two roots
    res = run("--surface", "profile", "--profile-poly", "0,0,1,-1,1/2", "--omega", "3.8", "--format", "json")
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)
    assert len(rows) == 2 and all(math.isclose(r["omega"], 3.8, rel_tol=1e-10) for r in rows)


def test_friction_inversion_reports_band_edges():
    res = run(*PAR, "--speed", "1", "--mu", "0.1", "--sliding", "--format", "json")
    rows = json.loads(res.stdout)
    assert [r["edge"] for r in rows] == ["v_max", "v_min"]
    assert math.isclose(rows[0]["v_max"], 1.0) and math.isclose(rows[1]["v_min"], 1.0)


def test_elevation_and_fluid():
    res = run("--surface", "sphere", "--shell-radius", "0.5", "--elevation", "60", "--fluid-density", "1000",
              "--ball-density", "7800", "--format", "json")
    (row,) = json.loads(res.stdout)
    assert math.isclose(row["elevation"], 60) and row["turned_over"] is False
    g = ph.G_STANDARD * (1 - 1000 / 7800)
    assert math.isclose(row["v"], math.sqrt(g * 0.5 * math.sin(math.pi / 3) * math.tan(math.pi / 3)))


def test_profile_table(tmp_path):
    path = tmp_path / "bowl.csv"
    path.write_text("r,h\n" + "".join(f"{r / 20},{(r / 20) ** 2}\n" for r in range(21)))
    res = run("--surface", "profile", "--profile-table", str(path), "--r", "0.4", "--format", "json")
    assert res.exit_code == 0, res.output
    assert math.isclose(json.loads(res.stdout)[0]["rpm"], RPM_PAR, rel_tol=1e-9)


BAD = [
    (["--surface", "ellipsoid", "--a", "1", "--b", "2", "--r", "1"], "outside"),
    (["--surface", "sphere", "--shell-radius", "-1", "--r", "0.1"], "must be > 0"),
    (["--surface", "sphere", "--shell-radius", "0", "--r", "0.1"], "must be > 0"),
    ([*PAR, "--r", "0.1", "--mu", "-0.2", "--sliding"], "--mu must be >= 0"),
    ([*PAR, "--r", "0.1", "--fluid-density", "1000", "--ball-density", "1000"], "zero effective gravity"),
    ([*PAR, "--r", "nan"], "not finite"),
    ([*PAR, "--r", "inf"], "not finite"),
    (["--surface", "sphere", "--shell-radius", "1", "--omega", "1"], "no radius"),
    (["--surface", "hyperboloid", "--a", "1", "--b", "1", "--omega", "100"], "no radius"),
    ([*PAR, "--r", "0.1", "--a", "2"], "does not apply"),
    ([*PAR], "exactly one position"),
    ([*PAR, "--r", "0.1", "--speed", "1"], "exactly one position"),
    (["--surface", "cone", "--half-angle", "95", "--r", "1"], "between 0 and 90"),
    (["--surface", "torus", "--r", "1"], "torus"),
    ([*PAR, "--r-range", "0.1:0.2"], "START:STOP:COUNT"),
    ([*PAR, "--r", "0.1", "--g", "3", "--planet", "mars"], "--g does not apply"),
    ([*PAR, "--r", "0.1", "--rolling-resistance", "0.001"], "needs --ball-radius"),
    (["--surface", "profile", "--profile-poly", "1,-1", "--r", "0.5"], "no orbit"),
    (["--surface", "sphere", "--shell-radius", "1", "--elevation", "30", "--ball-radius", "2"], "smaller"),
]


@pytest.mark.parametrize("args,fragment", BAD)
def test_bad_input_exits_2_with_one_line(args, fragment):
    res = run(*args)
    assert res.exit_code == 2, res.output
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), res.stderr
    assert fragment in lines[0]
    assert "Traceback" not in res.stderr and isinstance(res.exception, SystemExit)
