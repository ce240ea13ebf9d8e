"""The `nbody-eq shell` command: formats and their contract, the issue's numbers end to end, bounded
profile tables, honest messages, one-line errors, plots."""

import csv
import io
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from nbody_eq import shell as ph
from nbody_eq.cli import main
from nbody_eq.cli.shell import shell
from nbody_eq.errors import NbodyEqError

PAR = ["--surface", "paraboloid", "--focal-length", "0.25"]
SPHERE = ["--surface", "sphere", "--shell-radius", "0.5"]
HYP = ["--surface", "hyperboloid", "--a", "0.2", "--b", "0.1", "--omega", "8", "--mu", "0.1", "--rolling"]
RPM_PAR = math.sqrt(ph.G_STANDARD / 0.5) * 30 / math.pi  # 42.2909 rpm


def run(*args):
    return CliRunner().invoke(shell, [str(a) for a in args])


def doc(*args):
    res = run(*args, "--format", "json")
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_help_shows_example():
    res = run("--help")
    assert res.exit_code == 0 and "Example:" in res.output
    assert "nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1" in res.output


# --- the numbers, end to end ---------------------------------------------------------


def test_acceptance_finite_ball_60_rpm():
    (row,) = doc(*SPHERE, "--rpm", "60", "--ball-radius", "0.05")["rows"]
    assert round(row["elevation"], 2) == 56.49 and round(row["r"], 4) == 0.4169 and row["rpm"] == 60.0
    (seed,) = doc(*SPHERE, "--rpm", "60", "--ball-radius", "0.05", "--model", "schroeer")["rows"]
    assert round(seed["elevation"], 2) == 60.21


def test_acceptance_steel_in_water():
    fluid = ["--r", "0.1", "--fluid-density", "1000", "--ball-density", "7800"]
    assert round(doc(*PAR, *fluid)["rows"][0]["omega"], 3) == 4.429  # co-rotating, the default
    assert round(doc(*PAR, *fluid, "--model", "schroeer")["rows"][0]["omega"], 3) == 4.135
    assert round(doc(*PAR, *fluid, "--fluid", "still")["rows"][0]["omega"], 3) == 4.009
    res = run(*PAR, "--r", "0.1", "--fluid-density", "1000", "--ball-density", "84")
    assert res.exit_code == 2 and "lighter than the fluid" in res.stderr and "rises to the axis" in res.stderr
    d = doc(*PAR, "--r", "0.1", "--fluid-density", "1000", "--ball-density", "84", "--model", "schroeer")
    assert round(d["rows"][0]["omega"], 2) == 14.62 and d["rows"][0]["turned_over"] is True


def test_acceptance_hyperboloid_two_intervals_in_every_format():
    d = doc(*HYP)
    assert len(d["intervals"]) == 2 and d["intervals"][0]["r_lo"] == 0 and not d["intervals"][0]["lo_closed"]
    assert all(row["omega"] == 8 for row in d["rows"])
    seed = doc(*HYP, "--model", "schroeer")
    assert [(round(i["r_lo"], 4), round(i["r_hi"], 4)) for i in seed["intervals"]] == [(0, 0.0106),
                                                                                       (0.2025, 0.4406)]
    table = run(*HYP, "--model", "schroeer").stdout
    assert "(0, 0.0106314] ∪ [0.202489, 0.440625] m" in table
    lines = run(*HYP, "--format", "jsonl").stdout.splitlines()
    assert [json.loads(x)["record"] for x in lines] == ["query", "row", "row", "row", "interval", "interval", "end"]
    rows = list(csv.DictReader(io.StringIO(run(*HYP, "--format", "csv").stdout)))
    assert [r["interval"] for r in rows] == ["1", "2", "2"] and rows[0]["interval_r_lo"] == "0.0"


def test_sphere_no_radius_names_the_minimum():
    res = run(*SPHERE, "--omega", "4")
    assert res.exit_code == 2 and "sqrt(g/R_K) = 4.42869 rad/s" in res.stderr


def test_rolling_motion_row():
    (row,) = doc(*SPHERE, "--elevation", "45", "--ball-radius", "0.02", "--motion", "rolling",
                 "--mu-static", "0.3")["rows"]
    assert math.isclose(row["g_eff"], ph.G_STANDARD * 5 / 7, rel_tol=1e-11)
    assert math.isclose(row["mu_needed"], 2 / 12, rel_tol=1e-11) and row["slips"] is False  # s = 1


# --- formats -------------------------------------------------------------------------------------


def test_json_document_contract():
    d = doc(*PAR, "--r-range", "0.05:0.2:4", "--ball-radius", "0.01", "--mu-static", "0.4",
            "--rolling-resistance", "0.0005")
    assert d["schema"] == "nbody-eq/shell/2" and d["digits"] == 12
    assert {"model", "surface", "field", "ball_radius", "fluid", "friction", "query", "rows", "intervals",
            "message", "notes"} <= d.keys()
    assert d["model"] == {"theory": "physics", "motion": "carried"}
    assert d["surface"] == {"kind": "paraboloid", "focal_length": 0.25}
    must = {"r", "h", "slope", "r_m", "omega", "rpm", "period", "v", "v_contact", "g_eff", "mode", "mu",
            "omega_min", "omega_max", "v_min", "v_max", "s_min", "s_max", "r_min", "r_max"}
    for row in d["rows"]:
        assert must <= row.keys() and "delta" not in row
        assert row["mode"] == "rolling" and row["mu"] == 0.05
    assert [row["r"] for row in d["rows"]] == [0.05, 0.1, 0.15, 0.2]


def test_json_floats_are_rounded_to_the_stated_digits():
    (row,) = doc(*SPHERE, "--elevation", "60")["rows"]
    assert row["elevation"] == 60.0  # not 59.99999999999999
    text = run(*SPHERE, "--elevation", "60", "--format", "json").stdout
    assert all(len(re.sub(r"[-.]|e.*", "", m).lstrip("0")) <= 12 for m in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text))


def test_table_has_units_in_every_column():
    out = run(*PAR, "--r-range", "0.1:0.3:3", "--mu", "0.1", "--sliding").stdout
    header = out.splitlines()[0]
    names = re.findall(r"(\w+) \(([^)]*)\)", header)
    assert names and all(unit for _, unit in names)
    assert len(names) == len(header.split(")")) - 1
    assert "in every row: omega = 4.42869 rad/s" in out  # constant columns move below


def test_csv_output_and_file(tmp_path):
    res = run(*PAR, "--r-range", "0.1:0.3:3", "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(res.stdout)))
    assert len(rows) == 3 and float(rows[2]["r"]) == 0.3
    out = tmp_path / "o.txt"
    res = run(*PAR, "--r", "0.1", "-o", out)
    assert res.exit_code == 0 and res.stdout == "" and "42.2909" in out.read_text()


def test_one_bad_point_keeps_the_table():
    d = doc("--surface", "ellipsoid", "--a", "1", "--b", "0.5", "--r-range", "0.2:1.2:6")
    errors = [row.get("error") for row in d["rows"]]
    assert errors[:4] == [None] * 4 and all("outside" in e for e in errors[4:])
    assert any("2 of 6 rows" in n for n in d["notes"])
    assert "outside the ellipsoid" in run("--surface", "ellipsoid", "--a", "1", "--b", "0.5",
                                          "--r-range", "0.2:1.2:6").stdout


@pytest.mark.parametrize("fmt", ["table", "json"])
def test_paraboloid_exact_rpm_every_radius(fmt):
    res = run(*PAR, "--rpm", repr(RPM_PAR), "--format", fmt)
    assert res.exit_code == 0
    if fmt == "table":
        assert res.stdout.startswith("every radius works") and "42.2909" in res.stdout
    else:
        assert json.loads(res.stdout)["rows"] == [] and "every radius works" in res.stderr


def test_inversion_lists_every_solution():
    # h = r^2 - r^3 + r^4/2: s = 2r - 3r^2 + 2r^3 rises, flattens, rises: ω = sqrt(g s/r) has two roots
    d = doc("--surface", "profile", "--profile-poly", "0,0,1,-1,1/2", "--omega", "3.8")
    assert len(d["rows"]) == 2 and all(math.isclose(r["omega"], 3.8, rel_tol=1e-10) for r in d["rows"])


# --- profile tables --------------------------------------------------------------------------------


def table_text(n=21):
    return "r,h\n" + "".join(f"{r / 20},{(r / 20) ** 2}\n" for r in range(n))


def test_profile_table_with_bom(tmp_path):
    path = tmp_path / "bowl.csv"
    path.write_bytes(b"\xef\xbb\xbf" + table_text().encode())
    d = doc("--surface", "profile", "--profile-table", path, "--r", "0.4")
    assert math.isclose(d["rows"][0]["rpm"], RPM_PAR, rel_tol=1e-9)


def test_profile_table_refuses_devices_fifos_and_big_files(tmp_path):
    res = run("--surface", "profile", "--profile-table", "/dev/zero", "--r", "0.4")
    assert res.exit_code == 2 and "regular file" in res.stderr
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    res = run("--surface", "profile", "--profile-table", fifo, "--r", "0.4")  # must not block
    assert res.exit_code == 2 and "regular file" in res.stderr
    big = tmp_path / "big.csv"
    big.write_text(table_text() + "0.1,0.01\n" * 120_000)
    res = run("--surface", "profile", "--profile-table", big, "--r", "0.4")
    assert res.exit_code == 2 and "larger than the limit of 1000000 bytes" in res.stderr


# --- errors ------------------------------------------------------------------------------------------

BAD = [
    (["--surface", "ellipsoid", "--a", "1", "--b", "2", "--r", "1"], "outside"),
    ([*SPHERE[:2], "--shell-radius", "-1", "--r", "0.1"], "must be > 0"),
    ([*PAR, "--r", "0.1", "--mu", "-0.2", "--sliding"], "--mu must be >= 0"),
    ([*PAR, "--r", "0.1", "--fluid-density", "1000", "--ball-density", "1000"], "as dense"),
    ([*PAR, "--r", "nan"], "not finite"),
    ([*SPHERE, "--omega", "1"], "no radius"),
    (["--surface", "hyperboloid", "--a", "1", "--b", "1", "--omega", "100"], "no radius"),
    ([*PAR, "--rpm", "60"], "42.2909 rpm"),
    ([*PAR, "--r", "0.1", "--a", "2"], "does not apply"),
    ([*PAR], "exactly one position"),
    ([*PAR, "--r", "0.1", "--speed", "1"], "exactly one position"),
    (["--surface", "cone", "--half-angle", "95", "--r", "1"], "between 0 and 90"),
    (["--surface", "torus", "--r", "1"], "torus"),
    ([*PAR, "--r-range", "0.1:0.2"], "START:STOP:COUNT"),
    ([*PAR, "--r-range", "0:1:100000000"], "limit"),
    ([*PAR, "--r", "0.1", "--g", "3", "--planet", "mars"], "--gravity does not apply"),
    ([*PAR, "--r", "0.1", "--rolling-resistance", "0.001"], "needs --ball-radius"),
    (["--surface", "profile", "--profile-poly", "1,-1", "--r", "0.5"], "no orbit"),
    ([*SPHERE, "--elevation", "30", "--ball-radius", "2"], "smaller"),
    ([*SPHERE, "--r", "0.1", "--motion", "rolling", "--model", "schroeer"], "not in Schröer"),
    ([*SPHERE, "--r", "0.1", "--motion", "rolling", "--mu", "0.1", "--sliding"], "sliding ball"),
    ([*SPHERE, "--r", "0.1", "--inertia-ratio", "0.5"], "--inertia-ratio applies"),
    ([*SPHERE, "--r", "0.1", "--fluid", "still"], "needs --fluid-density"),
    ([*SPHERE, "--r", "0.1", "--plot", "x.gif"], ".png"),
]


@pytest.mark.parametrize("args,fragment", BAD)
def test_bad_input_exits_2_with_one_line(args, fragment):
    res = run(*args)
    assert res.exit_code == 2, res.output
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("nbody-eq: error: "), res.stderr
    assert fragment in lines[0]
    assert "Traceback" not in res.stderr and isinstance(res.exception, SystemExit)


def test_errors_through_the_main_command_and_the_error_base():
    res = CliRunner().invoke(main, ["shell", *PAR, "--rpm", "60"])
    assert res.exit_code == 2 and res.stderr.startswith("nbody-eq: error: no radius")
    assert issubclass(ph.ShellError, NbodyEqError) and ph.ShellError("x").exit_code == 2


def test_library_does_not_import_click():
    code = "import sys, nbody_eq.shell; print('click' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parent.parent)
    assert out.stdout.strip() == "False"


# --- plots ---------------------------------------------------------------------------------------------


def test_plot_data_is_dense_and_marks_limits_and_target():
    from nbody_eq.shell import report

    setup = ph.Setup(ph.Sphere(0.5), ball_radius=0.01)
    fr = [ph.Friction("rolling", 1.0, 0.05)]
    pos = ph.Position("r_range", (0.05, 0.45, 6))
    data = report.plot_data(setup, fr, pos, ph.solve(setup, fr, pos))
    assert len(data["curve"]) >= ph.constants.PLOT_SAMPLES - 2 and len(data["points"]) == 6
    assert [name for name, _ in data["limits"]] == ["r_min", "r_max"]
    pos = ph.Position("omega", 8.0)
    data = report.plot_data(setup, fr, pos, ph.solve(setup, fr, pos))
    assert data["target"] == ("omega", 8.0) and data["intervals"]


@pytest.mark.slow
def test_plot_svg_labels(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "w.svg"
    res = run(*SPHERE, "--omega", "8", "--mu", "0.05", "--rolling", "--ball-radius", "0.02", "--plot", out,
              "--plot-omega")
    assert res.exit_code == 0, res.output
    text = out.read_text()
    for label in ("frictionless", "g = 9.80665 m/s²", "target", "r_min", "friction band", "allowed r"):
        assert label in text, label
    out = tmp_path / "v.svg"
    assert run(*SPHERE, "--r-range", "0.1:0.4:6", "--ball-radius", "0.02", "--plot", out).exit_code == 0
    assert "contact point" in out.read_text() and "ball centre" in out.read_text()
