//! The metric registry: what a study can compute at each grid point, one
//! file per metric behind [`MetricDef`] (as Clarabel.rs keeps one file per
//! cone), each with its WGSL twin beside it in `shaders/metrics/NAME.wgsl`.
//!
//! A metric's file declares everything the rest of taut reads about it:
//! its name and one-line summary, how a figure shows it, when a value
//! counts as unsaturated (the reductions' `feasible_fraction`), what it
//! needs (the `S∞`/`S₂` lines, the torque box), its f64 evaluation along a
//! torque line (the CPU engine, the reference every backend is compared
//! with), its independent reference (`taut verify`) and its tolerance rule,
//! and its WGSL twin (the GPU engine; none: `auto` runs the study on the
//! CPU). The engine, the GPU encoder, plots, verify and the explorer read
//! the registry; none of them names a metric, except where a consumer
//! wants a particular one (the ranking's columns).
//!
//! Adding a metric (docs/ARCHITECTURE.md, "Adding a metric"): its file
//! here with its line in [`registry!`] below, its WGSL twin, a test.

mod alpha;
mod alpha_box;
mod bound_ls;
pub mod line;
mod ls_spread;
mod margin;
mod ratio;
pub mod reference;
mod s_inf;
mod s_ls;
mod worst_case;

pub use line::{BoxRef, Line};
pub use ratio::RATIO_MIN_S_INF;
pub use reference::{Ref, RefPoint};

/// One metric: its declaration. Implemented by a unit struct per file.
pub trait MetricDef: Sync {
    /// The name studies, files and the command line use (`s_inf`).
    fn name(&self) -> &'static str;
    /// What it is, in one line (the metric list of docs/guide/studies.md).
    fn summary(&self) -> &'static str;
    /// How a figure shows it: symbol, unit and the factor from the stored value.
    fn shown(&self) -> Shown;
    /// When a value counts as unsaturated (`feasible_fraction`); NaN never does.
    fn feasible_rule(&self) -> FeasibleRule;
    /// What its evaluation reads besides the point's geometry and torque.
    fn needs(&self) -> Needs {
        Needs::default()
    }
    /// Its f64 values along a torque line into `out` (one per point of
    /// `line`); the engine writes NaN over the points outside `range(G)`
    /// afterwards.
    fn eval_line(&self, line: &Line, out: &mut [f64]);
    /// Its independent reference at one point (`taut verify`), computed
    /// without the facet enumeration the engine evaluates.
    fn reference(&self, point: &RefPoint) -> Ref;
    /// How [`MetricDef::reference`] is computed, for the verify report
    /// (`nverts`: the torque box's vertex count).
    fn reference_method(&self, nverts: usize) -> String;
    /// How its tolerance is scaled.
    fn tolerance(&self) -> TolRule {
        TolRule::Unit
    }
    /// Its WGSL twin (`shaders/metrics/NAME.wgsl`: `fn metric_NAME(pt:
    /// PointValues) -> f32`), or `None` when the GPU kernel cannot compute
    /// it (a study that asks for it then runs on the CPU).
    fn wgsl(&self) -> Option<&'static str>;
}

/// How a figure shows a metric: `symbol (unit)`, the stored value times `scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shown {
    pub symbol: &'static str,
    pub unit: &'static str,
    pub scale: f64,
}

impl Shown {
    /// A saturation-like number shown in percent.
    pub const fn percent(symbol: &'static str) -> Shown {
        Shown {
            symbol,
            unit: "%",
            scale: 100.0,
        }
    }

    /// A number shown as stored, in `unit` (`""`: none).
    pub const fn plain(symbol: &'static str, unit: &'static str) -> Shown {
        Shown {
            symbol,
            unit,
            scale: 1.0,
        }
    }
}

/// What a metric's evaluation reads besides the point's geometry and torque.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Needs {
    /// The `S∞` line ([`Line::s_inf`]; on the GPU always there).
    pub s_inf: bool,
    /// The `S₂` line ([`Line::s_ls`]; on the GPU the least-squares loop).
    pub s_ls: bool,
    /// The study's torque box (a study asking for the metric must have
    /// one; on the GPU the facet rows carry its terms).
    pub torque_box: bool,
    /// GPU only: the extremes of `D t₂ − e` (the least-squares loop).
    pub ls_rows: bool,
    /// GPU only: `‖τ‖∞` of the point's torque.
    pub tau_norm: bool,
}

/// How `taut verify` scales a metric's tolerance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TolRule {
    /// Dimensionless: scale 1.
    Unit,
    /// In newtons: scale `min f_y / 2` (the margin).
    HalfMinYield,
    /// A quotient of `S₂` by `S∞`: the tolerance is propagated from both
    /// (the LP `S∞` is computed with it).
    RatioOfSInf,
}

/// When a metric's value counts as unsaturated: `S < 1` for the saturations,
/// `μ > 0`, `α* ≥ 1` (sustains the whole box). NaN (infeasible) never does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeasibleRule {
    BelowOne,
    Positive,
    AtLeastOne,
    /// Not a saturation: `feasible_fraction` of it is refused.
    Never,
}

impl FeasibleRule {
    #[inline(always)]
    /// WGSL twin: `feasible` in `shaders/reduce.wgsl` (codes `encode::rule_code`).
    pub fn test(self, v: f64) -> bool {
        match self {
            FeasibleRule::BelowOne => v < 1.0,
            FeasibleRule::Positive => v > 0.0,
            FeasibleRule::AtLeastOne => v >= 1.0,
            FeasibleRule::Never => false,
        }
    }
}

/// A metric: an index into the registry (copied freely, compared, hashed;
/// written as its name).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Metric(u8);

/// The registry: each metric's constant on [`Metric`] and its declaration,
/// in the order listings use (and the GPU's metric codes: the position).
macro_rules! registry {
    ($($konst:ident => $def:expr),* $(,)?) => {
        #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
        #[repr(u8)]
        enum Id { $($konst),* }
        impl Metric {
            $(pub const $konst: Metric = Metric(Id::$konst as u8);)*
        }
        static REGISTRY: &[&dyn MetricDef] = &[$(&$def),*];
    };
}

registry! {
    S_INF => s_inf::SInf,
    S_LS => s_ls::SLs,
    RATIO => ratio::Ratio,
    MARGIN => margin::Margin,
    WORST_CASE => worst_case::WorstCase,
    ALPHA => alpha::Alpha,
    ALPHA_BOX => alpha_box::AlphaBox,
    BOUND_LS => bound_ls::BoundLs,
    LS_SPREAD => ls_spread::LsSpread,
}

impl Metric {
    /// Every metric, in registry order.
    pub fn all() -> impl ExactSizeIterator<Item = Metric> + Clone {
        (0..REGISTRY.len() as u8).map(Metric)
    }

    /// Its declaration.
    pub fn def(self) -> &'static dyn MetricDef {
        REGISTRY[self.0 as usize]
    }

    /// Its position in the registry (its GPU code).
    pub fn index(self) -> usize {
        self.0 as usize
    }

    pub fn name(self) -> &'static str {
        self.def().name()
    }

    pub fn parse(s: &str) -> Result<Metric, String> {
        Metric::all().find(|m| m.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Metric::all().map(|m| m.name()).collect();
            let hint = crate::util::nearest(s, names.iter().copied())
                .map(|n| format!("; did you mean `{n}`?"))
                .unwrap_or_default();
            format!("unknown metric `{s}` (metrics: {}){hint}", names.join(", "))
        })
    }

    /// Whether a value counts as "unsaturated" for `feasible_fraction`.
    #[inline]
    pub fn is_feasible(self, v: f64) -> bool {
        self.feasible_rule().test(v)
    }

    #[inline]
    pub fn feasible_rule(self) -> FeasibleRule {
        self.def().feasible_rule()
    }

    pub fn needs(self) -> Needs {
        self.def().needs()
    }
}

impl std::fmt::Debug for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Metric {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Metric {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Metric, D::Error> {
        let s = String::deserialize(d)?;
        Metric::parse(&s).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_registry_is_consistent() {
        let names: Vec<&str> = Metric::all().map(|m| m.name()).collect();
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "names are unique: {names:?}");
        for m in Metric::all() {
            assert_eq!(Metric::parse(m.name()), Ok(m));
            // the WGSL twin is the function `metric_NAME`
            if let Some(w) = m.def().wgsl() {
                assert!(w.contains(&format!("fn metric_{}(", m.name())), "{m}");
            }
        }
        assert_eq!(Metric::S_INF.name(), "s_inf");
        assert_eq!(Metric::LS_SPREAD.name(), "ls_spread");
        assert!(Metric::parse("s_infx")
            .unwrap_err()
            .contains("did you mean `s_inf`"));
    }

    #[test]
    fn a_metric_is_written_as_its_name() {
        let j = serde_json::to_string(&Metric::ALPHA_BOX).unwrap();
        assert_eq!(j, "\"alpha_box\"");
        assert_eq!(
            serde_json::from_str::<Metric>(&j).unwrap(),
            Metric::ALPHA_BOX
        );
        assert!(serde_json::from_str::<Metric>("\"nope\"").is_err());
    }
}
