//! taut's core, in f64: everything a study needs from its TOML to a
//! verified result directory, with no GPU, figures or server.
//!
//! Modules, lowest layer first (a module uses only its own layer or lower
//! ones; `tests/it/layers.rs` checks it on the sources):
//! - [`util`], [`numeric`], [`simd`]: small helpers; the one numeric guard
//!   every input number passes and overflow-safe norms; AVX2 dispatch;
//! - [`model`]: networks (planar chains, 3-D bars, and CASPR's rigid-body trees with cables from `taut_multibody`), `G(q)`, force ranges, dynamics, built-in plants, network files, tendon interference geometry;
//! - [`saturation`]: the f64 reference maths (rank, `G⁺`, `G⊥`, `S∞` by facets or the exchange, `S₂`, metrics);
//! - [`lp`]: the Clarabel LP that verifies `S∞`;
//! - [`metric`]: the metric registry — one file per metric: its f64 line evaluation, WGSL twin, verify reference, figure label;
//! - [`study`]: study files → validated [`study::Study`], with its rank and plot requests;
//! - [`engine`]: the backend trait, chunks and aggregates, what every backend shares, the CPU (rayon, f64) backend (the GPU one is `taut-gpu`);
//! - [`output`]: `.npy` fields written in place, the journal of finished chunks, plan and manifest;
//! - [`run`]: a study into a result directory — runs, shards, resume, merge, the directory lock;
//! - [`verify`]: a result re-checked against independent f64 references and the LP.

pub mod engine;
pub mod lp;
pub mod metric;
pub mod model;
pub mod numeric;
pub mod output;
pub mod run;
pub mod saturation;
pub mod simd;
pub mod study;
pub mod util;
pub mod verify;
