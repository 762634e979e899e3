//! What a result holds, for figures: its axes ([`AxisView`]) and dense
//! fields ([`Schema`], from a manifest or from a study before it runs), and
//! how a metric is shown ([`Quantity`]). A request is checked against a
//! schema, never against the data ([`super::plan()`]).

use super::{FixValue, PlotError};
use taut_core::output::Manifest;
use taut_core::study::{Metric, Study};

/// One axis of a result, in the unit the study wrote it.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisView {
    pub name: String,
    pub unit: String,
    pub values: Vec<f64>,
    /// Names of the `network` axis values.
    pub labels: Option<Vec<String>>,
    /// The binding as written (`q.0`, `tau.1`, a parameter).
    pub bind: String,
    /// The study's display label (`label = "a / r"`).
    pub display: Option<String>,
}

impl AxisView {
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// How figures name the axis: the study's `label`, else from the
    /// binding (`q.0` → θ₁, `tau.1` → τ₂), else the name in Greek where it
    /// is one (`theta` → θ).
    pub fn display_name(&self) -> String {
        if let Some(l) = &self.display {
            return l.clone();
        }
        let sub = |k: &str| -> Option<String> {
            let k: usize = k.parse().ok()?;
            Some(
                (k + 1)
                    .to_string()
                    .chars()
                    .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
                    .collect(),
            )
        };
        if let Some(k) = self.bind.strip_prefix("q.").and_then(sub) {
            return format!("θ{k}");
        }
        if let Some(k) = self.bind.strip_prefix("tau.").and_then(sub) {
            return format!("τ{k}");
        }
        pretty_name(&self.name)
    }

    /// `θ₁ (°)`-style label for a figure axis.
    pub fn label(&self) -> String {
        let name = self.display_name();
        match pretty_unit(&self.unit) {
            "" => name,
            u => format!("{name} ({u})"),
        }
    }

    /// The text for value `i` (a label for the network axis).
    pub fn value_text(&self, i: usize) -> String {
        if let Some(l) = &self.labels {
            return l[i].clone();
        }
        let u = pretty_unit(&self.unit);
        let v = self.values[i];
        let s = if v == v.round() && v.abs() < 1e6 {
            format!("{v:.0}")
        } else {
            format!("{v:.4}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        };
        let name = self.display_name();
        match u {
            "" => format!("{name} = {s}"),
            "°" => format!("{name} = {s}°"),
            u => format!("{name} = {s} {u}"),
        }
    }

    /// Strictly increasing values (needed for a figure axis).
    pub fn is_increasing(&self) -> bool {
        self.values.windows(2).all(|w| w[0] < w[1])
    }

    /// Fractional index of `v` (piecewise linear in the values, which must increase).
    pub fn frac_index(&self, v: f64) -> f64 {
        let xs = &self.values;
        if xs.len() < 2 {
            return 0.0;
        }
        let k = xs.partition_point(|&x| x <= v).clamp(1, xs.len() - 1);
        let (a, b) = (xs[k - 1], xs[k]);
        (k - 1) as f64 + (v - a) / (b - a)
    }

    /// The value at fractional index `u` (inverse of [`Self::frac_index`]).
    pub fn at_frac(&self, u: f64) -> f64 {
        let xs = &self.values;
        if xs.len() < 2 {
            return xs[0];
        }
        let i = (u.floor().max(0.0) as usize).min(xs.len() - 2);
        xs[i] + (u - i as f64) * (xs[i + 1] - xs[i])
    }
}

/// Greek letters for the usual axis names.
pub fn pretty_name(name: &str) -> String {
    let greek = [
        ("theta", "θ"),
        ("tau", "τ"),
        ("phi", "φ"),
        ("alpha", "α"),
        ("beta", "β"),
        ("gamma", "γ"),
        ("psi", "ψ"),
        ("mu", "μ"),
    ];
    for (w, g) in greek {
        if name == w {
            return g.to_string();
        }
        if let Some(rest) = name.strip_prefix(w) {
            if rest.chars().all(|c| c.is_ascii_digit() || c == '_') {
                return format!("{g}{}", rest.trim_start_matches('_'));
            }
        }
    }
    name.to_string()
}

pub fn pretty_unit(unit: &str) -> &str {
    match unit {
        "deg" => "°",
        "Nm" => "N·m",
        u => u,
    }
}

/// How a metric is shown: symbol, display unit and the factor from the stored value.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    pub symbol: String,
    pub unit: String,
    pub scale: f64,
}

impl Quantity {
    pub fn of(field: &str) -> Quantity {
        match Metric::parse(field) {
            Ok(m) => {
                let shown = m.def().shown();
                Quantity {
                    symbol: shown.symbol.into(),
                    unit: shown.unit.into(),
                    scale: shown.scale,
                }
            }
            Err(_) => Quantity {
                symbol: field.into(),
                unit: String::new(),
                scale: 1.0,
            },
        }
    }

    /// `S∞ (%)`.
    pub fn label(&self) -> String {
        if self.unit.is_empty() {
            self.symbol.clone()
        } else {
            format!("{} ({})", self.symbol, self.unit)
        }
    }

    /// Whether levels default to 20, 60, 100 %.
    pub fn is_saturation(&self) -> bool {
        self.unit == "%"
    }
}

/// What a result holds: its axes and dense fields.
#[derive(Clone, Debug, PartialEq)]
pub struct Schema {
    pub title: String,
    pub axes: Vec<AxisView>,
    pub fields: Vec<String>,
}

impl Schema {
    pub fn of_manifest(m: &Manifest) -> Schema {
        Schema {
            title: m.title.clone(),
            axes: m
                .axes
                .iter()
                .map(|a| AxisView {
                    name: a.name.clone(),
                    unit: a.unit.clone(),
                    values: a.values.clone(),
                    labels: a.labels.clone(),
                    bind: a.bind.clone(),
                    display: a.label.clone(),
                })
                .collect(),
            fields: m.fields.iter().map(|f| f.name.clone()).collect(),
        }
    }

    /// The schema a study's result will have (to check `[[plot]]` before running).
    pub fn of_study(s: &Study) -> Schema {
        Schema {
            title: s.title.clone(),
            axes: s
                .axes
                .iter()
                .map(|a| AxisView {
                    name: a.name.clone(),
                    unit: a.unit.clone(),
                    values: a.values.clone(),
                    labels: (a.class == taut_core::study::AxisClass::Network)
                        .then(|| s.networks.iter().map(|n| n.name().to_string()).collect()),
                    bind: a.bind.clone(),
                    display: a.label.clone(),
                })
                .collect(),
            fields: s.fields.iter().map(|m| m.name().to_string()).collect(),
        }
    }

    pub(super) fn axis_names(&self) -> String {
        self.axes
            .iter()
            .map(|a| format!("{} ({} values)", a.name, a.len()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    pub fn axis(&self, name: &str) -> Result<usize, PlotError> {
        self.axes
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| {
                let hint =
                    taut_core::util::nearest(name, self.axes.iter().map(|a| a.name.as_str()))
                        .map(|n| format!("; did you mean `{n}`?"))
                        .unwrap_or_default();
                PlotError::Request(format!(
                    "no axis `{name}` in the result (axes: {}){hint}",
                    self.axis_names()
                ))
            })
    }

    pub fn field(&self, name: &str) -> Result<(), PlotError> {
        if self.fields.iter().any(|f| f == name) {
            return Ok(());
        }
        let hint = taut_core::util::nearest(name, self.fields.iter().map(String::as_str))
            .map(|n| format!("; did you mean `{n}`?"))
            .unwrap_or_default();
        let add = if Metric::parse(name).is_ok() {
            format!("; add \"{name}\" to the study's `metrics` (and `fields`) and run it again")
        } else {
            String::new()
        };
        Err(PlotError::Request(format!(
            "no field `{name}` in the result (fields: {}){hint}{add}",
            if self.fields.is_empty() {
                "none; the study wrote reductions only".to_string()
            } else {
                self.fields.join(", ")
            }
        )))
    }

    /// The index an axis is held at.
    pub(super) fn fix_index(&self, axis: usize, v: &FixValue) -> Result<usize, PlotError> {
        let a = &self.axes[axis];
        match v {
            FixValue::Index(k) if *k < a.len() => Ok(*k),
            FixValue::Index(k) => Err(PlotError::Request(format!(
                "axis `{}` has indices #0..#{}, not #{k}",
                a.name,
                a.len() - 1
            ))),
            FixValue::Label(s) => match &a.labels {
                Some(l) => l.iter().position(|x| x == s).ok_or_else(|| {
                    PlotError::Request(format!(
                        "axis `{}` has no value `{s}` (values: {})",
                        a.name,
                        l.join(", ")
                    ))
                }),
                None => Err(PlotError::Request(format!(
                    "axis `{}` takes a number in {} or #INDEX, not `{s}` (values {} … {})",
                    a.name,
                    if a.unit.is_empty() {
                        "its unit"
                    } else {
                        &a.unit
                    },
                    a.values[0],
                    a.values[a.len() - 1]
                ))),
            },
            FixValue::Value(x) => {
                let (lo, hi) = a
                    .values
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                        (l.min(v), h.max(v))
                    });
                let step = if a.len() > 1 {
                    (hi - lo) / (a.len() - 1) as f64
                } else {
                    0.0
                };
                if *x < lo - step / 2.0 - 1e-9 || *x > hi + step / 2.0 + 1e-9 {
                    return Err(PlotError::Request(format!(
                        "axis `{}` = {x} is outside its values [{lo}, {hi}] {}",
                        a.name, a.unit
                    )));
                }
                Ok((0..a.len())
                    .min_by(|&i, &j| (a.values[i] - x).abs().total_cmp(&(a.values[j] - x).abs()))
                    .expect("axes are not empty"))
            }
        }
    }
}
