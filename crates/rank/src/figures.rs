//! Figures of a ranking: the top-k layouts (each drawn at the middle of its
//! workspace beside its saturation map, re-evaluated on the f64 CPU path), and
//! the crossover map of two layouts over two design axes.

use super::{RankError, RankSpec, Ranking, Row};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use taut_core::engine::Odometer;
use taut_core::output::{npy, AxisEntry, FieldEntry, Manifest};
use taut_core::study::{Axis, AxisClass, Dtype, Study};
use taut_plot::{FixValue, PlotRequest, ResultSet};

type Result<T, E = RankError> = std::result::Result<T, E>;

/// What drawing the top-k figure can fail with (a plot or a backend error).
type DrawError = Box<dyn std::error::Error + Send + Sync>;

/// A manifest for figure data written by taut itself (not a `taut run`).
pub fn synthetic_manifest(title: &str, axes: Vec<AxisEntry>, fields: Vec<FieldEntry>) -> Manifest {
    Manifest {
        taut_version: env!("CARGO_PKG_VERSION").to_string(),
        title: title.to_string(),
        study_path: None,
        study_hash: String::new(),
        inputs: Vec::new(),
        backend: "cpu".into(),
        backend_detail: "figure data".into(),
        networks: Vec::new(),
        axes,
        fields,
        reductions: Vec::new(),
        points: 0,
        chunks: 0,
        chunk_points: 0,
        chunks_computed: 0,
        chunks_reused: 0,
        eval_seconds: 0.0,
        write_seconds: 0.0,
        wall_seconds: 0.0,
        points_per_second: 0.0,
        verify: None,
        ranking: None,
    }
}

fn entry(a: &Axis) -> AxisEntry {
    AxisEntry {
        name: a.name.clone(),
        unit: a.unit.clone(),
        bind: a.bind.clone(),
        values: a.values.clone(),
        labels: None,
        label: a.label.clone(),
    }
}

/// Writes `values` (C order over `shape`) as a float64 `.npy` file.
pub fn write_npy(path: &Path, shape: &[usize], values: &[f64]) -> Result<()> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)?;
    }
    taut_core::util::write_atomic(path, &npy::file_bytes(Dtype::F64, shape, &bytes)).map_err(
        |error| RankError::Write {
            path: path.to_path_buf(),
            error,
        },
    )
}

/// The study restricted to row `r`'s network and design point, the map axes
/// full and every other axis at its middle value.
fn row_study(study: &Study, spec: &RankSpec, r: &Row, map: [usize; 2]) -> Study {
    let mut s = study.clone();
    s.networks = vec![study.networks[r.network].clone()];
    s.reductions.clear();
    s.rank = None;
    s.plots.clear();
    s.fields = vec![spec.map_metric];
    s.metrics = vec![spec.map_metric];
    let mut axes = Vec::new();
    let mut terms = Vec::new();
    let mut di = 0;
    for (a, ax) in study.axes.iter().enumerate() {
        if ax.class == AxisClass::Network {
            continue;
        }
        let mut ax = ax.clone();
        if !map.contains(&a) {
            let i = if spec.design.contains(&a) {
                let v = r.design[di];
                di += 1;
                ax.values.iter().position(|x| *x == v).unwrap_or(0)
            } else {
                ax.len() / 2
            };
            ax.values = vec![ax.values[i]];
            ax.internal = vec![ax.internal[i]];
        }
        axes.push(ax);
        terms.push(study.terms[r.network][a].clone());
    }
    s.axes = axes;
    s.terms = vec![terms];
    s.chunk_points = s.points().max(1);
    s
}

/// The map metric of row `r` over the map axes, in C order over (x, y), and
/// the row's network and configuration at the middle of the workspace.
fn row_map(
    study: &Study,
    spec: &RankSpec,
    r: &Row,
    map: [usize; 2],
) -> (Vec<f64>, Option<(taut_core::model::AnyNetwork, Vec<f64>)>) {
    let s = row_study(study, spec, r, map);
    let order = s.internal_order();
    let vals = taut_core::engine::line::eval_values(&s, 0, s.points());
    let all: Vec<usize> = (0..s.axes.len()).collect();
    let mut out = vec![f64::NAN; vals[0].len()];
    let mut od = Odometer::new(&s.axes, &order, 0);
    for v in &vals[0] {
        out[od.flat_in(&s.axes, &all) as usize] = *v;
        od.advance(1);
    }
    // The map axes keep their order among the sub-study's axes.
    let mut mid = Odometer::new(&s.axes, &all, 0);
    for (k, ax) in s.axes.iter().enumerate() {
        mid.idx[k] = (ax.len() / 2) as u64;
    }
    let model = taut_core::engine::point::point_model(&s, &mid).1.ok();
    (out, model)
}

/// Draws the top-k figure into `dir/spec.figure`; returns its path.
pub fn top_k(study: &Study, spec: &RankSpec, ranking: &Ranking, dir: &Path) -> Result<PathBuf> {
    let map = match spec.map {
        Some(m) => m,
        None => {
            let w: Vec<usize> = spec
                .workspace
                .iter()
                .copied()
                .filter(|&a| study.axes[a].len() > 1)
                .collect();
            if w.len() < 2 {
                return Err(RankError::NoMapAxes);
            }
            [w[0], w[1]]
        }
    };
    let k = spec.top.min(ranking.rows.len());
    let data_dir = dir.join("ranking-top");
    let (x, y) = (&study.axes[map[0]], &study.axes[map[1]]);
    let mut all = Vec::with_capacity(k * x.len() * y.len());
    let mut models = Vec::new();
    let mut labels = Vec::new();
    // interfering rows are drawn where they first interfere, the parts marked
    let configs = (spec.interference != super::Interference::Ignore
        && ranking.rows[..k].iter().any(|r| r.interference > 0.0))
    .then(|| super::interference::workspace_configs(study));
    let mut marks: Vec<Vec<taut_core::model::interference::Part>> = Vec::new();
    for r in &ranking.rows[..k] {
        let (v, mut model) = row_map(study, spec, r, map);
        let mut marked = Vec::new();
        if let (Some(cs), true) = (&configs, r.interference > 0.0) {
            let net = &study.networks[r.network];
            if let Some((q, parts)) = super::interference::first_hit(net, cs, &spec.clearance) {
                model = Some((net.clone(), q));
                marked = parts;
            }
        }
        marks.push(marked);
        all.extend(v);
        models.push(model);
        let net = &study.networks[r.network];
        let mut l = format!("#{} {}", r.rank, net.name());
        for (d, &a) in spec.design.iter().enumerate() {
            l.push_str(&format!(" {}={}", study.axes[a].name, r.design[d]));
        }
        labels.push(l);
    }
    let field = spec.map_metric.name();
    write_npy(
        &data_dir.join(format!("{field}.npy")),
        &[k, x.len(), y.len()],
        &all,
    )?;
    let layout_axis = AxisEntry {
        name: "layout".into(),
        unit: String::new(),
        bind: String::new(),
        values: (0..k).map(|i| i as f64).collect(),
        labels: Some(labels.clone()),
        label: None,
    };
    let manifest = synthetic_manifest(
        &study.title,
        vec![layout_axis, entry(x), entry(y)],
        vec![FieldEntry {
            name: field.into(),
            file: format!("{field}.npy"),
            dtype: "float64".into(),
            shape: vec![k, x.len(), y.len()],
            axes: vec!["layout".into(), x.name.clone(), y.name.clone()],
            infeasible: all.iter().filter(|v| v.is_nan()).count() as u64,
        }],
    );
    let rs = ResultSet::with_manifest(&data_dir, manifest);
    // One colour scale for every row, spanning the data of all of them.
    let q = taut_plot::Quantity::of(field);
    let range = taut_plot::figure::data_range(all.iter().map(|v| v * q.scale));
    let drawn: Vec<usize> = ranking.rows[..k].iter().map(|r| r.network).collect();
    let emphasis = layout_emphasis(study, &ranking.shared_tendons, &drawn);
    let file = dir.join(&spec.figure);
    let (row_h, w) = (420u32, 1300u32);
    let size = (w, row_h * k.max(1) as u32);
    let job = TopK {
        k,
        models: &models,
        marks: &marks,
        emphasis: &emphasis,
        labels: &labels,
        rs: &rs,
        field,
        range,
        file: &file,
        x: &x.name,
        y: &y.name,
        spec,
        ranking,
    };
    if let Some(d) = file.parent() {
        std::fs::create_dir_all(d)?;
    }
    taut_plot::font::ensure_fonts();
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        job.draw(SVGBackend::new(&file, size).into_drawing_area())
    } else {
        job.draw(BitMapBackend::new(&file, size).into_drawing_area())
    }
    .map_err(|error| RankError::Draw {
        file: file.clone(),
        error,
    })?;
    Ok(file)
}

/// Per drawn layout, which of its tendons to emphasise: those not in
/// `shared` (the tendons every ranked layout has: a layout's additions to
/// kept base tendons, say); `None` when no tendon is shared, so nothing
/// would stand out.
fn layout_emphasis(study: &Study, shared: &[String], networks: &[usize]) -> Vec<Option<Vec<bool>>> {
    networks
        .iter()
        .map(|&ni| {
            let names = study.networks[ni].tendon_names();
            let flags: Vec<bool> = names
                .iter()
                .map(|t| !shared.iter().any(|s| s == t))
                .collect();
            (!shared.is_empty() && flags.iter().any(|f| !f)).then_some(flags)
        })
        .collect()
}

struct TopK<'a> {
    k: usize,
    models: &'a [Option<(taut_core::model::AnyNetwork, Vec<f64>)>],
    /// Per row, the interfering parts to mark (at the model's configuration).
    marks: &'a [Vec<taut_core::model::interference::Part>],
    emphasis: &'a [Option<Vec<bool>>],
    labels: &'a [String],
    rs: &'a ResultSet,
    field: &'a str,
    /// The colour range all rows share (display units).
    range: Option<[f64; 2]>,
    file: &'a Path,
    x: &'a str,
    y: &'a str,
    spec: &'a RankSpec,
    ranking: &'a Ranking,
}

impl TopK<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), DrawError> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let rows = root.split_evenly((self.k.max(1), 1));
        for (i, area) in rows.iter().enumerate().take(self.k) {
            let (left, right) = area.split_horizontally(480);
            if let Some((net, q)) = &self.models[i] {
                let em = self.emphasis[i].as_deref();
                taut_plot::draw_any_on_marked(&root, &left, net, q, None, em, &self.marks[i])?;
            }
            let mut req = PlotRequest::heatmap(&[self.field], self.file);
            req.x = Some(self.x.into());
            req.y = Some(self.y.into());
            let row = &self.ranking.rows[i];
            req.panels = vec![taut_plot::PanelSpec {
                a: taut_plot::Operand {
                    metric: self.field.into(),
                    fix: vec![taut_plot::Fix {
                        axis: "layout".into(),
                        value: FixValue::Index(i),
                    }],
                },
                b: None,
                label: Some(format!(
                    "{} over the workspace (one colour scale for all rows)",
                    taut_plot::Quantity::of(self.field).symbol
                )),
            }];
            let tie = match row.tie_size {
                n if n > 1 => format!(" (a tie of {n})"),
                _ => String::new(),
            };
            req.title = Some(format!(
                "{}: {} = {}{tie}",
                self.labels[i],
                self.spec.objective.symbol(),
                taut_plot::figure::fmt_tick(row.objective(self.spec.objective))
            ));
            req.range = self.range;
            let p = taut_plot::plan(&self.rs.schema, &req)?;
            taut_plot::figure::render_plan_on(&root, &right, self.rs, &p)?;
        }
        root.present().map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// The crossover of a ranking over its two design axes.
#[derive(Clone, Debug)]
pub struct CrossoverMap {
    /// `log₂` of how much better `a` is than `b` (objective ratio, oriented so
    /// that > 0 means `a` wins), C order over (x, y).
    pub advantage: Vec<f64>,
    /// Per x value: the first y (increasing index) where `a` wins after a
    /// y where it does not, with that previous y; NaN when there is none.
    pub curve: Vec<(f64, f64, f64)>,
    pub figure: PathBuf,
    pub csv: PathBuf,
    /// The figure's size and the text boxes drawn on it.
    pub size: (u32, u32),
    pub text: Vec<taut_plot::text::TextBox>,
}

/// Builds, writes and draws the crossover map (`crossover.csv`, the figure).
pub fn crossover(
    study: &Study,
    spec: &RankSpec,
    ranking: &Ranking,
    dir: &Path,
) -> Result<Option<CrossoverMap>> {
    let Some(c) = &spec.crossover else {
        return Ok(None);
    };
    let (xa, ya) = (&study.axes[c.x], &study.axes[c.y]);
    let (nx, ny) = (xa.len(), ya.len());
    // design values are in user order of the design axes.
    let xi = spec.design.iter().position(|&a| a == c.x).expect("checked");
    let yi = spec.design.iter().position(|&a| a == c.y).expect("checked");
    let mut obj_a = vec![f64::NAN; nx * ny];
    let mut obj_b = vec![f64::NAN; nx * ny];
    let pos = |v: f64, ax: &Axis| ax.values.iter().position(|x| *x == v).unwrap_or(0);
    for r in &ranking.rows {
        let at = pos(r.design[xi], xa) * ny + pos(r.design[yi], ya);
        let v = r.objective(spec.objective);
        if r.network == c.a {
            obj_a[at] = v;
        } else if r.network == c.b {
            obj_b[at] = v;
        }
    }
    let adv: Vec<f64> = obj_a
        .iter()
        .zip(&obj_b)
        .map(|(a, b)| {
            let r = if spec.objective.maximise() {
                a / b
            } else {
                b / a
            };
            r.log2()
        })
        .collect();
    let mut curve = Vec::new();
    let mut csv = format!(
        "{x},{y}_crossover,{y}_before,note\n",
        x = xa.name,
        y = ya.name
    );
    for ix in 0..nx {
        let wins = |iy: usize| adv[ix * ny + iy] > 0.0;
        let first = (1..ny).find(|&iy| wins(iy) && !wins(iy - 1));
        let (yc, yb, note) = match first {
            Some(iy) => (ya.values[iy], ya.values[iy - 1], ""),
            None if wins(0) => (f64::NAN, f64::NAN, "a wins everywhere"),
            None => (f64::NAN, f64::NAN, "b wins everywhere"),
        };
        curve.push((xa.values[ix], yc, yb));
        csv.push_str(&format!("{},{yc},{yb},{note}\n", xa.values[ix]));
    }
    let csv_path = dir.join("crossover.csv");
    taut_core::util::write_atomic(&csv_path, csv.as_bytes())?;
    let data_dir = dir.join("crossover");
    write_npy(&data_dir.join("advantage.npy"), &[nx, ny], &adv)?;
    let (na, nb) = (study.networks[c.a].name(), study.networks[c.b].name());
    let manifest = synthetic_manifest(
        &study.title,
        vec![entry(xa), entry(ya)],
        vec![FieldEntry {
            name: "advantage".into(),
            file: "advantage.npy".into(),
            dtype: "float64".into(),
            shape: vec![nx, ny],
            axes: vec![xa.name.clone(), ya.name.clone()],
            infeasible: adv.iter().filter(|v| !v.is_finite()).count() as u64,
        }],
    );
    let rs = ResultSet::with_manifest(&data_dir, manifest);
    let mut req = PlotRequest::heatmap(&["advantage"], dir.join(&c.figure));
    req.x = Some(xa.name.clone());
    req.y = Some(ya.name.clone());
    req.levels = Some(vec![0.0]);
    let sym = spec.objective.symbol();
    let ratio = if spec.objective.maximise() {
        format!("{sym}[{na}] / {sym}[{nb}]")
    } else {
        format!("{sym}[{nb}] / {sym}[{na}]")
    };
    req.title = Some(format!(
        "Where {na} beats {nb}: log₂({ratio}) > 0; the crossover is the 0 curve"
    ));
    req.value_label = Some(format!("log₂ of the {sym} ratio"));
    req.panels = vec![taut_plot::PanelSpec {
        a: taut_plot::Operand::of("advantage"),
        b: None,
        label: Some(format!("> 0: {na} sustains the larger torque scale")),
    }];
    req.width = Some(900);
    req.height = Some(700);
    let drawn = taut_plot::render(&rs, &req)?;
    Ok(Some(CrossoverMap {
        advantage: adv,
        curve,
        figure: dir.join(&c.figure),
        csv: csv_path,
        size: (drawn.width, drawn.height),
        text: drawn.text,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(layouts: &str) -> Study {
        let text = format!(
            "title = \"t\"\nmetrics = [\"s_inf\"]\n[[axes]]\nname = \"l\"\nbind = \"tau.8\"\nvalues = [0.0]\nunit = \"N\"\n[layouts]\nbase = \"plant2\"\n{layouts}"
        );
        Study::parse(&text, None).unwrap()
    }

    #[test]
    fn emphasis_marks_what_a_layout_adds_to_the_shared_tendons() {
        let s = study(
            "with_base_tendons = true\nsizes = [0, 1]\ncandidates = [{ from = \"p121\", to = \"p221\" }, { from = \"p112\", to = \"p122\" }]\n",
        );
        let e = layout_emphasis(&s, &crate::shared_tendons(&s), &[0, 1, 2]);
        // the base alone: nothing added, every tendon shared (grey)
        assert_eq!(e[0].as_deref(), Some(&[false; 24][..]));
        for f in &e[1..] {
            let f = f.as_ref().unwrap();
            assert_eq!(f.len(), 25);
            assert!(f[..24].iter().all(|x| !x) && f[24]);
        }
        // layouts that share no tendon: no emphasis
        let s = study(
            "size = 1\ncandidates = [{ from = \"p121\", to = \"p221\" }, { from = \"p112\", to = \"p122\" }]\n",
        );
        let shared = crate::shared_tendons(&s);
        assert!(layout_emphasis(&s, &shared, &[0, 1])
            .iter()
            .all(Option::is_none));
    }
}
