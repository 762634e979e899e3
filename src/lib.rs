//! taut: percent saturation of tendon-driven robots and tensegrity
//! structures over dense design grids (see README.md and docs/guide/; the maths every
//! "MATH.md §N" cites is `docs/MATH.md`, the layering `docs/ARCHITECTURE.md`).
//!
//! This root crate is the `taut` command line ([`cli`]) and a facade: the
//! library lives in the workspace's crates under `crates/`, lowest first
//! (a crate depends only on crates below it; Cargo enforces it), and is
//! re-exported here under one path per module:
//! - `taut-core`: [`util`], [`numeric`], [`simd`] (helpers, the numeric guard,
//!   AVX2 dispatch); [`model`] (networks, `G(q)`, force ranges, dynamics,
//!   network files, interference geometry); [`saturation`] (the f64
//!   reference maths) and [`lp`] (the Clarabel LP); [`metric`] (the metric
//!   registry); [`study`] (study files → validated studies); [`engine`] (the
//!   backend trait, chunks, aggregates, the CPU engine); [`output`] (result
//!   files); [`run`] (a study into a result directory); [`verify`] (LP
//!   re-checks of a result);
//! - `taut-gpu`: [`engine::gpu`] (the wgpu backend) and [`engine::select`]
//!   (which backend a run gets);
//! - `taut-plot`: [`plot`] (figures); `taut-rank`: [`rank`] (layout and
//!   design rankings, the bounded search); `taut-cluster`: [`cluster`]
//!   (SLURM job arrays); `taut-explore`: [`explore`] (the browser explorer);
//!   `taut-motion`: [`trajectory`] (minimum time) and [`control`] (feedback
//!   simulation); `taut-job`: [`job`] (a study end to end: what `taut run`
//!   and the Python module's `taut.run` both call).

pub mod cli;

pub use taut_core::{
    lp, metric, model, numeric, output, run, saturation, simd, study, util, verify,
};

/// The engine: `taut-core`'s backend trait, chunks, aggregates and CPU
/// backend, with `taut-gpu`'s GPU backend and backend choice beside them.
pub mod engine {
    pub use taut_core::engine::*;
    pub use taut_gpu as gpu;
    pub use taut_gpu::select;
}

pub use taut_cluster as cluster;
pub use taut_explore as explore;
pub use taut_job as job;
pub use taut_motion::{control, trajectory};
pub use taut_plot as plot;
pub use taut_rank as rank;
