//! taut's integration tests, one binary: `cargo test --test it`.

mod browser;
mod chebyshev;
mod cli_eval;
mod codesign;
mod common;
mod control;
mod docs;
mod errors;
mod explore;
mod figures;
mod foundation;
mod fuzz;
mod gpu;
mod gpu_layout;
mod guards;
mod layers;
mod mintime;
mod oracle;
mod plot;
mod python;
mod slurm;
mod small;
mod spatial;
mod study;
mod verify;
