//! taut: percent saturation of tendon-driven robots and tensegrity
//! structures over dense design grids (see README.md and docs/guide/; the maths every
//! "MATH.md §N" cites is `docs/MATH.md`, the layering `docs/ARCHITECTURE.md`).
//!
//! Where things live, lowest layer first (a module uses only its own layer
//! or lower ones; `tests/it/layers.rs` checks it):
//! - [`util`], [`numeric`], [`simd`]: small helpers; the one numeric guard
//!   every input number passes and overflow-safe norms; AVX2 dispatch;
//! - [`model`]: networks (planar chains, 3-D bars, and CASPR's rigid-body trees with cables from `taut_multibody`), `G(q)`, force ranges, dynamics, built-in plants, network files, tendon interference geometry;
//! - [`saturation`]: the f64 reference maths (rank, `G⁺`, `G⊥`, `S∞` by facets or the exchange, `S₂`, metrics);
//! - [`lp`]: the Clarabel LP that verifies `S∞`;
//! - [`metric`]: the metric registry — one file per metric: its f64 line evaluation, WGSL twin, verify reference, figure label;
//! - [`study`]: study files → validated [`study::Study`], with its rank and plot requests;
//! - [`engine`]: the backend trait, chunks and aggregates; the CPU (rayon, f64) and GPU (wgpu, f32) backends;
//! - [`output`]: `.npy` fields written in place, the journal of finished chunks, plan and manifest;
//! - [`run`]: a study into a result directory — runs, shards, resume, merge, the directory lock;
//! - [`verify`], [`rank`], [`plot`]: consumers of results — LP re-checks, rankings, figures;
//! - [`cluster`]: a study as a SLURM job array — scripts, submission, status, recovery;
//! - [`explore`]: the browser explorer — views of a study as cut-down studies, its HTTP server;
//! - [`trajectory`]: minimum time along a path (TOPP-RA on Theorem 2 / Corollary 2);
//! - [`control`]: feedback simulation with an uncertain plant (paper §6, `taut simulate`);
//! - [`cli`]: the `taut` command line, one file per subcommand.

// `!(a < b)` is how the input checks reject NaN along with out-of-order values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod cli;
pub mod cluster;
pub mod control;
pub mod engine;
pub mod explore;
pub mod lp;
pub mod metric;
pub mod model;
pub mod numeric;
pub mod output;
pub mod plot;
pub mod rank;
pub mod run;
pub mod saturation;
pub mod simd;
pub mod study;
pub mod trajectory;
pub mod util;
pub mod verify;
