//! Result files: NumPy `.npy` fields written in place ([`fields`]), the
//! journal of finished chunks, the unit of resume and sharding
//! ([`journal`]), the plan and the manifest. Every other file is written
//! atomically ([`crate::util::write_atomic`]: temporary name, then rename).

mod error;
pub mod fields;
pub mod journal;
pub mod npy;
pub mod report;

pub use error::{JournalError, ManifestError, NpyError, PlanError};

use crate::study::{Axis, Dtype, InputFile, Metric, Reduction, Study};
use serde::{Deserialize, Serialize};

/// What finalising a result needs, written at the start of a run as
/// `plan.json`: shards and resumed runs check it against their own study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub taut_version: String,
    pub title: String,
    pub study_path: Option<String>,
    pub study_hash: String,
    /// The network files the study read, pinned by their bytes.
    #[serde(default)]
    pub inputs: Vec<InputFile>,
    pub networks: Vec<String>,
    pub axes: Vec<Axis>,
    /// Axis indices in evaluation (chunk) order.
    pub internal_order: Vec<usize>,
    pub fields: Vec<Metric>,
    pub reductions: Vec<Reduction>,
    pub dtype: Dtype,
    pub points: u64,
    pub chunk_points: u64,
    pub chunks: u64,
}

impl Plan {
    pub fn of(study: &Study) -> Plan {
        Plan {
            taut_version: env!("CARGO_PKG_VERSION").to_string(),
            title: study.title.clone(),
            // absolute, so `taut verify` finds relative network files from anywhere
            study_path: study.source.as_ref().map(|p| {
                std::fs::canonicalize(p)
                    .unwrap_or_else(|_| p.clone())
                    .display()
                    .to_string()
            }),
            study_hash: study.hash.clone(),
            inputs: study.inputs.clone(),
            networks: study
                .networks
                .iter()
                .map(|n| n.name().to_string())
                .collect(),
            axes: study.axes.clone(),
            internal_order: study.internal_order(),
            fields: study.fields.clone(),
            reductions: study.reductions.clone(),
            dtype: study.dtype,
            points: study.points(),
            chunk_points: study.chunk_points,
            chunks: study.points().div_ceil(study.chunk_points),
        }
    }

    /// Checks that a plan read from disk is consistent in itself, so that
    /// nothing computed from it (chunk ranges, the odometer, cell indices)
    /// can go out of bounds: an edited or damaged `plan.json` is an error.
    pub fn check(&self) -> Result<(), PlanError> {
        let naxes = self.axes.len();
        let mut seen = vec![false; naxes];
        for &a in &self.internal_order {
            if a >= naxes || std::mem::replace(&mut seen[a], true) {
                return Err(PlanError::InternalOrder);
            }
        }
        if seen.iter().any(|s| !s) {
            return Err(PlanError::InternalOrder);
        }
        let mut points: u64 = 1;
        for a in &self.axes {
            if a.values.is_empty() || a.values.len() != a.internal.len() {
                return Err(PlanError::AxisValues(a.name.clone()));
            }
            if a.class == crate::study::AxisClass::Network && a.len() != self.networks.len() {
                return Err(PlanError::AxisNetworks(a.name.clone()));
            }
            points = points
                .checked_mul(a.len() as u64)
                .filter(|p| *p <= crate::study::MAX_GRID_POINTS)
                .ok_or(PlanError::TooManyPoints)?;
        }
        if points != self.points {
            return Err(PlanError::Points {
                points: self.points,
                axes: points,
            });
        }
        if self.chunk_points == 0 || self.chunks != self.points.div_ceil(self.chunk_points) {
            return Err(PlanError::Chunks);
        }
        for r in &self.reductions {
            if r.over.is_empty() || r.ops.is_empty() || r.over.iter().any(|&a| a >= naxes) {
                return Err(PlanError::ReductionAxes(r.metric.name().to_string()));
            }
        }
        Ok(())
    }

    /// Whether two plans describe the same chunks (shards and resume):
    /// the same study text and the same bytes of every network file.
    pub fn same_work(&self, o: &Plan) -> bool {
        self.study_hash == o.study_hash
            && self.inputs == o.inputs
            && self.points == o.points
            && self.chunk_points == o.chunk_points
            && self.fields == o.fields
            && self.dtype == o.dtype
    }

    /// What the journal is tied to: the study text and its input files.
    pub fn identity(&self) -> String {
        use sha2::Digest;
        let mut h = sha2::Sha256::new();
        h.update(self.study_hash.as_bytes());
        for f in &self.inputs {
            h.update(b"\0");
            h.update(f.path.as_bytes());
            h.update(b"\0");
            h.update(f.sha256.as_bytes());
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Why `self` (an earlier run's plan) and `now` differ, for an error.
    pub fn difference(&self, now: &Plan) -> String {
        if self.study_hash != now.study_hash {
            "the study text differs".into()
        } else if let Some(why) = crate::study::changed_input(&self.inputs, &now.inputs) {
            why
        } else {
            "the chunking or fields differ".into()
        }
    }

    pub fn shape(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.len()).collect()
    }

    /// File name of a dense field.
    pub fn field_file(m: Metric) -> String {
        format!("{}.npy", m.name())
    }

    /// File name of a reduction's CSV.
    pub fn reduction_file(&self, r: &Reduction) -> String {
        let over: Vec<&str> = r.over.iter().map(|&a| self.axes[a].name.as_str()).collect();
        format!("{}_over_{}.csv", r.metric.name(), over.join("_"))
    }
}

/// One dense field in the manifest.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FieldEntry {
    pub name: String,
    pub file: String,
    pub dtype: String,
    pub shape: Vec<usize>,
    pub axes: Vec<String>,
    /// Points without a value (`NaN` in the file): τ outside range(G),
    /// a zero-length tendon, an impossible parameter.
    pub infeasible: u64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReductionEntry {
    pub metric: String,
    pub over: Vec<String>,
    pub ops: Vec<String>,
    pub file: String,
    pub infeasible: u64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AxisEntry {
    pub name: String,
    pub unit: String,
    pub bind: String,
    pub values: Vec<f64>,
    /// For the `network` axis: the network names its values index.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub labels: Option<Vec<String>>,
    /// The study's display label of the axis (`label = …`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// `manifest.json`: what a result holds and how it was made.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    pub taut_version: String,
    pub title: String,
    pub study_path: Option<String>,
    pub study_hash: String,
    /// The network files the study read, pinned by their bytes.
    #[serde(default)]
    pub inputs: Vec<InputFile>,
    pub backend: String,
    pub backend_detail: String,
    pub networks: Vec<String>,
    pub axes: Vec<AxisEntry>,
    pub fields: Vec<FieldEntry>,
    pub reductions: Vec<ReductionEntry>,
    pub points: u64,
    pub chunks: u64,
    pub chunk_points: u64,
    pub chunks_computed: u64,
    pub chunks_reused: u64,
    pub eval_seconds: f64,
    pub write_seconds: f64,
    pub wall_seconds: f64,
    pub points_per_second: f64,
    /// The LP check of `taut run --verify N` (see [`report`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify: Option<report::VerifyReport>,
    /// What the `[rank]` ranking did (`rank::finish`), absent before one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ranking: Option<RankingEntry>,
}

impl Manifest {
    /// The file name in a result directory.
    pub const FILE: &'static str = "manifest.json";

    /// `dir/manifest.json`; `None` where there is none. Every reader of a
    /// manifest comes here (the run, resume, verify, plot, rank).
    pub fn read(dir: &std::path::Path) -> Result<Option<Manifest>, ManifestError> {
        let path = dir.join(Self::FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(ManifestError::Read { path, source }),
        };
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| ManifestError::Parse { path, source })
    }

    /// Writes `dir/manifest.json` whole (renamed into place): the one writer.
    pub fn write(&self, dir: &std::path::Path) -> Result<(), ManifestError> {
        let path = dir.join(Self::FILE);
        let text = serde_json::to_string_pretty(self).expect("a manifest serializes");
        crate::util::write_atomic(&path, text.as_bytes())
            .map_err(|source| ManifestError::Write { path, source })
    }

    /// Reads `dir/manifest.json`, applies `edit` and writes it back (what
    /// `--verify` and the ranking record there); `None` where there is no
    /// manifest, and nothing is written.
    pub fn update(
        dir: &std::path::Path,
        edit: impl FnOnce(&mut Manifest),
    ) -> Result<Option<Manifest>, ManifestError> {
        let Some(mut m) = Self::read(dir)? else {
            return Ok(None);
        };
        edit(&mut m);
        m.write(dir)?;
        Ok(Some(m))
    }
}

/// The ranking's record in the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RankingEntry {
    pub file: String,
    /// Rows of the ranking.
    pub rows: usize,
    /// Layouts (cells) re-evaluated in f64 on the CPU engine because the
    /// result came from the f32 GPU kernel and their objective lies within
    /// the kernel's tolerance of the top `rechecked_top` (`rank::recheck`);
    /// 0 for a CPU result.
    pub rechecked_f64: usize,
    pub rechecked_top: usize,
    /// A bounded search's work (`rank::search`); absent for an exhaustive
    /// ranking, whose rows are every cell.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<SearchStats>,
}

/// Work of a bounded search (`rank::search`) against the exhaustive ranking.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchStats {
    /// Layouts of the study.
    pub layouts: u64,
    /// Workspace points per layout.
    pub workspace_points: u64,
    /// Workspace points of the coarse pass.
    pub coarse_points: u64,
    /// Layouts evaluated at every workspace point.
    pub refined: u64,
    /// Layout × point evaluations done.
    pub evaluations: u64,
    /// Layout × point evaluations of the exhaustive ranking.
    pub exhaustive_evaluations: u64,
    pub seconds: f64,
    /// Where the coarse pass ran (`cpu`, `gpu`); the exact values are the
    /// CPU engine's.
    #[serde(default)]
    pub coarse_backend: String,
    /// Coarse layout × point evaluations the layout kernel answered (the
    /// rest of the coarse pass prepared each layout's own `G`;
    /// `taut_core::saturation::layout`); 0 on the GPU.
    #[serde(default)]
    pub coarse_kernel: u64,
    /// Layouts bounded from their mirror image instead of on the coarse
    /// grid (`[layouts] symmetry`; `crate::study::symmetry`).
    #[serde(default)]
    pub mirrored: u64,
}

impl SearchStats {
    /// Layout × point evaluations of the coarse pass (the layouts not
    /// bounded from their mirror image, at every coarse point).
    pub fn coarse_evaluations(&self) -> u64 {
        (self.layouts - self.mirrored) * self.coarse_points
    }
}
