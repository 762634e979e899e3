//! The study TOML file as written by a user: a serde shape with no meaning
//! attached yet. [`super::Study::from_file`] validates it.

use serde::{Deserialize, Serialize};

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub title: Option<String>,
    /// One network: a built-in name or a network TOML path (relative to the study file).
    pub network: Option<String>,
    /// Several networks on the same grid: an implicit first axis `network`.
    pub networks: Option<Vec<String>>,
    pub metrics: Vec<String>,
    /// Metrics written as dense `.npy` fields; default: all of `metrics`.
    /// `fields = []` keeps only the reductions (for sweeps too large to store).
    pub fields: Option<Vec<String>>,
    /// Yield force of every tendon (N), overriding the networks' own.
    #[serde(rename = "yield")]
    pub yield_force: Option<f64>,
    /// `"f32"` (default) or `"f64"` for the `.npy` fields.
    pub dtype: Option<String>,
    /// Points per chunk (the unit of sharding and resume); default from the grid size.
    pub chunk_points: Option<u64>,
    /// Configuration for coordinates no axis binds (radians, or strings like "60deg"); default 0.
    pub q: Option<Vec<AngleOrNumber>>,
    /// Torque for components no axis binds (N·m); default 0.
    pub tau: Option<Vec<f64>>,
    /// The required torque set `T` of `worst_case` and `alpha`, `lo ≤ τ ≤ hi`
    /// around the grid's torque.
    pub torque_box: Option<TorqueBoxFile>,
    #[serde(default)]
    pub axes: Vec<AxisFile>,
    #[serde(default)]
    pub reduce: Vec<ReduceFile>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(untagged)]
pub enum AngleOrNumber {
    Number(f64),
    Text(String),
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct TorqueBoxFile {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct AxisFile {
    pub name: String,
    pub bind: BindFile,
    pub range: Option<Vec<f64>>,
    pub steps: Option<i64>,
    pub values: Option<Vec<f64>>,
    pub unit: Option<String>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(untagged)]
pub enum BindFile {
    One(String),
    Many(Vec<BindTermFile>),
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct BindTermFile {
    pub param: String,
    #[serde(default = "one")]
    pub factor: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct ReduceFile {
    pub metric: String,
    pub over: Vec<String>,
    pub ops: Vec<String>,
}
