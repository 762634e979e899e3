//! taut's integration tests, one binary: `cargo test --test it`.

mod cli_eval;
mod foundation;
mod plot;
mod study;
