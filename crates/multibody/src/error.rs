//! Errors of the CASPR reader.
//!
//! Every error that comes from a file's content carries a [`Location`]: the
//! file, the element (by its tag name) and the line and column at which that
//! element starts, so that its `Display` reads like
//! `models/arm_bodies.xml:12:9: <joint>: unknown joint type "R_Q"`.

use std::fmt;
use std::path::PathBuf;

/// Where in a model file an error was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file (as given to the reader, or the name given with the text).
    pub file: PathBuf,
    /// The tag name of the element at fault (`joint`, `force_min`, ...).
    pub element: String,
    /// 1-based line of the element's start tag.
    pub line: u32,
    /// 1-based column of the element's start tag.
    pub column: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: <{}>",
            self.file.display(),
            self.line,
            self.column,
            self.element
        )
    }
}

/// Everything that can go wrong while reading a CASPR model.
///
/// No input makes the reader panic: every defect of a file becomes one of
/// these variants.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A file could not be read.
    #[error("{}: cannot read file: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },

    /// A model folder or a cables file beside a bodies file was not found.
    #[error("{}: {message}", path.display())]
    NotFound {
        /// The folder or file looked at.
        path: PathBuf,
        /// What was missing.
        message: String,
    },

    /// The text is not well-formed XML (roxmltree's error and position).
    #[error("{}:{line}:{column}: malformed XML: {message}", file.display())]
    Xml {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
        /// roxmltree's description.
        message: String,
    },

    /// An element that must be there is missing (a child element or an attribute).
    #[error("{at}: missing {what}")]
    Missing {
        /// The element that lacks it.
        at: Box<Location>,
        /// What is missing, e.g. `child <mass>` or `attribute "type"`.
        what: String,
    },

    /// A link number that names no link: a `<parent><num>` or an
    /// attachment's `<link>`.
    #[error("{at}: link {link} does not exist (the model has links 1..={num_links}, 0 is the base){context}")]
    MissingLink {
        /// The `<num>` or `<link>` element.
        at: Box<Location>,
        /// The number written there.
        link: usize,
        /// How many links the bodies file defines.
        num_links: usize,
        /// Extra explanation (may be empty).
        context: String,
    },

    /// A `<joint type="...">` that CASPR does not define.
    #[error("{at}: unknown joint type \"{found}\" (known: {known})")]
    UnknownJointType {
        /// The `<joint>` element.
        at: Box<Location>,
        /// The type string found.
        found: String,
        /// The CASPR joint type names this reader knows.
        known: String,
    },

    /// A cable whose `force_min` exceeds its `force_max`.
    #[error("{at}: force_min {f_min} > force_max {f_max} for cable \"{cable}\"")]
    ForceRange {
        /// The cable's `<properties>` element.
        at: Box<Location>,
        /// The cable's name.
        cable: String,
        /// `force_min` read.
        f_min: f64,
        /// `force_max` read.
        f_max: f64,
    },

    /// A number that does not parse (or is NaN / not finite where a finite
    /// value is needed).
    #[error("{at}: malformed number \"{token}\" in \"{text}\"{why}")]
    BadNumber {
        /// The element holding the text or attribute.
        at: Box<Location>,
        /// The offending token.
        token: String,
        /// The whole text or attribute value.
        text: String,
        /// Extra explanation (may be empty).
        why: String,
    },

    /// A vector with the wrong number of entries.
    #[error("{at}: {what} has {found} value(s), expected {expected}")]
    WrongLength {
        /// The element holding the vector.
        at: Box<Location>,
        /// Which value (`<location>`, attribute "q_min", ...).
        what: String,
        /// Entries expected.
        expected: usize,
        /// Entries found.
        found: usize,
    },

    /// The cable set asked for (or named by `default_cable_set`) is not in
    /// the cables file.
    #[error("{at}: no cable set with id \"{id}\" (sets in the file: {available:?})")]
    UnknownCableSet {
        /// The `<cables>` root element.
        at: Box<Location>,
        /// The id asked for.
        id: String,
        /// The ids present.
        available: Vec<String>,
    },

    /// An element or attribute value that CASPR knows but that this crate
    /// does not model (springs, variable-stiffness cables, rotating pulleys,
    /// actuated joints, ...).
    #[error("{at}: not supported: {what}")]
    Unsupported {
        /// The element.
        at: Box<Location>,
        /// What it is and why it is refused.
        what: String,
    },

    /// Any other inconsistency (link numbers out of order, a parent numbered
    /// after its child, an unknown element, a zero axis, ...).
    #[error("{at}: {message}")]
    Invalid {
        /// The element.
        at: Box<Location>,
        /// What is wrong.
        message: String,
    },
}

impl ModelError {
    /// The place in a file this error points at, if it comes from a file's
    /// content (`None` for [`ModelError::Io`], [`ModelError::NotFound`] and
    /// [`ModelError::Xml`], which carry their file themselves).
    pub fn location(&self) -> Option<&Location> {
        match self {
            ModelError::Io { .. } | ModelError::NotFound { .. } | ModelError::Xml { .. } => None,
            ModelError::Missing { at, .. }
            | ModelError::MissingLink { at, .. }
            | ModelError::UnknownJointType { at, .. }
            | ModelError::ForceRange { at, .. }
            | ModelError::BadNumber { at, .. }
            | ModelError::WrongLength { at, .. }
            | ModelError::UnknownCableSet { at, .. }
            | ModelError::Unsupported { at, .. }
            | ModelError::Invalid { at, .. } => Some(at),
        }
    }
}
