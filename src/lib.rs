//! taut: percent saturation of tendon-driven robots and tensegrity
//! structures over dense design grids (see README.md and MATH.md).
//!
//! Where things live:
//! - [`model`]: networks (bars, nodes, tendons), `G(q)` by virtual work, built-in plants;
//! - [`saturation`]: the f64 reference maths (rank, `G⁺`, `G⊥`, `S∞` by facets, `S₂`, metrics);
//! - [`lp`]: the Clarabel LP that verifies `S∞`;
//! - [`study`]: study files → validated [`study::Study`];
//! - [`engine`]: chunks, the CPU backend, runs, shards, resume, merge;
//! - [`output`]: `.npy` fields written in place, the journal of finished chunks, plan and manifest;
//! - [`simd`]: the hot loops compiled for the baseline and for AVX2, chosen at run time;
//! - [`trajectory`]: minimum time along a path (TOPP-RA on Theorem 2 / Corollary 2);
//! - [`control`]: feedback simulation with an uncertain plant (paper §6, `taut simulate`);
//! - [`verify`]: `taut verify`, results re-checked point by point against the LP;
//! - [`plot`]: heatmaps with level curves, comparisons, bounds, network drawings;
//! - [`cli`]: the `taut` command line.

// `!(a < b)` is how the input checks reject NaN along with out-of-order values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod cli;
pub mod control;
pub mod engine;
pub mod lp;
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
