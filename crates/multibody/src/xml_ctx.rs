//! XML helpers of the CASPR reader: parsing, locations, numbers.

use crate::error::{Location, ModelError};
use nalgebra::Vector3;
use roxmltree::{Document, Node, ParsingOptions};
use std::path::Path;

pub(crate) type Result<T> = std::result::Result<T, ModelError>;

pub(crate) fn parse_doc<'a>(text: &'a str, file: &Path) -> Result<Document<'a>> {
    let opt = ParsingOptions {
        allow_dtd: true,
        nodes_limit: 10_000_000,
        ..ParsingOptions::default()
    };
    Document::parse_with_options(text, opt).map_err(|e| ModelError::Xml {
        file: file.to_path_buf(),
        line: e.pos().row,
        column: e.pos().col,
        message: e.to_string(),
    })
}

pub(crate) struct Ctx<'a, 'd> {
    pub(crate) file: &'a Path,
    pub(crate) doc: &'a Document<'d>,
}

impl<'d> Ctx<'_, 'd> {
    pub(crate) fn at(&self, node: Node) -> Box<Location> {
        let pos = self.doc.text_pos_at(node.range().start);
        Box::new(Location {
            file: self.file.to_path_buf(),
            element: node.tag_name().name().to_string(),
            line: pos.row,
            column: pos.col,
        })
    }

    pub(crate) fn invalid(&self, node: Node, message: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            at: self.at(node),
            message: message.into(),
        }
    }

    pub(crate) fn missing(&self, node: Node, what: impl Into<String>) -> ModelError {
        ModelError::Missing {
            at: self.at(node),
            what: what.into(),
        }
    }

    /// The element children, each checked against `allowed`.
    pub(crate) fn children<'n>(
        &self,
        node: Node<'n, 'd>,
        allowed: &[&str],
    ) -> Result<Vec<Node<'n, 'd>>> {
        let mut out = Vec::new();
        for c in node.children().filter(|c| c.is_element()) {
            let name = c.tag_name().name();
            if !allowed.contains(&name) {
                return Err(self.invalid(
                    c,
                    format!(
                        "unknown element <{name}> in <{}> (expected one of {allowed:?})",
                        node.tag_name().name()
                    ),
                ));
            }
            out.push(c);
        }
        Ok(out)
    }

    pub(crate) fn child<'n>(&self, node: Node<'n, 'd>, name: &str) -> Result<Node<'n, 'd>> {
        self.opt_child(node, name)
            .ok_or_else(|| self.missing(node, format!("child <{name}>")))
    }

    pub(crate) fn opt_child<'n>(&self, node: Node<'n, 'd>, name: &str) -> Option<Node<'n, 'd>> {
        node.children()
            .find(|c| c.is_element() && c.tag_name().name() == name)
    }

    pub(crate) fn attr<'n>(&self, node: Node<'n, 'd>, name: &str) -> Result<&'n str> {
        node.attribute(name)
            .ok_or_else(|| self.missing(node, format!("attribute \"{name}\"")))
    }

    /// Whitespace-separated numbers (CASPR splits on single spaces and uses
    /// `str2double`; NaN, which CASPR would produce for garbage, is refused).
    pub(crate) fn numbers(&self, node: Node, text: &str, allow_inf: bool) -> Result<Vec<f64>> {
        let mut out = Vec::new();
        for tok in text.split_whitespace() {
            let bad = |why: &str| ModelError::BadNumber {
                at: self.at(node),
                token: tok.to_string(),
                text: text.to_string(),
                why: why.to_string(),
            };
            let v: f64 = tok.parse().map_err(|_| bad(""))?;
            if v.is_nan() {
                return Err(bad(" (NaN)"));
            }
            if v.is_infinite() && !allow_inf {
                return Err(bad(" (must be finite)"));
            }
            out.push(v);
        }
        Ok(out)
    }

    pub(crate) fn vector(
        &self,
        node: Node,
        text: &str,
        what: &str,
        n: usize,
        inf: bool,
    ) -> Result<Vec<f64>> {
        let v = self.numbers(node, text, inf)?;
        if v.len() != n {
            return Err(ModelError::WrongLength {
                at: self.at(node),
                what: what.to_string(),
                expected: n,
                found: v.len(),
            });
        }
        Ok(v)
    }

    /// The text of element `name` under `node` as a 3-vector.
    pub(crate) fn vec3(&self, node: Node, name: &str) -> Result<Vector3<f64>> {
        let c = self.child(node, name)?;
        let v = self.vector(c, c.text().unwrap_or(""), &format!("<{name}>"), 3, false)?;
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    /// The text of element `name` under `node` as one number.
    pub(crate) fn scalar(&self, node: Node, name: &str, allow_inf: bool) -> Result<f64> {
        let c = self.child(node, name)?;
        let v = self.vector(
            c,
            c.text().unwrap_or(""),
            &format!("<{name}>"),
            1,
            allow_inf,
        )?;
        Ok(v[0])
    }

    /// A non-negative integer (link numbers).
    pub(crate) fn index(&self, node: Node, text: &str) -> Result<usize> {
        let t = text.trim();
        let bad = |why: &str| ModelError::BadNumber {
            at: self.at(node),
            token: t.to_string(),
            text: text.to_string(),
            why: why.to_string(),
        };
        if let Ok(v) = t.parse::<usize>() {
            return Ok(v);
        }
        // CASPR's str2double also takes "1.0"; accept integral values.
        match t.parse::<f64>() {
            Ok(v) if v >= 0.0 && v.fract() == 0.0 && v < 1e9 => Ok(v as usize),
            _ => Err(bad(" (expected a link number)")),
        }
    }
}
