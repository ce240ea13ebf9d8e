"""`nbody-eq sweep`: the acceptance figures of issue 16 checked against independent solves, tracking
against solving every sample, executors (local processes, a Dask LocalCluster) byte for byte,
streaming and --resume, gates, errors, pictures."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

import nbody_eq as nq
from nbody_eq.cli import main
from nbody_eq.config import parse_config

CONFIGS = Path(__file__).parent.parent / "configs"
P36 = str(CONFIGS / "paper-3.6-all-branches.yaml")
P33 = str(CONFIGS / "paper-3.3.yaml")
MASS = "bodies.box2.mass=2:40:20"  # paper-3.3: the file's value 18 is sample 8; a pitchfork near 10.67
FAMILIES = ("single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear", "spatial")


def run(*args, spatial=False):
    """The sweep command; the planar and collinear families only unless ``spatial`` (the spatial search
    is the expensive part of a sample, and one test below covers it)."""
    return CliRunner().invoke(main, ["sweep", *[str(a) for a in args], "--spatial" if spatial else "--no-spatial"])


def solve_at(path, setter, spatial=False):
    """An independent solve: the file with one field changed, through the config layer."""
    raw = yaml.safe_load(Path(path).read_text())
    setter(raw)
    return nq.solve(nq.System.from_config(parse_config(raw, "test")), spatial=spatial)


def counts(result):
    eqs = result.equilibria
    return {"total": len(eqs), "families": {f: sum(f in e.families for e in eqs) for f in FAMILIES},
            "verdicts": {v: sum(str(e.verdict) == v for e in eqs)
                         for v in ("stable", "gyroscopic", "unstable", "undetermined")}}


def signature(c):
    return (c["total"], *c["families"].values())


def sample_counts(s):
    return {"total": s["total"], "families": s["families"], "verdicts": s["verdicts"]}


# ------------------------------------------------------------------------------------------ acceptance
@pytest.fixture(scope="module")
def sweep36(tmp_path_factory):
    out = tmp_path_factory.mktemp("s36") / "map.json"
    r = run(P36, "--vary", "joints.j1.points[0][1]=0.6:2:8", "--format", "json", "-o", out, "-q", "--event-tol", "1e-3")
    assert r.exit_code == 0, r.output
    return json.loads(out.read_text())


@pytest.mark.slow
def test_36_the_files_sample_reproduces_solve_exactly(sweep36):
    param = sweep36["parameters"][0]
    assert param["file_value"] == 2.0 and param["file_sample"] == 7
    sample = sweep36["samples"][7]
    assert sample["values"] == [2.0] and sample["status"] == "ok"
    direct = counts(nq.solve(nq.load_system(P36), spatial=False))
    assert direct["total"] == 152  # SPEC §3.6, all branches
    assert sample_counts(sample) == direct


@pytest.mark.slow
def test_36_counts_change_only_at_events_confirmed_by_solves_either_side(sweep36):
    samples, events = sweep36["samples"], sweep36["events"]
    changes = [(a["index"], b["index"]) for a, b in zip(samples, samples[1:], strict=False)
               if signature(sample_counts(a)) != signature(sample_counts(b))]
    assert changes == [(0, 1)]  # 144 classes at 0.6, 152 from 0.8 on
    assert [tuple(e["between"]) for e in events if e["kind"] != "stability"] == changes
    (e,) = events
    assert e["kind"] == "fold" and e["confirmed"]
    lo, hi = e["bracket"]
    assert 0.6 < lo < hi < 0.8 and hi - lo <= e["tolerance"] * (1 + 1e-9)
    for x, side in ((e["parameter"] - e["tolerance"], samples[0]), (e["parameter"] + e["tolerance"], samples[1])):
        direct = counts(solve_at(P36, lambda raw, x=x: raw["joints"][0]["points"][0].__setitem__(1, x)))
        assert signature(direct) == signature(sample_counts(side)), x


@pytest.mark.slow
def test_36_tracked_samples_are_certified_and_say_by_whom(sweep36):
    tracked = [s for s in sweep36["samples"] if s["method"] == "tracked"]
    assert tracked, "nothing was tracked: the test would prove nothing"
    for s in tracked:
        a, b = s["certified_by"]
        assert a < s["index"] < b
        assert sweep36["samples"][a]["method"] in ("anchor", "re-solved")
    for s in sweep36["samples"]:
        assert (s["method"] == "re-solved") == (s["reason"] is not None)
    assert sweep36["summary"]["re_solved"] == [s["index"] for s in sweep36["samples"] if s["method"] == "re-solved"]


@pytest.mark.slow
def test_36_a_tracked_sample_equals_an_independent_solve(sweep36):
    s = next(s for s in sweep36["samples"] if s["method"] == "tracked")
    x = s["values"][0]
    direct = counts(solve_at(P36, lambda raw: raw["joints"][0]["points"][0].__setitem__(1, x)))
    assert sample_counts(s) == direct


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_a_sweep_with_the_spatial_family_counts_what_solve_finds(tmp_path):
    out = tmp_path / "spatial.json"
    r = run(CONFIGS / "paper-3.6.yaml", "--vary", "bodies.box2.mass=17:19:3", "--format", "json", "-o", out,
            "-q", spatial=True)
    assert r.exit_code == 0, r.output
    doc = json.loads(out.read_text())
    assert [s["status"] for s in doc["samples"]] == ["ok"] * 3
    for s in doc["samples"]:
        x = s["values"][0]
        direct = counts(solve_at(CONFIGS / "paper-3.6.yaml",
                                 lambda raw, x=x: raw["bodies"][1].__setitem__("mass", x), spatial=True))
        assert direct["families"]["spatial"] > 0  # the test would prove nothing without spatial classes
        assert sample_counts(s) == direct, x


# ------------------------------------------------------------------------------------------ tracking
@pytest.fixture(scope="module")
def mass_sweeps(tmp_path_factory):
    d = tmp_path_factory.mktemp("mass")
    docs = {}
    for name, extra in (("tracked", ()), ("solved", ("--no-track",))):
        r = run(P33, "--vary", MASS, "--format", "json", "-o", d / f"{name}.json", "-q", *extra)
        assert r.exit_code == 0, r.output
        docs[name] = (d / f"{name}.json").read_bytes()
    return docs


@pytest.mark.slow
def test_tracking_gives_the_counts_of_solving_every_sample(mass_sweeps):
    t, s = (json.loads(mass_sweeps[k]) for k in ("tracked", "solved"))
    assert {x["method"] for x in s["samples"]} == {"solved"}
    assert sum(x["method"] == "tracked" for x in t["samples"]) >= 10
    assert [sample_counts(x) for x in t["samples"]] == [sample_counts(x) for x in s["samples"]]
    assert [(e["kind"], e["between"], e["parameter"]) for e in t["events"]] == \
        [(e["kind"], e["between"], e["parameter"]) for e in s["events"]]


@pytest.mark.slow
def test_pitchfork_between_samples_and_curves(mass_sweeps):
    doc = json.loads(mass_sweeps["tracked"])
    (e,) = [e for e in doc["events"] if e["kind"] != "stability"]
    assert e["kind"] == "pitchfork" and tuple(e["between"]) == (4, 5) and 10 < e["parameter"] < 12
    assert (e["below"]["total"], e["above"]["total"]) == (40, 48)
    assert doc["samples"][8]["values"] == [18.0]
    assert sample_counts(doc["samples"][8]) == counts(nq.solve(nq.load_system(P33), spatial=False))
    # curves: every branch's points are in parameter order, one per sample it exists at
    assert sum(len(c["points"]) for c in doc["curves"]) == sum(s["total"] for s in doc["samples"])
    long = [c for c in doc["curves"] if len(c["points"]) == 20]
    assert len(long) >= 30  # most classes are followed across the pitchfork
    for c in doc["curves"]:
        xs = [p[0] for p in c["points"]]
        assert xs == sorted(xs)


# ------------------------------------------------------------------------------------------ executors
@pytest.mark.slow
def test_local_processes_give_the_same_bytes(mass_sweeps, tmp_path):
    r = run(P33, "--vary", MASS, "--format", "json", "-o", tmp_path / "j2.json", "-q", "--jobs", "2")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "j2.json").read_bytes() == mass_sweeps["tracked"]


@pytest.mark.slow  # seconds: with -m slow (local processes give the same bytes in the fast run)
def test_dask_local_cluster_gives_the_same_bytes(mass_sweeps, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        r = run(P33, "--vary", MASS, "--format", "json", "-o", tmp_path / "dask.json", "-q",
                "--dask-scheduler", cluster.scheduler_address)
    assert r.exit_code == 0, r.output
    assert (tmp_path / "dask.json").read_bytes() == mass_sweeps["tracked"]


# ------------------------------------------------------------------------------------------ streaming
@pytest.mark.slow
def test_jsonl_streams_in_sample_order_and_resume_continues_byte_for_byte(tmp_path):
    full = tmp_path / "full.jsonl"
    args = ("--vary", "bodies.box2.mass=8:14:13", "--format", "jsonl", "-q")
    assert run(P33, *args, "-o", full).exit_code == 0
    lines = full.read_text().splitlines(keepends=True)
    records = [json.loads(x) for x in lines]
    assert records[0]["record"] == "sweep" and records[-1]["record"] == "end"
    assert [r["index"] for r in records if r["record"] == "sample"] == list(range(13))
    assert any(r["record"] == "event" for r in records)
    # a killed run: the header, 6 finished samples and half a line
    part = tmp_path / "part.jsonl"
    part.write_text("".join(lines[:7]) + lines[7][:25])
    r = run(P33, *args, "-o", part, "--resume")
    assert r.exit_code == 0, r.output
    assert part.read_bytes() == full.read_bytes()
    # a file of another sweep is refused
    other = run(P33, "--vary", "bodies.box2.mass=8:14:12", "--format", "jsonl", "-q", "-o", part, "--resume")
    assert other.exit_code == 2 and "another sweep" in other.stderr


@pytest.mark.slow
def test_csv_has_one_row_per_sample(tmp_path):
    pytest.importorskip("matplotlib")
    r = run(P33, "--vary", "bodies.box2.mass=8:14:4", "--vary", "joints.j1.points[0][0]=3.5:4:2",
            "--format", "csv", "-q", "--plot", tmp_path / "map.png")
    assert r.exit_code == 0, r.output
    rows = r.stdout.strip().splitlines()
    assert len(rows) == 1 + 8 and rows[0].startswith("index,i,j,bodies.box2.mass,joints.j1.points[0][0]")
    assert (tmp_path / "map.png").stat().st_size > 10_000


# ------------------------------------------------------------------------------------------ gates, errors
@pytest.mark.slow
def test_gates_on_sweeps():
    ok = run(P33, "--vary", "bodies.box2.mass=12:20:3", "--require", "stable", "--require", "count:any>=48",
             "--no-events", "-q")
    assert ok.exit_code == 0, ok.output
    bad = run(P33, "--vary", "bodies.box2.mass=8:20:4", "--require", "count:any>=48", "--no-events", "-q")
    assert bad.exit_code == 3 and "fails at 1 of 4 samples" in bad.stderr
    ranged = run(P33, "--vary", "bodies.box2.mass=8:20:4", "--require", "count:any>=48@11:20", "--no-events", "-q")
    assert ranged.exit_code == 0


def test_a_bad_address_is_one_line_naming_the_field():
    r = run(P33, "--vary", "bodies.box3.mass=1:2:3", "-q")
    assert r.exit_code == 2 and r.stderr.count("\n") == 1 and "no body named 'box3'" in r.stderr


def test_invalid_samples_are_reported_not_dropped(tmp_path):
    r = run(CONFIGS / "single-box.yaml", "--vary", "bodies.bus.mass=-1:1:3", "--format", "json", "-q")
    assert r.exit_code == 2
    doc = json.loads(r.stdout)
    assert [s["status"] for s in doc["samples"]] == ["invalid", "invalid", "ok"]
    assert "bodies[0].mass" in doc["samples"][0]["error"] and doc["samples"][2]["total"] == 6
    assert "sample 0" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_bifurcation_diagram_is_drawn(tmp_path):
    pytest.importorskip("matplotlib")
    r = run(P33, "--vary", "bodies.box2.mass=8:14:7", "-q", "--plot", tmp_path / "d.png", "--coordinate", "tilt:box2")
    assert r.exit_code == 0, r.output
    assert (tmp_path / "d.png").stat().st_size > 20_000 and "pitchfork" in r.stdout
    assert np.isfinite(float(r.stdout.split("pitchfork")[1].split()[0]))


def test_a_stability_change_is_located_at_the_debra_delp_boundary():
    """A single body I11 = 1 > I33 = 0.9 > I22 = x: gyroscopic (DeBra–Delp, SPEC §4) while
    1 + 3 kR + kR kY > 4 sqrt(kR kY); the sweep's event must sit on that boundary, found independently."""
    from scipy.optimize import brentq

    r = run(CONFIGS / "single-debra-delp.yaml", "--vary", "bodies.body.inertia[1]=0.5:0.8:7", "--format", "json", "-q")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    (e,) = doc["events"]
    assert e["kind"] == "stability" and e["confirmed"] and e["change"] == ["unstable", "gyroscopic"]
    assert e["below"]["total"] == e["above"]["total"] == 6 and e["classes"] == 1

    def margin(x):
        kr, ky = x - 0.9, (x - 1.0) / 0.9
        return 1 + 3 * kr + kr * ky - 4 * np.sqrt(kr * ky)

    boundary = brentq(margin, 0.75, 0.8)
    assert abs(e["parameter"] - boundary) <= e["tolerance"]
