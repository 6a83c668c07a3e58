//! All integration tests in one binary (one link instead of 36 after a library change).
//! One module per area; shared helpers in `common`. Run one area with e.g.
//! `cargo test --release --test it sim_link::`.

mod common;

mod analyze_cli;
mod asd_cli;
mod cli;
mod design_errors;
mod design_expr;
mod design_presets;
mod doppler_chain;
mod doppler_cli;
mod figures;
mod filter_decimate;
mod filter_discretise;
mod fuzz;
mod hardening;
mod headline;
mod lisa;
mod lisa_core;
mod lisa_sim;
mod noise_sources;
mod output_ensemble;
mod output_memory;
mod output_partial;
mod output_roundtrip;
mod output_safety;
mod plot_axes;
mod plot_decimate;
mod plot_render;
mod plot_robust;
mod readers_l1b;
mod readers_malformed;
mod reproduce_quick;
mod response_budget;
mod response_closed_form;
mod response_fixtures;
mod response_poles;
mod response_presets;
mod response_pulling;
mod run_api;
mod sim_doppler;
mod sim_link;
mod sim_spectra;
mod sim_table2;
mod simulate_cli;
mod spectral_fixtures;
mod spectral_lpsd;
mod spectral_stitch;
mod spectral_welch;
mod split_checks;
mod study;
mod tune;
