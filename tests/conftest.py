"""Shared test configuration."""

from __future__ import annotations

import os
from pathlib import Path

from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=25, deadline=None)
settings.register_profile(
    "quick",
    max_examples=8,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_configure(config):
    """The quick loop (``-m "not slow"``) also asks hypothesis for fewer examples."""
    if config.option.markexpr.strip() == "not slow" and not os.environ.get(
        "HYPOTHESIS_PROFILE"
    ):
        settings.load_profile("quick")


# --- the slow tests ----------------------------------------------------------
# `pytest -m "not slow"` is the quick loop while working (under a minute on 2
# cores); CI runs everything.  Slow are: whole modules whose cost is their
# set-up (the docs build and ruff, subprocess runs, the Dask LocalCluster),
# every test using the cluster, and the few single tests measured at a second
# or more on a quiet 2-core machine (`pytest --durations=40`): XLA compiles,
# traced solves, large hypothesis searches.  Kept here, in one list, so a
# test file needs no edit to join it; names that no longer exist are reported.
SLOW_MODULES = {
    "test_project.py",
    "test_imports.py",
    "test_dask.py",
    "test_plot_layout.py",
}
SLOW_FIXTURES = {"client"}
SLOW_TESTS = {
    "test_the_class_partition_is_the_dense_field_to_1e_3_up_to_a_tenth_of_the_scale",
    "test_a_coarse_level_cuts_the_error_away_from_the_data",
    "test_the_partition_takes_normals_as_directions_and_refuses_a_zero_one",
    "test_mypy_finds_no_error",
    "test_every_public_callable_is_annotated",
    "test_a_users_script_is_checked_through_the_package",
    "test_a_picture_of_a_mesh_is_the_picture_of_its_arrays",
    "test_chunked_contour_uses_the_patches_of_each_block_and_is_closed",
    "test_mutated_insert_files_never_read_differently",
    "test_inserts_on_wanted_layers_and_inserts_false",
    "test_insert_limits_give_the_ezdxf_paths_errors",
    "test_a_tutorial_file_is_written_shown_and_run_by_a_tutorial_shell",
    "test_a_tutorial_shell_exiting_otherwise_fails_the_build",
    "test_generated_layers_are_each_their_own_report",
    "test_many_one_face_layers",
    "test_the_block_weld_is_each_blocks_weld",
    "test_hermite_fits_are_unchanged_by_the_policy",
    "test_the_weights_are_those_of_the_unlimited_solve",
    "test_a_large_system_is_factored_with_blas_on_one_thread",
    "test_tiny_and_huge_normals_are_the_unit_ones",
    "test_rescaling_is_in_the_callers_frame_under_a_transform",
    "test_off_surface_points_sit_at_offset_for_any_length",
    "test_nan_rows_still_mean_no_normal_and_the_rest_are_rescaled",
    "test_what_write_dxf_writes_reads_fast_and_exactly",
    "test_damage_outside_the_entities_declines",
    "test_every_float_written_reads_back_as_itself",
    "test_floats_written_read_back_exactly_hypothesis",
    "test_a_fresh_interpreter_without_embreex_gives_the_embree_answer",
    "test_default_falls_back_to_winding_and_gives_the_embree_answer",
    "test_partition_matches_dense_near_the_data",
    "test_value_and_gradient_are_continuous_across_the_seams",
    "test_dask_client_gives_the_local_fit",
    "test_contour_of_a_torus_is_closed_across_the_seams",
    "test_contour_of_a_lens_at_mine_grid_coordinates_is_closed",
    "test_process_pool_gives_the_serial_fit",
    "test_patch_kernel_is_the_tf_field",
    "test_blocks_and_threads_give_the_field_point_by_point",
    "test_the_quick_mode_finds_nothing",
    "test_the_dask_example_checks_a_bag_of_paths_on_a_local_cluster",
    "test_jobs_print_byte_for_byte_what_one_job_prints",
    "test_results_come_in_the_order_given_and_progress_counts_files",
    "test_a_workers_error_is_raised_in_its_turn",
    "test_on_a_terminal_one_bar_counts_the_files",
    "test_ctrl_c_during_jobs_is_one_line_and_leaves_no_worker",
    "test_a_real_terminal_gets_the_bar_and_quiet_silences_it",
    "test_a_log_file_of_a_real_run_holds_no_carriage_return",
    "test_compare_with_a_shifted_sphere_is_the_shift_to_sampling_accuracy",
    "test_check_json_reports_every_layer_and_the_layers_add_up",
    "test_the_main_job_prints_what_a_geologist_reads",
    "test_finite_in_finite_out_or_a_clean_refusal",
    "test_the_weld_family_gives_finite_answers_or_refuses",
    "test_crossing_pairs_equal_the_narrow_phase_on_every_pair",
    "test_hermite_rbf_at_tiny_and_huge_coordinates_is_the_unit_fit_scaled",
    "test_non_finite_input_inside_tf_function_fails_when_the_graph_runs",
    "test_a_tiny_frame_inside_tf_function_fails_when_the_graph_runs",
    "test_field_far_beyond_float64_is_a_value_error",
    "test_inside_tf_function_a_nan_query_gives_nan_in_its_own_entry_only",
    "test_non_finite_coordinates_fail_inside_tf_function_too",
    "test_stale_temporary_is_removed_when_the_cli_is_terminated_mid_write",
    "test_stale_temporary_from_a_sigkilled_write_does_not_trip_a_later_write",
    "test_a_reversed_triangle_is_another_surface",
    "test_renumbered_reordered_rotated_is_the_same_surface",
    "test_the_xla_kernels_for_large_batches_match_the_plain_ones",
    "test_any_mesh_round_trips_through_a_mesh_entity",
    "test_near_singular_solve_falls_back_inside_tf_function_too",
    "test_gradient_through_solve_and_field_matches_finite_differences",
    "test_invert_runs_inside_tf_function",
    "test_invert_derivative_is_the_implicit_one",
    "test_check_does_not_import_tensorflow",
    "test_importing_the_engines_loads_none_of_their_libraries",
    "test_importing_geometry_does_not_load_matplotlib_tri",
    "test_tutorial_code_runs_and_its_output_numbers_and_pictures_are_put_in",
    # measured at 0.6 s or more in the quick loop (2026-12-20, load 4)
    "test_invert_is_within_1e_3_after_three_steps",
    "test_tight_clusters_keep_the_direct_solve",
    "test_the_marks_drawn_number_the_defects_built_in",
    "test_interpolation_is_traceable_inside_tf_function",
    "test_same_fit_at_the_origin_gives_the_same_surface_shifted",
    "test_mutated_files_never_read_differently",
    "test_sphere_contour_at_mine_coordinates_is_closed",
    "test_complement_emits_the_largest_aligned_cells",
    "test_monotonic_spline_never_leaves_its_neighbouring_knots",
    "test_real_fixtures_agree_with_libigl_but_where_the_definitions_differ",
    "test_coarser_precision_welds_more",
    "test_one_lattice_matches_gslib_declus_exactly",
    "test_both_paths_agree_on_every_fixture",
    "test_tutorial_code_that_fails_is_a_build_error",
    "test_static_shapes_are_checked_while_tracing",
    "test_trilinear_weights_match_vtk_hexahedron_interpolation",
    "test_field_reproduces_every_value_to_1e8_of_the_data_scale",
    "test_splitting_is_unchanged_by_triangle_order_but_for_labels",
    "test_solve_hermite_and_field_run_inside_tf_function",
    "test_contour_in_one_piece_is_welded_like_the_chunked_contour",
    "test_dropping_is_unchanged_by_triangle_order_but_for_order",
    "test_check_plot_draws_the_defects_to_a_png",
    "test_derived_normals_contour_is_wound_inward",
    "test_max_error_on_a_smooth_surface_keeps_a_small_fraction",
    "test_sphere_fit_reproduces_zero_values_and_given_gradients",
    "test_a_callable_transform_equals_the_same_matrix",
    "test_off_surface_bases_point_the_gradient_along_each_normal",
    "test_interpolate_runs_inside_tf_function",
    # and a second pass, at 0.35 s or more
    "test_a_block_inserting_itself_is_an_error_not_a_hang",
    "test_a_clean_cube_shows_no_defect_colour",
    "test_a_duplicate_without_a_normal_merges_with_the_copy_that_has_one",
    "test_a_tie_never_splits_and_the_split_never_depends_on_face_order",
    "test_a_value_that_is_not_a_number_names_file_line_and_text",
    "test_a_wide_fan_out_of_inserts_is_bounded",
    "test_an_anisotropic_transform_stretches_the_field_as_expected",
    "test_an_empty_mesh_draws_with_zero_counts",
    "test_check_counts_entities_and_their_faces",
    "test_check_reports_what_was_reviewed",
    "test_compare_with_a_shifted_copy_equals_the_shift",
    "test_complement_in_a_huge_box_adds_only_whole_cubes_around_the_small_one",
    "test_component_labels_follow_the_triangles_when_permuted",
    "test_counts_survive_permutation_relabelling_motion_and_offset",
    "test_crossing_triangles_are_marked_and_their_pairs_counted",
    "test_cubes_touching_along_edges_come_apart_into_closed_unit_pieces",
    "test_derived_normals_make_the_field_positive_inside_a_convex_body",
    "test_doubled_faces_of_a_closed_surface_match_trimesh_unique_faces",
    "test_dropping_is_unchanged_by_a_mine_grid_offset",
    "test_dropping_is_unchanged_by_vertex_relabelling",
    "test_engines_agree_with_exact_winding_number_away_from_the_surface",
    "test_fast_weld_matches_the_reference_twin",
    "test_field_is_negative_behind_the_normals_and_positive_ahead",
    "test_four_lattices_differ_from_gslib_only_by_its_per_lattice_scaling",
    "test_interpolate_gradient_takes_one_direction_per_point_or_one_for_all",
    "test_invert_finds_a_true_root_where_the_cubic_overshoots",
    "test_invert_is_within_1e_7_after_eight_steps",
    "test_invert_on_a_flat_run_gives_a_root_and_no_nan",
    "test_layers_and_inserts_keywords_agree",
    "test_max_error_leaves_every_point_within_the_budget",
    "test_no_import_breaks_the_layering",
    "test_obj_text_beyond_space_tab_cr_and_lf_is_left_to_the_general_reader",
    "test_pairs_do_not_depend_on_vertex_numbering_or_copies",
    "test_pairs_follow_a_permutation_of_triangles_and_corners",
    "test_pairwise_dist_runs_inside_tf_function",
    "test_rotated_grids_at_an_infinite_length_give_the_convex_hull",
    "test_save_figure_writes_a_png_and_leaves_no_temporary",
    "test_small_chunks_on_threads_give_the_same_pairs",
    "test_solve_hermite_and_field_agree_with_hermite_rbf",
    "test_sphere_contour_has_no_open_or_reversed_edges",
    "test_the_defects_located_always_number_what_the_geometry_counts",
    "test_the_fast_obj_readers_give_what_the_general_one_gives",
    "test_the_open_and_reversed_marks_are_what_edge_defects_counts",
    "test_the_report_ignores_triangle_order_vertex_labels_and_mine_grid_offsets",
    "test_version_is_printed_by_the_command_and_by_python_m",
    "test_welded_vertices_are_the_components_of_within_half_a_unit",
    "test_whatever_is_kept_beside_flat_simplices_the_boundary_stays_closed",
    "test_write_then_read_gives_every_corner_back_bit_for_bit",
    # a third pass, at 0.12 s or more on a quiet machine (2026-12-20)
    "test_a_3d_hull_draws_its_boundary_triangles",
    "test_a_chain_past_the_depth_limit_is_an_error_naming_it",
    "test_a_length_beyond_the_spread_gives_the_convex_hull",
    "test_a_mesh_face_index_ezdxf_overflows_on_exits_2_in_one_line",
    "test_a_non_ascii_name_on_an_ascii_terminal_is_written_escaped",
    "test_a_query_outside_the_grid_fails_inside_tf_function_too",
    "test_a_single_point_with_a_normal_pins_a_field",
    "test_a_truncated_binary_dxf_is_a_value_error_naming_it",
    "test_a_vector_orient_makes_every_dot_product_non_negative",
    "test_an_ezdxf_ini_in_the_working_directory_changes_nothing",
    "test_area_and_volume_survive_permutation_relabelling_motion_and_offset",
    "test_check_gives_a_volume_only_for_a_body_and_says_why_not",
    "test_check_json_is_valid_against_the_shipped_schema",
    "test_clean_drops_twinned_and_degenerate_faces_of_a_3dface_sheet",
    "test_clean_leaves_only_what_it_cannot_repair",
    "test_clean_orients_an_inward_polyface_and_keeps_it_a_polyface",
    "test_clean_winds_every_piece_consistently",
    "test_clean_writes_the_dxf_version_it_read",
    "test_compare_gives_no_volume_difference_for_open_sheets",
    "test_compare_json_is_valid_against_the_shipped_schema",
    "test_compare_of_a_real_fixture_with_itself_is_zero",
    "test_complement_and_present_cells_tile_the_box",
    "test_contour_in_2d_gives_the_zero_contour_lines",
    "test_derivatives_are_per_coordinate_unit_and_exact_for_quadratics",
    "test_every_known_import_violation_still_happens",
    "test_every_known_long_one_is_still_long",
    "test_floats_round_as_python_float_does",
    "test_gradients_with_respect_to_values_are_the_matrix_columns",
    "test_grow_stays_sparse_for_huge_corner_ids",
    "test_importing_the_module_does_not_import_matplotlib",
    "test_inputs_are_not_modified",
    "test_invert_handles_decreasing_knots",
    "test_invert_inverts_the_linear_extrapolation_outside_the_knots",
    "test_invert_reaches_the_rounding_floor_at_twelve_steps",
    "test_no_module_or_function_is_too_long",
    "test_no_more_reversed_edges_or_flips_than_trimesh_and_libigl",
    "test_on_grid_subsets_the_boundary_is_closed_and_encloses_the_kept_simplices",
    "test_quadratics_are_reproduced_everywhere_including_the_border",
    "test_real_file_edge_counts",
    "test_real_fixture_counts",
    "test_single_normal_plus_on_surface_points_pins_the_sign",
    "test_slivers_are_marked_where_validate_finds_them",
    "test_sphere_contour_vertices_lie_within_one_percent_of_the_radius",
    "test_squashed_sphere_contours_as_an_ellipsoid",
    "test_the_answer_does_not_depend_on_the_order_of_the_triangles",
    "test_the_check_example_is_the_cli_table",
    "test_the_closed_form_eigenvectors_match_lapack",
    "test_the_declustered_means_follow_gslib_over_the_same_sweep",
    "test_the_fast_path_reads_the_plain_mesh_fixtures",
    "test_the_files_the_issue_names_leave_only_what_edges_on_three_faces_force",
    "test_the_page_has_its_examples",
    "test_the_table_json_and_picture_count_the_same_non_manifold_edges",
    "test_the_title_carries_the_counts",
    "test_uncommon_reads_its_mesh_and_both_polyfaces_in_file_order",
    "test_weights_sum_to_the_number_of_samples",
    "test_weld_is_idempotent",
}


def pytest_collection_modifyitems(config, items):
    import pytest

    seen = set()
    for item in items:
        name = getattr(item, "originalname", item.name)
        fixtures = set(getattr(item, "fixturenames", ()))
        if (
            item.path.name in SLOW_MODULES
            or name in SLOW_TESTS
            or fixtures & SLOW_FIXTURES
        ):
            item.add_marker(pytest.mark.slow)
        seen.add(name)
    whole_suite = not config.args or config.args == config.getini("testpaths")
    missing = SLOW_TESTS - seen
    if whole_suite and missing and not config.option.keyword:
        # Said, not raised: a collection error elsewhere must not hide behind
        # this (the names then go unseen), and a stale name marks nothing.
        config.issue_config_time_warning(
            pytest.PytestConfigWarning(
                "tests/conftest.py SLOW_TESTS names tests that were not "
                f"collected: {sorted(missing)}"
            ),
            stacklevel=2,
        )
