"""Issue 23, item 2: every config error in one pass, each at its line and column, sorted like ruff."""

import re
import textwrap

import pytest
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.config import MAX_CONFIG_ERRORS, parse_yaml
from nbody_eq.errors import ConfigError

PAIR = textwrap.dedent("""\
    name: pair
    bodies:
      - name: bus
        mass: 100
        shape: {box: [1.8, 1.8, 1.8]}
      - name: arm
        mass: 5
        shape: {box: [2, 0.2, 0.2]}
    joints:
      - name: sada
        bodies: [bus, arm]
        points: [[0.9, 0, 0], [-1, 0, 0]]
        stiffness: 10
    """)
LINE = re.compile(r"nbody-eq: error: (?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<field>\S+): (?P<what>.+)")


def where(text: str, needle: str, nth: int = 0) -> tuple[int, int]:
    """(line, column), from 1, of the nth occurrence of ``needle`` in ``text``: the independent oracle."""
    pos = -1
    for _ in range(nth + 1):
        pos = text.index(needle, pos + 1)
    return text.count("\n", 0, pos) + 1, pos - (text.rfind("\n", 0, pos) + 1) + 1


def errors_of(text: str, tmp_path, name: str = "sat.yaml", command: str = "validate") -> tuple[list, str]:
    path = tmp_path / name
    path.write_text(text)
    run = CliRunner().invoke(main, [command, str(path)])
    assert run.exit_code == 2, run.output
    assert "Traceback" not in run.output
    return [LINE.fullmatch(line) for line in run.stderr.splitlines()], str(path)


def test_mas_and_stifness_in_one_file_give_both_errors_in_file_order(tmp_path):
    text = PAIR.replace("mass: 100", "mas: 100").replace("stiffness: 10", "stifness: 10")
    found, path = errors_of(text, tmp_path)
    assert all(m is not None and m["file"] == path for m in found), found
    assert [m["field"] for m in found] == ["bodies[0].mas", "joints[0].stifness"]
    assert [(int(m["line"]), int(m["col"])) for m in found] == [where(text, "mas:"), where(text, "stifness")]
    assert "did you mean 'mass'" in found[0]["what"] and "did you mean 'stiffness'" in found[1]["what"]
    # 'mas' was reported as the misspelt 'mass': not again as a missing mass
    assert not any("missing" in m["what"] for m in found)


def test_independent_errors_in_bodies_joints_and_orbit_all_appear(tmp_path):
    text = (PAIR.replace("mass: 5", "mass: -5").replace("[-1, 0, 0]]", "[-1, 0]]")
            .replace("[2, 0.2, 0.2]", "[2, 0, 0.2]") + "orbit: {period: -1}\n")
    found, _ = errors_of(text, tmp_path)
    fields = [m["field"] for m in found]
    assert fields == ["bodies[1].mass", "bodies[1].shape.box[1]", "joints[0].points[1]", "orbit.period"]
    positions = [(int(m["line"]), int(m["col"])) for m in found]
    assert positions == sorted(positions)
    assert positions[0] == where(text, "-5") and positions[3] == where(text, "-1}")


def test_unknown_body_lists_the_known_bodies(tmp_path):
    text = PAIR.replace("bodies: [bus, arm]", "bodies: [bus, panel]")
    (m,), _ = errors_of(text, tmp_path)
    assert m["field"] == "joints[0].bodies[1]" and (int(m["line"]), int(m["col"])) == where(text, "panel")
    assert "unknown body 'panel'" in m["what"] and "'bus', 'arm'" in m["what"]


def test_a_body_with_another_error_still_has_its_name_for_the_joints(tmp_path):
    (m,), _ = errors_of(PAIR.replace("mass: 5", "mass: heavy"), tmp_path)
    assert m["field"] == "bodies[1].mass"  # and no 'unknown body arm' for the joint


ARM = "    shape: {box: [2, 0.2, 0.2]}\n"


@pytest.mark.parametrize("text,at,words", [
    (PAIR.replace(ARM, ARM + "    note: 1: 2\n"), lambda t: where(t, ": 2"), "needs quotes"),
    (PAIR.replace(ARM, ARM + "\tnote: 3\n"), lambda t: where(t, "\t"), "tab character"),
    (PAIR + "orbit: [5400\n", lambda t: (t.count("\n"), len("orbit: [5400") + 1), "not closed"),
])
def test_yaml_syntax_errors_in_plain_words_with_a_caret(tmp_path, text, at, words):
    path = tmp_path / "sat.yaml"
    path.write_text(text)
    run = CliRunner().invoke(main, ["solve", str(path)])
    assert run.exit_code == 2
    first, source, caret = run.stderr.splitlines()
    m = re.fullmatch(rf"nbody-eq: error: {re.escape(str(path))}:(\d+):(\d+): malformed YAML: (.+)", first)
    assert m and words in m[3] and "<" not in m[3], first  # plain words: no '<block end>' jargon
    line, col = int(m[1]), int(m[2])
    assert (line, col) == at(text)
    shown = text.splitlines()[line - 1].replace("\t", " ")
    assert source == f" {line} | {shown}".rstrip()
    assert caret.index("^") - caret.index("|") - 2 == col - 1  # under column col of the shown line


def test_more_than_twenty_errors_list_twenty_and_count_the_rest(tmp_path):
    bodies = "".join(f"  - name: b{k}\n    mass: -{k + 1}\n    inertia: [1, 1, 1]\n" for k in range(25))
    text = f"bodies:\n{bodies}"
    with pytest.raises(ConfigError) as info:
        parse_yaml(text, "many.yaml")
    lines = str(info.value).splitlines()
    assert len(lines) == MAX_CONFIG_ERRORS + 1
    # 25 masses and the tree (25 bodies, no joints: placed at the top of the file, 1:1): 26 errors
    assert [e.field for e in info.value.errors[:MAX_CONFIG_ERRORS]] == \
        ["joints"] + [f"bodies[{k}].mass" for k in range(MAX_CONFIG_ERRORS - 1)]
    assert lines[0].startswith("many.yaml:1:1: joints: a tree of 25 bodies needs exactly 24 joints")
    assert lines[-1] == "many.yaml: 6 more error(s) not listed"


def test_as_built_errors_of_built_and_rest_both_appear(tmp_path):
    text = PAIR.replace("    stiffness: 10\n", "    type: hinge\n    axis: [0, 0, 1]\n    stiffness: 0\n"
                        "    built: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n    rest: 10\n")
    found, _ = errors_of(text, tmp_path)
    assert [m["field"] for m in found] == ["joints[0].built", "joints[0].rest"]
    assert "det" in found[0]["what"] and "no effect" in found[1]["what"]
    assert int(found[1]["line"]) == where(text, "rest:")[0]


def test_merged_keys_are_placed_where_they_are_written(tmp_path):
    text = PAIR.replace("  - name: arm\n    mass: 5\n    shape: {box: [2, 0.2, 0.2]}\n",
                        "  - <<: {mass: -1, shape: {box: [2, 0.2, 0.2]}}\n    name: arm\n")
    (m,), _ = errors_of(text, tmp_path)
    assert m["field"] == "bodies[1].mass" and (int(m["line"]), int(m["col"])) == where(text, "-1")


def test_a_batch_reports_each_files_errors_and_still_solves_the_others(tmp_path):
    good = tmp_path / "a-good.yaml"
    good.write_text("bodies:\n  - {name: bus, mass: 100, shape: {box: [3, 2, 1]}}\n")
    (tmp_path / "b-bad.yaml").write_text(PAIR.replace("mass: 100", "mas: 100").replace("stiffness", "stifness"))
    (tmp_path / "c-bad.yaml").write_text("bodies: [\n")
    run = CliRunner().invoke(main, ["solve", str(tmp_path), "--format", "jsonl"])
    assert run.exit_code == 2
    errors = [line for line in run.stderr.splitlines() if line.startswith("nbody-eq: error:")]
    assert [e.split(":")[2].rsplit("/", 1)[-1] for e in errors] == ["b-bad.yaml", "b-bad.yaml", "c-bad.yaml"]
    assert '"a-good.yaml"' in run.stdout or "a-good.yaml" in run.stdout
    assert '"status": "ok"' in run.stdout.replace('"status":"ok"', '"status": "ok"')
