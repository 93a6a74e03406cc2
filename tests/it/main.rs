//! digitus's integration tests, one binary: a module per behaviour, named for what it pins.
//! They run as threads of one process, so none of them changes process-wide state (current
//! directory, environment, signal handlers, the global rayon pool); commands run as children.

mod common;

mod acceptance_tests_measure_what_their_guideline_says;
mod as_built_features_have_their_predicted_effect;
mod calibration_recovers_a_known_finger;
mod closed_stdout_ends_quietly;
mod degenerate_poses_fail_alone;
mod error_budget_attributes_errors_to_their_terms;
mod external_estimates_are_scored_like_run;
mod gates_report_pass_fail_and_bad_input;
mod hostile_input_is_refused_cleanly;
mod instrument_systematics_have_their_predicted_effects;
mod instruments_see_the_finger_as_the_paper_describes;
mod invalid_scenarios_are_rejected_with_key_and_line;
mod laser_phalanx_axes_are_recovered;
mod link_meshes_are_read_checked_and_written;
mod montecarlo_studies_are_reproducible;
mod montecarlo_sweeps_and_adaptive_stopping;
mod paper_finger_follows_table1;
mod rapier_sweep_agrees_with_quasi_static_oracle;
mod reconstruct_command_reads_ply_files;
mod reconstructed_angles_are_invariant_and_exact;
mod reconstruction_meets_the_accuracy_targets;
mod recordings_match_the_report;
mod results_do_not_depend_on_thread_count;
mod run_writes_a_scored_report;
mod scenarios_extend_a_base;
mod studies_run_across_machines_as_on_one;
mod studies_run_from_the_library;
mod tendon_friction_follows_the_capstan_law;
mod truth_is_deterministic;
mod white_light_phalanx_axes_are_recovered;
