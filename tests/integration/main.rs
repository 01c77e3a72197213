//! Integration tests: one binary, a module per topic (STYLE item 11).

mod cli;
mod common;
mod exchange;
mod fixtures;
mod flat_sheet;
mod fold;
mod fuzz;
mod hard_cases;
mod homogenize;
mod layering;
mod library;
#[cfg(feature = "rerun")]
mod log;
mod pipeline_road;
mod robustness;
mod same_results;
mod sheet;
mod symmetry_laws;
