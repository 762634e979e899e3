//! What `taut verify` found, point by point and file by file: the report it
//! prints (or writes as JSON) and the manifest's `verify` section
//! (`taut run --verify N`). The types live here, beside the manifest that
//! holds them; the verification itself fills them in.

use serde::{Deserialize, Serialize};

/// JSON has no infinities: a non-finite error (e.g. a stored `inf` against a
/// finite reference) is written as the string `"inf"` (or `"-inf"`, `"nan"`),
/// so a manifest with a `verify` section always reads back.
mod lenient_f64 {
    use serde::{Deserialize, Deserializer, Serializer};

    #[derive(Deserialize)]
    #[serde(untagged)]
    pub(super) enum Num {
        Num(f64),
        Text(String),
    }

    impl Num {
        pub(super) fn value<E: serde::de::Error>(self) -> Result<f64, E> {
            match self {
                Num::Num(v) => Ok(v),
                Num::Text(t) => t.parse().map_err(E::custom),
            }
        }
    }

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_str(&v.to_string())
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Num::deserialize(d)?.value()
    }
}

mod lenient_opt_f64 {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => super::lenient_f64::serialize(v, s),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<super::lenient_f64::Num>::deserialize(d)?
            .map(|n| n.value())
            .transpose()
    }
}

/// One axis coordinate of a point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Coord {
    pub axis: String,
    pub index: usize,
    /// The value in the axis unit, or the network name.
    pub value: String,
    pub unit: String,
}

/// A point where a field was compared.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointReport {
    /// C-order index over the axes.
    pub flat: u64,
    pub coords: Vec<Coord>,
    /// The stored value (`infeasible` for NaN).
    pub stored: String,
    pub reference: String,
    /// `|stored − reference|`; `None` for a mask disagreement.
    #[serde(with = "lenient_opt_f64")]
    pub error: Option<f64>,
    #[serde(with = "lenient_opt_f64")]
    pub tolerance: Option<f64>,
}

impl PointReport {
    pub fn place(&self) -> String {
        let c: Vec<String> = self
            .coords
            .iter()
            .map(|c| {
                if c.unit.is_empty() {
                    format!("{} = {}", c.axis, c.value)
                } else {
                    format!("{} = {} {}", c.axis, c.value, c.unit)
                }
            })
            .collect();
        format!("point {} ({})", self.flat, c.join(", "))
    }
}

/// The check of one field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FieldReport {
    pub field: String,
    pub file: String,
    /// How the reference is computed, or why the field is not checked.
    pub method: String,
    pub checkable: bool,
    pub tolerance: String,
    /// Points sampled for this field.
    pub points: u64,
    /// Points where stored and reference values were compared (both numeric).
    pub compared: u64,
    /// Points infeasible in both (agreement of the mask).
    pub both_infeasible: u64,
    /// Points the LP could not solve: not verified.
    pub unverified: u64,
    /// Points not compared for a stated reason (e.g. ill-conditioned ratio).
    pub skipped: u64,
    pub mask_disagreements: u64,
    /// Points whose error exceeds the tolerance.
    pub over_tolerance: u64,
    #[serde(with = "lenient_f64")]
    pub max_abs_error: f64,
    /// Largest `|stored − ref| / max(scale, |ref|)`.
    #[serde(with = "lenient_f64")]
    pub max_rel_error: f64,
    /// Largest `error / tolerance` (≤ 1 passes).
    #[serde(with = "lenient_f64")]
    pub max_error_over_tolerance: f64,
    /// The point with the largest error relative to its tolerance (a mask
    /// disagreement first).
    pub worst: Option<PointReport>,
    /// Up to 10 failing points (mask disagreements and errors over tolerance).
    pub failures: Vec<PointReport>,
    /// Up to 5 points the LP could not solve, with Clarabel's status.
    pub unverified_points: Vec<String>,
    pub passed: bool,
}

impl FieldReport {
    /// A report with its description and no point counted yet.
    pub(crate) fn new(
        field: String,
        file: String,
        method: String,
        checkable: bool,
        tolerance: String,
    ) -> Self {
        FieldReport {
            field,
            file,
            method,
            checkable,
            tolerance,
            points: 0,
            compared: 0,
            both_infeasible: 0,
            unverified: 0,
            skipped: 0,
            mask_disagreements: 0,
            over_tolerance: 0,
            max_abs_error: 0.0,
            max_rel_error: 0.0,
            max_error_over_tolerance: 0.0,
            worst: None,
            failures: Vec::new(),
            unverified_points: Vec::new(),
            passed: true,
        }
    }
}

/// What `taut verify` found; also the manifest's `verify` section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerifyReport {
    pub dir: String,
    pub backend: String,
    /// `None`: every point.
    pub samples: Option<u64>,
    pub seed: u64,
    pub points_total: u64,
    pub points_checked: u64,
    pub seconds: f64,
    pub fields: Vec<FieldReport>,
    /// The reduction CSVs, against the journal and the fields.
    #[serde(default)]
    pub reductions: Vec<ReductionReport>,
    /// No field has an error over tolerance or a mask disagreement.
    pub passed: bool,
    /// Every sampled point of every checkable field was verified (no LP failures).
    pub complete: bool,
}

impl VerifyReport {
    /// Exit status of `taut verify`: 0 passed and complete, 1 a disagreement,
    /// 3 no disagreement but some points unverified.
    pub fn exit_code(&self) -> u8 {
        if !self.passed {
            1
        } else if !self.complete {
            3
        } else {
            0
        }
    }

    /// The human-readable report.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let which = match self.samples {
            None => "every point".to_string(),
            Some(_) => format!("{} random points (seed {})", self.points_checked, self.seed),
        };
        s.push_str(&format!(
            "verify {}: {} of {} points, backend `{}`, {:.2} s\n",
            self.dir, which, self.points_total, self.backend, self.seconds
        ));
        for f in &self.fields {
            s.push_str(&format!("\n{} ({})\n", f.field, f.file));
            s.push_str(&format!("  reference  {}\n", f.method));
            if !f.checkable {
                s.push_str("  NOT CHECKED (not checkable by LP)\n");
                continue;
            }
            s.push_str(&format!("  tolerance  {}\n", f.tolerance));
            s.push_str(&format!(
                "  points     {} checked: {} compared, {} infeasible in both, {} unverified (LP failed), {} skipped\n",
                f.points, f.compared, f.both_infeasible, f.unverified, f.skipped
            ));
            s.push_str(&format!(
                "  errors     largest abs {:.3e}, largest rel {:.3e}, largest error/tolerance {:.2e}; {} over tolerance, {} infeasible-mask disagreements\n",
                f.max_abs_error, f.max_rel_error, f.max_error_over_tolerance, f.over_tolerance, f.mask_disagreements
            ));
            if let Some(w) = &f.worst {
                s.push_str(&format!(
                    "  worst      {}: stored {}, reference {}{}\n",
                    w.place(),
                    w.stored,
                    w.reference,
                    match (w.error, w.tolerance) {
                        (Some(e), Some(t)) => format!(", error {e:.3e} (tolerance {t:.3e})"),
                        _ => ", infeasible-mask disagreement".into(),
                    }
                ));
            }
            for p in f.failures.iter().filter(|p| Some(*p) != f.worst.as_ref()) {
                s.push_str(&format!(
                    "  FAILED     {}: stored {}, reference {}\n",
                    p.place(),
                    p.stored,
                    p.reference
                ));
            }
            for u in &f.unverified_points {
                s.push_str(&format!("  UNVERIFIED {u}\n"));
            }
            s.push_str(&format!(
                "  {}\n",
                if !f.passed {
                    "FAIL"
                } else if f.unverified > 0 {
                    "OK where verified (some points unverified)"
                } else {
                    "OK"
                }
            ));
        }
        for r in &self.reductions {
            s.push_str(&format!(
                "\n{} ({} over {}): {} cells; {}; {}\n",
                r.file,
                r.metric,
                r.over.join(", "),
                r.cells,
                if r.matches_journal {
                    "equals the journal's fold"
                } else {
                    "DIFFERS from the journal's fold"
                },
                if r.recomputed_from_field {
                    format!(
                        "recomputed from the field: cells that disagree: {}",
                        r.disagreements
                    )
                } else {
                    "no dense field to recompute it from".into()
                }
            ));
            if let Some(p) = &r.first_problem {
                s.push_str(&format!("  FAIL {p}\n"));
            }
        }
        s.push_str(&format!(
            "\nverify: {}\n",
            if !self.passed {
                let bad: Vec<&str> = self
                    .fields
                    .iter()
                    .filter(|f| !f.passed)
                    .map(|f| f.field.as_str())
                    .chain(self.reductions.iter().filter(|r| !r.passed).map(|r| r.file.as_str()))
                    .collect();
                format!(
                    "FAIL: values out of tolerance, mask disagreements or reductions that differ in {}",
                    bad.join(", ")
                )
            } else if !self.complete {
                "INCOMPLETE: no disagreement, but some points are unverified (the LP could not solve them, or a field is not checkable) (exit 3)"
                    .into()
            } else {
                "PASS: every checked value is within tolerance".into()
            }
        ));
        s
    }
}

/// The check of one reduction CSV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReductionReport {
    pub file: String,
    pub metric: String,
    pub over: Vec<String>,
    pub cells: u64,
    /// The CSV is byte-identical to the one regenerated from the journal.
    pub matches_journal: bool,
    /// The reduction was recomputed from the stored field (`false`: the
    /// metric has no dense field, so only the journal check applies).
    pub recomputed_from_field: bool,
    /// Cells whose recomputed values disagree beyond the tolerance.
    pub disagreements: u64,
    /// The first problem found, in words.
    pub first_problem: Option<String>,
    pub passed: bool,
}
