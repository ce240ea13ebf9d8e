"""The one gate grammar (nbody_eq.gates) shared by ``solve --require`` and ``sweep --require``."""

import pytest

from nbody_eq.gates import GATE_FAMILIES, TOKENS, Count, Gate, SweepGate, parse_gate


def test_a_count_gate_is_normalised_and_an_unknown_one_names_the_whole_grammar():
    assert parse_gate(" count: planar-x1x2 >= 3 ") == "count:planar-x1x2>=3"
    with pytest.raises(ValueError) as err:
        parse_gate("count:nonsense>=1")
    message = str(err.value)
    assert all(repr(t) in message for t in TOKENS) and all(f in message for f in GATE_FAMILIES)


@pytest.mark.parametrize("op, n, passing, failing", [(">=", 2, 2, 1), ("<=", 2, 2, 3), ("==", 2, 2, 3),
                                                     (">", 2, 3, 2), ("<", 2, 1, 2)])
def test_count_comparisons(op, n, passing, failing):
    count = Count.of(f"count:any{op}{n}")
    assert count.why(passing) is None
    assert count.why(failing) == f"count of any is {failing}, required {op}{n}"


def test_file_and_sweep_gates_accept_the_same_gates():
    for text in [*TOKENS, "count:spatial<4"]:
        assert SweepGate.parse(text).gate == Gate.parse(text).text == parse_gate(text)
    for bad in ("stabel", "count:spatial=>4", "count:sphere>=1"):
        for parse in (Gate.parse, SweepGate.parse):
            with pytest.raises(ValueError, match="unknown gate"):
                parse(bad)


def test_a_sweep_range_is_two_finite_ordered_numbers():
    gate = SweepGate.parse("stable @ 1:2.5")
    assert (gate.gate, gate.lo, gate.hi) == ("stable", 1.0, 2.5)
    for bad, why in (("stable@2:1", "reversed"), ("stable@a:1", "numbers"), ("stable@0:inf", "finite")):
        with pytest.raises(ValueError, match=why):
            SweepGate.parse(bad)
