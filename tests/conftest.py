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
# machine, 2026-12-22) while their siblings are quick, and, later that day, every test and case over
# 0.7 s in a fresh clone on a host four times slower than usual (the published-number test
# test_paper_3_3_branch_gives_exactly_the_16_published_solutions stays): marked slow here, as other
# whole tests are by their decorator, so that the README's test command stays within two minutes;
# ``.ci/run`` runs them with the other slow tests (``-m slow``).
SLOW_CASES = frozenset({
    'tests/test_api.py::test_solve_counts_what_the_command_lists',
    'tests/test_as_built_certificate.py::test_ball_jets_are_the_model_potential_in_every_chart_and_enclose_their_boxes[stiffness1]',
    'tests/test_as_built_certificate.py::test_ball_jets_are_the_model_potential_in_every_chart_and_enclose_their_boxes[stiffness2]',
    'tests/test_as_built_certificate.py::test_every_point_of_the_search_and_of_the_oracle_is_proven[0-1-False-False]',
    'tests/test_as_built_certificate.py::test_every_point_of_the_search_and_of_the_oracle_is_proven[2-2-False-True]',
    'tests/test_as_built_certificate.py::test_jets_are_the_model_potential_and_its_derivatives[1-2-True]',
    'tests/test_as_built_equilibria.py::test_a_ball_joint_equilibrium_built_in_stays_one[3-hinge]',
    'tests/test_as_built_equilibria.py::test_nothing_outside_the_reported_set[0-1-False-False]',
    'tests/test_as_built_equilibria.py::test_nothing_outside_the_reported_set[1-1-False-True]',
    'tests/test_as_built_equilibria.py::test_nothing_outside_the_reported_set[2-2-False-True]',
    'tests/test_as_built_oracle.py::test_single_body_lagrange_attitude_stays_pitch_unstable_one_goes[inertia0-True]',
    'tests/test_as_built_outputs.py::test_sweep_over_rest_and_stiffness[joints.sada.rest=0:40:2]',
    'tests/test_as_built_reduced.py::test_eigen_enclosures_hold_every_point_of_their_boxes',
    'tests/test_as_built_reduced.py::test_the_reduced_proof_holds_every_critical_point_the_oracle_finds[random-1]',
    'tests/test_as_built_report.py::test_hessian_is_the_second_difference_of_the_oracle_potential[6-kinds1]',
    'tests/test_as_built_report.py::test_joint_reactions_are_the_newton_euler_balance_of_the_bodies_beyond[6-kinds1]',
    'tests/test_batch.py::test_every_example_config_solves_completely[chain-3.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[cylinder-chain.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[dumbbell.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[paper-3.3-all-branches.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[paper-3.6-all-branches.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[paper-3.6.yaml]',
    'tests/test_batch.py::test_every_example_config_solves_completely[star.yaml]',
    'tests/test_batch_robustness.py::test_a_killed_worker_loses_only_its_own_file',
    'tests/test_cli.py::test_jobs_on_one_file_tracks_on_that_many_threads_with_the_same_document',
    'tests/test_compact_json.py::test_from_reads_solve_5_and_solve_4_and_reproduces_ids_and_verdicts',
    'tests/test_enumeration_vs_phc.py::test_general_planar_counts_equal_phc[planar-x1x2-3-False-1]',
    'tests/test_enumeration_vs_phc.py::test_general_planar_counts_equal_phc[planar-x1x2-3-True-1]',
    'tests/test_enumeration_vs_phc.py::test_general_planar_counts_equal_phc[planar-x1x3-3-True-1]',
    'tests/test_enumeration_vs_phc.py::test_special_class_counts_equal_phc[2-True-1]',
    'tests/test_hardening_io.py::test_item10_numbers_beyond_the_float_range_give_one_clear_error_and_no_warning[inversion overflows]',
    'tests/test_hardening_io.py::test_item1_a_closed_stdout_is_an_error[solve]',
    'tests/test_hardening_io.py::test_item1_the_long_solve_is_not_started_when_the_directory_is_missing',
    'tests/test_hardening_io.py::test_item6_ctrl_c_during_parallel_work_exits_130_ends_the_workers_and_keeps_the_old_output[solve-group]',
    'tests/test_hardening_io.py::test_item6_ctrl_c_during_parallel_work_exits_130_ends_the_workers_and_keeps_the_old_output[solve-process]',
    'tests/test_hardening_io.py::test_item6_ctrl_c_during_parallel_work_exits_130_ends_the_workers_and_keeps_the_old_output[sweep-group]',
    'tests/test_hardening_semantics.py::test_item8_solve_gives_gimbal_locked_equilibria_an_undetermined_verdict',
    'tests/test_hardening_semantics.py::test_item9_a_family_asked_for_but_not_searched_is_never_complete',
    'tests/test_hardening_trust.py::test_item2_a_device_a_fifo_and_a_huge_file_are_refused_at_once',
    'tests/test_hardening_trust.py::test_item5_an_unknown_joint_with_a_slow_solve_is_reported_within_seconds',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form0-cycle0-winding0-numba]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form0-cycle0-winding0-numpy]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form1-cycle1-winding1-numba]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form1-cycle1-winding1-numpy]',
    'tests/test_homotopy.py::test_cauchy_loops_count_cycle_and_winding_of_x0[form2-cycle2-winding2-numpy]',
    'tests/test_homotopy.py::test_deterministic_for_seed',
    'tests/test_homotopy_layout.py::test_no_private_name_crosses_into_or_out_of_the_homotopy_core',
    'tests/test_house_byte_identical.py::test_solve_json_is_unchanged[generic-pair]',
    'tests/test_house_byte_identical.py::test_solve_json_is_unchanged[paper-3.3-all-branches]',
    'tests/test_house_byte_identical.py::test_solve_json_is_unchanged[paper-3.6-all-branches]',
    'tests/test_house_byte_identical.py::test_solve_json_is_unchanged[paper-3.6]',
    'tests/test_house_layout.py::test_no_bare_threshold_outside_the_tolerances_modules',
    'tests/test_ids.py::test_ids_do_not_depend_on_the_family_filter[config3-collinear]',
    'tests/test_ids.py::test_ids_do_not_depend_on_the_seed[seeds0]',
    'tests/test_kernel.py::test_compiled_refine_is_numpys_and_its_residuals_are_as_accurate_as_longdouble[complex]',
    'tests/test_newuser_looks.py::test_item6_free_spin_reasons_count_the_printed_negative_eigenvalues',
    'tests/test_newuser_looks.py::test_item8_sweep_counts_step_at_the_located_events',
    'tests/test_phc_crosscheck.py::test_real_solutions_agree_with_phc[3-full-1]',
    'tests/test_phc_reference.py::test_real_solutions_equal_phc[general-6-full-planar-x2x3]',
    'tests/test_planar.py::test_every_reported_equilibrium_verifies_and_no_two_are_equivalent',
    'tests/test_planar.py::test_paper_3_3_all_branches_counts',
    'tests/test_planar.py::test_special_class_count_matches_newton_from_a_dense_grid',
    'tests/test_planar.py::test_special_class_solutions_solve_the_polynomial_system[planar-x1x2-2]',
    'tests/test_planar.py::test_special_class_solutions_solve_the_polynomial_system[planar-x1x2-3]',
    'tests/test_planar.py::test_special_class_solutions_solve_the_polynomial_system[planar-x1x3-3]',
    'tests/test_scale_invariance.py::test_random_systems_are_unit_free[2-special]',
    'tests/test_shell.py::test_band_edge_inversions_closed_equal_root_finding[cone]',
    'tests/test_shell.py::test_band_edge_inversions_closed_equal_root_finding[paraboloid]',
    'tests/test_shell.py::test_integration_keeps_radius_at_computed_speed[ellipsoid_oblate]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[cone]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[ellipsoid_oblate]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[ellipsoid_prolate]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[hyperboloid]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[paraboloid]',
    'tests/test_shell.py::test_inversions_round_trip_closed_and_general[sphere]',
    'tests/test_shell_rolling.py::test_steady_state_stays_and_a_disturbance_stays_small[sphere]',
    'tests/test_simulation.py::test_single_bodies[spec0]',
    'tests/test_simulation.py::test_single_bodies[spec1]',
    'tests/test_spatial.py::test_paper_branch_configs_have_the_same_equilibria_in_all[paper-3.3]',
    'tests/test_spatial.py::test_paper_branch_configs_have_the_same_equilibria_in_all[paper-3.6]',
    'tests/test_spatial.py::test_paper_union_is_planar_and_collinear_plus_spatial_without_duplicates[paper-3.3-all-branches.yaml-144-0]',
    'tests/test_spatial.py::test_paper_union_is_planar_and_collinear_plus_spatial_without_duplicates[paper-3.6-all-branches.yaml-392-240]',
    'tests/test_spatial_phc.py::test_live_single_body_equals_phc',
    'tests/test_stability_fastpath.py::test_every_example_config_gets_the_general_paths_verdicts[chain-3]',
    'tests/test_stability_fastpath.py::test_every_example_config_gets_the_general_paths_verdicts[cylinder-chain]',
    'tests/test_stability_fastpath.py::test_every_example_config_gets_the_general_paths_verdicts[dumbbell]',
    'tests/test_verdicts_reduced.py::test_ball_joint_verdicts_match_the_oracle[cylinder-chain-9]',
    'tests/test_verdicts_reduced.py::test_ball_joint_verdicts_match_the_oracle[dumbbell-2]',
    'tests/test_verdicts_reduced.py::test_ball_joint_verdicts_match_the_oracle[mixed-12]',
    'tests/test_verdicts_reduced.py::test_box_boom_and_cylinder_boom_agree[box0]',
    'tests/test_verdicts_reduced.py::test_box_boom_and_cylinder_boom_agree[box1]',
    'tests/test_verdicts_reduced.py::test_box_boom_and_cylinder_boom_agree[box2]',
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
