//! A result directory read for figures ([`ResultSet`]): its manifest and
//! `.npy` fields, sliced into 2-D grids ([`Grid2`]) and 1-D lines in axis
//! units.
//!
//! Fields are C-ordered in the manifest's axis order (last axis fastest), NaN
//! where a point is infeasible.

use super::plan::{plan, Slice};
use super::schema::{AxisView, Schema};
use super::{Fix, PlotError, PlotRequest};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use taut_core::output::{Manifest, ManifestError};

/// A 2-D slice in axis units: `z[iy · nx + ix]`, NaN where infeasible.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid2 {
    pub x: AxisView,
    pub y: AxisView,
    pub z: Vec<f64>,
}

impl Grid2 {
    pub fn nx(&self) -> usize {
        self.x.len()
    }

    pub fn ny(&self) -> usize {
        self.y.len()
    }

    pub fn at(&self, ix: usize, iy: usize) -> f64 {
        self.z[iy * self.nx() + ix]
    }

    /// Bilinear interpolation at axis coordinates; NaN if a corner is NaN.
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        let (u, v) = (self.x.frac_index(x), self.y.frac_index(y));
        let i = (u.floor().max(0.0) as usize).min(self.nx().saturating_sub(2));
        let j = (v.floor().max(0.0) as usize).min(self.ny().saturating_sub(2));
        let (s, t) = (
            (u - i as f64).clamp(0.0, 1.0),
            (v - j as f64).clamp(0.0, 1.0),
        );
        let i1 = (i + 1).min(self.nx() - 1);
        let j1 = (j + 1).min(self.ny() - 1);
        let a = self.at(i, j) * (1.0 - s) + self.at(i1, j) * s;
        let b = self.at(i, j1) * (1.0 - s) + self.at(i1, j1) * s;
        a * (1.0 - t) + b * t
    }
}

/// A result directory, its manifest and the fields read so far.
pub struct ResultSet {
    pub dir: PathBuf,
    pub manifest: Manifest,
    pub schema: Schema,
    cache: std::cell::RefCell<HashMap<String, Rc<Vec<f64>>>>,
}

impl ResultSet {
    pub fn open(dir: &Path) -> Result<ResultSet, PlotError> {
        let missing = |why: String| {
            PlotError::Result {
            path: dir.display().to_string(),
            message: format!(
                "{why}; is this a finished `taut run` directory? (a sharded run needs `taut merge` first)"
            ),
        }
        };
        match Manifest::read(dir) {
            Ok(Some(manifest)) => Ok(ResultSet::with_manifest(dir, manifest)),
            Ok(None) => Err(missing("no manifest.json".into())),
            Err(ManifestError::Parse { path, source }) => Err(PlotError::Result {
                path: path.display().to_string(),
                message: source.to_string(),
            }),
            Err(e @ (ManifestError::Read { .. } | ManifestError::Write { .. })) => {
                Err(missing(e.to_string()))
            }
        }
    }

    pub fn with_manifest(dir: &Path, manifest: Manifest) -> ResultSet {
        ResultSet {
            dir: dir.to_path_buf(),
            schema: Schema::of_manifest(&manifest),
            manifest,
            cache: Default::default(),
        }
    }

    /// The values of a field (C order over the manifest's axes).
    pub fn field(&self, name: &str) -> Result<Rc<Vec<f64>>, PlotError> {
        if let Some(v) = self.cache.borrow().get(name) {
            return Ok(v.clone());
        }
        self.schema.field(name)?;
        let entry = self
            .manifest
            .fields
            .iter()
            .find(|f| f.name == name)
            .expect("checked");
        let path = self.dir.join(&entry.file);
        let err = |message: String| PlotError::Result {
            path: path.display().to_string(),
            message,
        };
        let bytes = std::fs::read(&path).map_err(|e| err(e.to_string()))?;
        let (shape, values) =
            taut_core::output::npy::read(&bytes).map_err(|e| err(e.to_string()))?;
        let want: Vec<usize> = self.schema.axes.iter().map(|a| a.len()).collect();
        if shape != want {
            return Err(err(format!(
                "shape {shape:?} does not match the manifest's axes {want:?}"
            )));
        }
        let v = Rc::new(values);
        self.cache.borrow_mut().insert(name.to_string(), v.clone());
        Ok(v)
    }

    fn strides(&self) -> Vec<usize> {
        let n = self.schema.axes.len();
        let mut s = vec![1; n];
        for k in (0..n.saturating_sub(1)).rev() {
            s[k] = s[k + 1] * self.schema.axes[k + 1].len();
        }
        s
    }

    /// The slice of `s` over axes `x` (fast) and `y`.
    pub fn grid(&self, s: &Slice, x: usize, y: usize) -> Result<Grid2, PlotError> {
        let v = self.field(&s.field)?;
        let st = self.strides();
        let base: usize = (0..st.len())
            .filter(|&k| k != x && k != y)
            .map(|k| s.at[k] * st[k])
            .sum();
        let (nx, ny) = (self.schema.axes[x].len(), self.schema.axes[y].len());
        let mut z = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                z.push(v[base + i * st[x] + j * st[y]]);
            }
        }
        Ok(Grid2 {
            x: self.schema.axes[x].clone(),
            y: self.schema.axes[y].clone(),
            z,
        })
    }

    /// The values of `s` along axis `x`.
    pub fn line(&self, s: &Slice, x: usize) -> Result<Vec<f64>, PlotError> {
        let v = self.field(&s.field)?;
        let st = self.strides();
        let base: usize = (0..st.len())
            .filter(|&k| k != x)
            .map(|k| s.at[k] * st[k])
            .sum();
        Ok((0..self.schema.axes[x].len())
            .map(|i| v[base + i * st[x]])
            .collect())
    }

    /// `metric` over axes `x`, `y` with the other axes fixed by `fix`
    /// (middle index when not given): the slice a heatmap panel draws.
    pub fn grid_of(&self, metric: &str, x: &str, y: &str, fix: &[Fix]) -> Result<Grid2, PlotError> {
        let mut req = PlotRequest::heatmap(&[metric], "probe.png");
        req.x = Some(x.into());
        req.y = Some(y.into());
        req.fix = fix.to_vec();
        let p = plan(&self.schema, &req)?;
        self.grid(&p.panels[0].series[0], p.x, p.y.expect("a map"))
    }
}
