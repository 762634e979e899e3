//! What a number of the model is ([`Kind`]: an angle, a length, a force, a
//! torque, a mass or a plain number) and the units a user may write it in
//! ([`Unit`]). Every coordinate, generalized force and parameter of a
//! network has a kind ([`super::AnyNetwork::coordinate_kind`],
//! [`super::AnyNetwork::force_kind`], [`super::params::Param::kind`]);
//! a unit written anywhere — `--q 30deg`, a study axis's `unit`, a study's
//! `q` — is checked against it ([`check_unit`], [`parse_quantity`]), so a
//! free bar's `x` in metres never takes degrees and a torque axis never
//! takes metres. Internal values are SI: rad, m, N, N·m, kg.

use std::fmt;

/// What a number of the model is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// rad (a revolute coordinate, a bar's elevation or azimuth, a turn).
    Angle,
    /// m (a prismatic coordinate, a free bar's x, y, z, a bar length, a node position, a radius).
    Length,
    /// N (a yield force, the generalized force of a length coordinate).
    Force,
    /// N·m (the generalized force of an angle coordinate).
    Torque,
    /// kg.
    Mass,
    /// A plain number (a fraction along a bar).
    Plain,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Angle => "an angle",
            Kind::Length => "a length",
            Kind::Force => "a force",
            Kind::Torque => "a torque",
            Kind::Mass => "a mass",
            Kind::Plain => "a plain number",
        }
    }

    /// The units a value of this kind may be written in (none for a plain number).
    pub fn units(self) -> &'static [&'static str] {
        match self {
            Kind::Angle => &["deg", "rad"],
            Kind::Length => &["m"],
            Kind::Force => &["N"],
            Kind::Torque => &["Nm"],
            Kind::Mass => &["kg"],
            Kind::Plain => &[],
        }
    }

    /// The internal (SI) unit, `""` for a plain number.
    pub fn si(self) -> &'static str {
        self.units().last().copied().unwrap_or("")
    }

    /// The generalized force conjugate to a coordinate of this kind.
    pub fn conjugate_force(self) -> Kind {
        match self {
            Kind::Length => Kind::Force,
            _ => Kind::Torque,
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A unit taut reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    Deg,
    Rad,
    M,
    N,
    Nm,
    Kg,
}

/// Every unit, as written.
pub const UNITS: [(&str, Unit); 6] = [
    ("deg", Unit::Deg),
    ("rad", Unit::Rad),
    ("m", Unit::M),
    ("N", Unit::N),
    ("Nm", Unit::Nm),
    ("kg", Unit::Kg),
];

impl Unit {
    /// `deg`, `rad`, `m`, `N`, `Nm`, `kg`; `None` for anything else.
    pub fn parse(s: &str) -> Option<Unit> {
        UNITS.iter().find(|(w, _)| *w == s).map(|(_, u)| *u)
    }

    pub fn kind(self) -> Kind {
        match self {
            Unit::Deg | Unit::Rad => Kind::Angle,
            Unit::M => Kind::Length,
            Unit::N => Kind::Force,
            Unit::Nm => Kind::Torque,
            Unit::Kg => Kind::Mass,
        }
    }

    /// The factor to the internal unit.
    pub fn factor(self) -> f64 {
        match self {
            Unit::Deg => std::f64::consts::PI / 180.0,
            _ => 1.0,
        }
    }
}

fn unit_list() -> String {
    UNITS.iter().map(|(w, _)| *w).collect::<Vec<_>>().join(", ")
}

/// The unit `unit` (`""`: none, the value is in internal units) for a value
/// of `kind`; `Err` says what fits. Returns the factor to internal units.
pub fn check_unit(unit: &str, kind: Kind) -> Result<f64, String> {
    if unit.is_empty() {
        return Ok(1.0);
    }
    let u = Unit::parse(unit)
        .ok_or_else(|| format!("unknown unit `{unit}` ({}, or none)", unit_list()))?;
    if u.kind() != kind {
        return Err(match kind.units() {
            [] => format!(
                "`{unit}` is {}, and this is {kind} (give no unit)",
                u.kind()
            ),
            units => format!(
                "`{unit}` is {}, and this is {kind} ({} or no unit)",
                u.kind(),
                units.join(", ")
            ),
        });
    }
    Ok(u.factor())
}

/// `text` split into its number and its unit suffix, if it ends in one of
/// [`UNITS`] (`30deg` → `("30", deg)`; `1e5`, `inf` and `3furlong` have none:
/// the number parser then sees the whole text).
pub fn split_unit(text: &str) -> (&str, Option<(&'static str, Unit)>) {
    let s = text.trim();
    let split = s
        .char_indices()
        .rev()
        .take_while(|(_, c)| c.is_ascii_alphabetic())
        .last()
        .map_or(s.len(), |(i, _)| i);
    match UNITS.iter().find(|(w, _)| *w == &s[split..]) {
        Some(&(w, u)) => (s[..split].trim(), Some((w, u))),
        None => (s, None),
    }
}

/// Parses a value of `kind` written as a number with an optional unit
/// suffix (`30deg`, `1.2rad`, `0.5m`, `40N`, `2Nm`, `3kg`); a bare number
/// is in the internal unit. The number passes the input guard
/// ([`crate::numeric::signed`]).
pub fn parse_quantity(text: &str, kind: Kind) -> Result<f64, String> {
    let s = text.trim();
    let (num, unit) = split_unit(s);
    let unit = unit.map_or("", |(w, _)| w);
    let example = match kind.units() {
        [] => "a plain number".to_string(),
        u => format!(
            "a number with an optional unit: {}",
            u.iter()
                .map(|u| format!("1.5{u}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not {kind} ({example})"))?;
    let f = check_unit(unit, kind).map_err(|e| format!("`{s}`: {e}"))?;
    crate::numeric::signed(format_args!("`{s}`"), v).map_err(|e| e.to_string())?;
    Ok(v * f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantities_parse_by_kind() {
        let d = std::f64::consts::PI / 180.0;
        assert_eq!(parse_quantity("30deg", Kind::Angle).unwrap(), 30.0 * d);
        assert_eq!(parse_quantity(" 1.5 rad", Kind::Angle).unwrap(), 1.5);
        assert_eq!(parse_quantity("0.25", Kind::Length).unwrap(), 0.25);
        assert_eq!(parse_quantity("0.25m", Kind::Length).unwrap(), 0.25);
        assert_eq!(parse_quantity("-2e1Nm", Kind::Torque).unwrap(), -20.0);
        assert_eq!(parse_quantity("1e5", Kind::Force).unwrap(), 1e5);
        assert!(parse_quantity("30deg", Kind::Length)
            .unwrap_err()
            .contains("is an angle, and this is a length"));
        assert!(parse_quantity("3N", Kind::Torque).is_err());
        assert!(parse_quantity("3m", Kind::Angle).is_err());
        assert!(parse_quantity("3furlong", Kind::Length).is_err());
        assert!(parse_quantity("nan", Kind::Length).is_err());
        assert!(parse_quantity("1e300", Kind::Length).is_err());
        assert!(parse_quantity("deg", Kind::Angle).is_err());
    }

    #[test]
    fn units_fit_their_kinds_only() {
        for (w, u) in UNITS {
            for k in [
                Kind::Angle,
                Kind::Length,
                Kind::Force,
                Kind::Torque,
                Kind::Mass,
                Kind::Plain,
            ] {
                assert_eq!(check_unit(w, k).is_ok(), u.kind() == k, "{w} for {k}");
                assert!(check_unit("", k).is_ok());
            }
        }
        assert!(check_unit("furlong", Kind::Length)
            .unwrap_err()
            .contains("unknown unit"));
    }
}
