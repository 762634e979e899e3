//! taut: percent saturation of tendon-driven robots and tensegrity
//! structures over dense design grids (see README.md and MATH.md).
//!
//! Where things live:
//! - [`model`]: networks (bars, nodes, tendons), `G(q)` by virtual work, built-in plants;
//! - [`saturation`]: the f64 reference maths (rank, `G⁺`, `G⊥`, `S∞` by facets, `S₂`, metrics);
//! - [`lp`]: the Clarabel LP that verifies `S∞`;
//! - [`trajectory`]: minimum time along a path (TOPP-RA on Theorem 2 / Corollary 2);
//! - [`cli`]: the `taut` command line.

pub mod cli;
pub mod lp;
pub mod model;
pub mod saturation;
pub mod trajectory;
pub mod util;
