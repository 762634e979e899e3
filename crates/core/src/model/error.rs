//! What is wrong with a network, a configuration or a parameter name, as a
//! value a caller can match on; the Display of each variant is the message
//! the command line prints (it names the item and says what to fix).

use crate::numeric::NumberError;

/// A network, a configuration or a parameter name the model cannot take.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The network has no bars; `planar` adds how to give one.
    #[error("the network has no bars{}", if *planar { " (at least one chain with one bar is needed)" } else { "" })]
    NoBars { planar: bool },
    /// The network has no tendons.
    #[error("the network has no tendons")]
    NoTendons,
    /// One item of the network (`bar `b``, `node `n``, `tendon `t``) refers
    /// to something that does not exist or is degenerate (zero length).
    #[error("{item}: {problem}")]
    InvalidItem { item: String, problem: String },
    /// A number outside the range taut accepts, named by its item and field.
    #[error(transparent)]
    Number(#[from] NumberError),
    /// A configuration `q` with the wrong number of coordinates.
    #[error("configuration has {got} entries, network `{network}` has {want} coordinates")]
    ConfigurationLength {
        network: String,
        got: usize,
        want: usize,
    },
    /// The home pose of a 3-D network is not a valid configuration.
    #[error("home pose: {0}")]
    HomePose(Box<ModelError>),
    /// A 3-D or multibody network given to `what`, which takes planar networks only.
    #[error("`{network}` is a {kind} network; {what} takes planar networks only")]
    NotPlanar {
        network: String,
        kind: &'static str,
        what: String,
    },
    /// A CASPR model that cannot be read (the message names the file, the
    /// element and the line) or a multibody network a command cannot take.
    #[error("{0}")]
    Bodies(String),
    /// A gravity vector with the wrong number of components for the network.
    #[error("gravity has {got} components; a {kind} network takes {want} (m/s²)")]
    GravityLength {
        kind: &'static str,
        got: usize,
        want: usize,
    },
    /// A gravity vector with a non-finite component.
    #[error("gravity must be finite, got {0:?}")]
    GravityNotFinite(Vec<f64>),
    /// A 3-D network without a home pose, which writing it as TOML needs.
    #[error("`{0}` has no home pose to write its bars' ends from")]
    NoHomePose(String),
    /// A parameter path that names nothing in the network, with the nearest
    /// valid name when there is one.
    #[error("unknown parameter `{path}` for network `{network}`{}", suggestion.as_ref().map(|s| format!("; did you mean `{s}`?")).unwrap_or_default())]
    UnknownParameter {
        path: String,
        network: String,
        suggestion: Option<String>,
    },
}

impl ModelError {
    /// [`ModelError::InvalidItem`].
    pub(crate) fn item(item: impl std::fmt::Display, problem: impl Into<String>) -> Self {
        ModelError::InvalidItem {
            item: item.to_string(),
            problem: problem.into(),
        }
    }
}

/// Checks a name of the network (its own, a chain's, bar's, node's or
/// tendon's): names go into CSV cells, generated TOML and scripts' comments,
/// so a name holds no control character or line separator (a newline would
/// start a line of its choosing there), no `,` and no `"`.
pub fn check_name(what: &str, name: &str) -> Result<(), ModelError> {
    match name
        .chars()
        .find(|&c| c.is_control() || matches!(c, '\u{2028}' | '\u{2029}' | ',' | '"'))
    {
        None => Ok(()),
        Some(c) => Err(ModelError::item(
            format_args!("{what} {:?}", name),
            format!(
                "a name may not hold {} (no control characters, commas or double quotes)",
                c.escape_debug()
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_read_as_before() {
        assert_eq!(
            ModelError::NoBars { planar: true }.to_string(),
            "the network has no bars (at least one chain with one bar is needed)"
        );
        assert_eq!(
            ModelError::NoBars { planar: false }.to_string(),
            "the network has no bars"
        );
        assert_eq!(
            ModelError::item("tendon `t`", "node does not exist").to_string(),
            "tendon `t`: node does not exist"
        );
        let q = ModelError::ConfigurationLength {
            network: "arm".into(),
            got: 2,
            want: 3,
        };
        assert_eq!(
            ModelError::HomePose(Box::new(q)).to_string(),
            "home pose: configuration has 2 entries, network `arm` has 3 coordinates"
        );
        let unknown = |suggestion: Option<&str>| ModelError::UnknownParameter {
            path: "bar.x.lenght".into(),
            network: "arm".into(),
            suggestion: suggestion.map(String::from),
        };
        assert_eq!(
            unknown(Some("bar.x.length")).to_string(),
            "unknown parameter `bar.x.lenght` for network `arm`; did you mean `bar.x.length`?"
        );
        assert_eq!(
            unknown(None).to_string(),
            "unknown parameter `bar.x.lenght` for network `arm`"
        );
    }
}
