import os
import sys
from pathlib import Path

# The suite runs in two worker processes on two cores: one BLAS thread each (idle OpenBLAS threads spin
# and bill the other worker's core). Set before numpy is first imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).parent))


import pytest  # noqa: E402  (after the BLAS settings above)

# Parametrised cases that each took more than ~0.7 s (``python -m pytest --durations=0`` on the 2-core
# machine, 2026-12-22) while their siblings are quick: marked slow here, as whole tests are by their
# decorator, so that the README's test command stays within two minutes; ``.ci/run`` runs them with
# the other slow tests (``-m slow``).
SLOW_CASES = frozenset({
    'tests/test_as_built_certificate.py::test_ball_jets_are_the_model_potential_in_every_chart_and_enclose_their_boxes[stiffness1]',
    'tests/test_as_built_certificate.py::test_ball_jets_are_the_model_potential_in_every_chart_and_enclose_their_boxes[stiffness2]',
    'tests/test_as_built_certificate.py::test_every_point_of_the_search_and_of_the_oracle_is_proven[0-1-False-False]',
    'tests/test_as_built_certificate.py::test_every_point_of_the_search_and_of_the_oracle_is_proven[2-2-False-True]',
    'tests/test_as_built_certificate.py::test_jets_are_the_model_potential_and_its_derivatives[1-2-True]',
    'tests/test_as_built_equilibria.py::test_a_ball_joint_equilibrium_built_in_stays_one[3-hinge]',
    'tests/test_as_built_equilibria.py::test_nothing_outside_the_reported_set[0-1-False-False]',
    'tests/test_as_built_equilibria.py::test_nothing_outside_the_reported_set[1-1-False-True]',
    'tests/test_as_built_equilibria.py::test_nothing_outside_the_reported_set[2-2-False-True]',
    'tests/test_as_built_outputs.py::test_sweep_over_rest_and_stiffness[joints.sada.rest=0:40:2]',
    'tests/test_as_built_reduced.py::test_the_reduced_proof_holds_every_critical_point_the_oracle_finds[random-1]',
    'tests/test_as_built_report.py::test_hessian_is_the_second_difference_of_the_oracle_potential[6-kinds1]',
    'tests/test_batch.py::test_every_example_config_solves_completely[chain-3.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[cylinder-chain.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[dumbbell.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[paper-3.6-all-branches.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[star.yaml]',
    'tests/test_hardening_io.py::test_item10_numbers_beyond_the_float_range_give_one_clear_error_and_no_warning[inversion overflows]',
    'tests/test_hardening_io.py::test_item6_ctrl_c_during_parallel_work_exits_130_ends_the_workers_and_keeps_the_old_output[solve-group]',
    'tests/test_hardening_io.py::test_item6_ctrl_c_during_parallel_work_exits_130_ends_the_workers_and_keeps_the_old_output[solve-process]',
    'tests/test_hardening_io.py::test_item6_ctrl_c_during_parallel_work_exits_130_ends_the_workers_and_keeps_the_old_output[sweep-group]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form0-cycle0-winding0-numba]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form0-cycle0-winding0-numpy]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form1-cycle1-winding1-numpy]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form2-cycle2-winding2-numpy]',
    'tests/test_house_byte_identical.py::test_solve_json_is_unchanged[paper-3.6-all-branches]',
    'tests/test_ids.py::test_ids_do_not_depend_on_the_family_filter[config3-collinear]',
    'tests/test_ids.py::test_ids_do_not_depend_on_the_seed[seeds0]',
    'tests/test_phc_reference.py::test_real_solutions_equal_phc[general-6-full-planar-x2x3]',
    'tests/test_planar.py::test_special_class_solutions_solve_the_polynomial_system[planar-x1x2-3]',
    'tests/test_planar.py::test_special_class_solutions_solve_the_polynomial_system[planar-x1x3-3]',
    'tests/test_scale_invariance.py::test_random_systems_are_unit_free[2-special]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[cone]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[ellipsoid_oblate]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[ellipsoid_prolate]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[hyperboloid]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[sphere]',
    'tests/test_simulation.py::test_single_bodies[spec0]',
    'tests/test_simulation.py::test_single_bodies[spec1]',
    'tests/test_spatial.py::test_paper_union_is_planar_and_collinear_plus_spatial_without_duplicates[paper-3.3-all-branches.yaml-144-0]',
    'tests/test_spatial.py::test_paper_union_is_planar_and_collinear_plus_spatial_without_duplicates[paper-3.6-all-branches.yaml-392-240]',
    'tests/test_stability_fastpath.py::test_every_example_config_gets_the_general_paths_verdicts[chain-3]',
    'tests/test_stability_fastpath.py::test_every_example_config_gets_the_general_paths_verdicts[cylinder-chain]',
    'tests/test_verdicts_reduced.py::test_ball_joint_verdicts_match_the_oracle[cylinder-chain-9]',
    'tests/test_verdicts_reduced.py::test_ball_joint_verdicts_match_the_oracle[dumbbell-2]',
    'tests/test_verdicts_reduced.py::test_ball_joint_verdicts_match_the_oracle[mixed-12]',
})


@pytest.hookimpl(tryfirst=True)  # before the marker expression deselects
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.nodeid in SLOW_CASES:
            item.add_marker(pytest.mark.slow)


@pytest.fixture
def need_phc():
    """Skip a test that needs PHCpack's ``phc`` when it is not installed — except in CI, where its
    absence is a failure (``.ci/run`` installs it)."""
    from oracles.phc import phc_available

    if phc_available() is None:
        if os.environ.get("CI"):
            pytest.fail("phc (PHCpack) is required in CI but not on PATH")
        pytest.skip("phc (PHCpack) not on PATH")
