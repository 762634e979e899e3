//! `taut explore`: a study (or a network) in the browser — the metric map
//! over two chosen axes, a slider for every other axis, the point under the
//! cursor in detail. The HTTP side is [`server`]; what it answers is here,
//! as plain functions a test or a benchmark calls without a socket:
//!
//! - [`Explorer::describe`]: the study's axes, metrics and limits (the page's controls);
//! - [`Explorer::map`]: a [`view::MapRequest`] → the metric over two axes,
//!   evaluated as a cut-down study by the backend `taut run` uses (the bits
//!   of `taut run`'s field where the view lies on the study's grid), with
//!   the level curves of `taut plot`;
//! - [`Explorer::point`]: one point in detail ([`point::PointInfo`]);
//! - [`Explorer::export_toml`]: the view as a study `taut run` turns into
//!   the same map (and its figure).

pub mod edit;
mod error;
pub mod point;
pub mod scene;
#[cfg(feature = "server")]
pub mod server;
pub mod view;

pub use error::ExploreError;
pub use view::{At, Limits, MapRequest};

use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;
use taut_core::engine::Backend;
use taut_core::saturation::cache::{CacheView, PreparedCache};
use taut_core::study::{AxisClass, Study, StudyError};

/// The file name an exported edited view gives its network.
pub const EDITED_NETWORK: &str = "explore-network.toml";

pub struct Explorer {
    pub study: Study,
    /// The study's TOML text (generated for a network).
    pub text: String,
    /// The study file's folder (network files are relative to it).
    pub dir: Option<PathBuf>,
    /// The study file, if the study came from one.
    pub source: Option<PathBuf>,
    pub backend: Box<dyn Backend>,
    pub pool: rayon::ThreadPool,
    pub limits: Limits,
    /// The geometries of recent maps, prepared ([`PREPARED_CACHE_BYTES`]):
    /// a request that moves only a torque finds them here (from the third
    /// request for the same geometries: the second fills it).
    pub prepared: Arc<PreparedCache>,
    /// Whether maps use [`Explorer::prepared`] (true; the bench turns it off
    /// to time what the cache costs a map whose geometries are new).
    pub cache_geometries: bool,
    /// View ids of the cache and the geometry sets of recent maps.
    views: Mutex<Views>,
}

/// The cache's view ids (one per held network and edit seen) and the
/// geometry sets of the last [`RECENT_MAPS`] maps.
#[derive(Default)]
struct Views {
    ids: HashMap<String, u64>,
    next: u64,
    recent: std::collections::VecDeque<u64>,
}

/// Maps whose geometry sets are remembered (a second request for one of
/// them fills the cache).
const RECENT_MAPS: usize = 16;

/// The prepared-geometry cache's budget (bytes).
pub const PREPARED_CACHE_BYTES: usize = 256 << 20;
/// View ids kept before the cache starts over.
const MAX_VIEWS: usize = 4096;

#[derive(Serialize)]
pub struct AxisInfo {
    pub name: String,
    pub unit: String,
    pub label: String,
    /// `network`, `geometry` or `torque`.
    pub class: &'static str,
    pub values: Vec<f64>,
    /// Network names, for a network axis.
    pub labels: Option<Vec<String>>,
}

#[derive(Serialize)]
pub struct MetricInfo {
    pub name: String,
    pub quantity: String,
    pub scale: f64,
    pub percent: bool,
}

#[derive(Serialize)]
pub struct Description {
    pub title: String,
    pub n: usize,
    pub axes: Vec<AxisInfo>,
    pub metrics: Vec<MetricInfo>,
    /// The default view: the first two axes with more than one value.
    pub x: String,
    pub y: String,
    pub backend: String,
    pub max_points: u64,
    pub max_side: usize,
    pub dtype: &'static str,
    /// The network's parameters no axis drives: the page's sliders.
    pub parameters: Vec<edit::ParamInfo>,
    /// The first network's nodes and tendons (tendons toggled, added between nodes).
    pub nodes: Vec<String>,
    pub tendons: Vec<String>,
    /// Whether the study has gravity (mass and centre of mass matter).
    pub gravity: bool,
    /// 2 or 3: the drawing's space.
    pub space: usize,
}

/// A study for a bare network: its first two coordinates around its own
/// configuration (a full turn for a planar angle; for n = 1, the angle
/// against the torque), the others and the torques as sliders; for a 3-D
/// network with free bars, their twist about the vertical against a
/// vertical load on each, every coordinate a slider. Built as the typed
/// study file, its text toml's serialization of it.
pub fn network_study(spec: &str) -> Result<String, StudyError> {
    let net =
        taut_core::model::file::resolve_any(spec, None).map_err(|source| StudyError::Network {
            path: spec.to_string(),
            source,
        })?;
    if matches!(net, taut_core::model::AnyNetwork::Bodies(_)) {
        return Err(StudyError::Invalid {
            path: spec.to_string(),
            message: "a multibody model needs a study naming its axes (e.g. studies/point-xz-workspace.toml)"
                .into(),
        });
    }
    use taut_core::study::file::{AxisFile, BindFile, BindTermFile, StudyFile};
    let axis = |name: String, bind: BindFile, lo: f64, hi: f64, steps: i64, unit: &str| AxisFile {
        name,
        bind,
        range: Some(vec![lo, hi]),
        steps: Some(steps),
        values: None,
        unit: Some(unit.into()),
        transform: None,
        label: None,
    };
    let one = |s: String| BindFile::One(s);
    // Every coordinate around the network's own configuration, so the
    // middle of each axis (the default view) is it: an angle over `turn`
    // degrees, a length over ±¼ of the network's size.
    let q0 = net.default_q();
    let size = net.size();
    let coordinate = |k: usize, turn: f64, steps: i64| {
        let c = q0.get(k).copied().unwrap_or(0.0);
        let b = one(format!("q.{k}"));
        if net.coordinate_kind(k) == taut_core::model::units::Kind::Length {
            let c = (c * 1e9).round() / 1e9;
            let h = (0.25 * size).max(1e-3);
            axis(format!("q{k}"), b, c - h, c + h, steps, "m")
        } else {
            let c = (c.to_degrees() * 1e6).round() / 1e6;
            axis(
                format!("q{k}"),
                b,
                c - turn / 2.0,
                c + turn / 2.0,
                steps,
                "deg",
            )
        }
    };
    let torque = |k: usize, h: f64, steps: i64| {
        let unit = net.force_kind(k).si();
        axis(
            format!("tau{k}"),
            one(format!("tau.{k}")),
            -h,
            h,
            steps,
            unit,
        )
    };
    let free: Vec<(String, usize)> = net
        .spatial()
        .map(|sn| {
            let offs = sn.offsets();
            sn.bars
                .iter()
                .enumerate()
                .filter(|(_, b)| matches!(b.mount, taut_core::model::spatial::Mount::Free))
                .map(|(b, bar)| (bar.name.clone(), offs[b] + 2))
                .collect()
        })
        .unwrap_or_default();
    let axes = if net.n() == 1 {
        vec![coordinate(0, 360.0, 181), torque(0, 20.0, 161)]
    } else if !free.is_empty() {
        // A 3-D network with free bars (a tensegrity stage, e.g. Plant 2):
        // the free bars twisted together about the vertical, against a
        // vertical load on each; every coordinate a slider.
        let many = |f: &dyn Fn(&(String, usize)) -> String| {
            BindFile::Many(
                free.iter()
                    .map(|b| BindTermFile {
                        param: f(b),
                        factor: 1.0,
                        optional: false,
                    })
                    .collect(),
            )
        };
        let fy = net.yields().into_iter().fold(0.0, f64::max);
        let mut a = vec![
            axis(
                "twist".into(),
                many(&|b| format!("turn_z.{}", b.0)),
                -30.0,
                30.0,
                61,
                "deg",
            ),
            axis(
                "load".into(),
                many(&|b| format!("tau.{}", b.1)),
                -0.4 * fy,
                0.4 * fy,
                81,
                "N",
            ),
        ];
        // Three values each (the home value in the middle, to the bit),
        // so the grid of 21 coordinates stays countable; a slider moves
        // between them continuously.
        a.extend((0..net.n()).map(|k| {
            let mut c = coordinate(k, 60.0, 3);
            let r = c.range.take().expect("a range");
            c.steps = None;
            let home = q0[k];
            let mid = if net.coordinate_kind(k) == taut_core::model::units::Kind::Length {
                home
            } else {
                home.to_degrees()
            };
            c.values = Some(vec![r[0], mid, r[1]]);
            c
        }));
        a
    } else {
        let turn = if net.planar().is_some() { 360.0 } else { 90.0 };
        let mut a = vec![coordinate(0, turn, 121), coordinate(1, turn, 121)];
        a.extend((2..net.n()).map(|k| coordinate(k, turn, 25)));
        a.extend((0..net.n()).map(|k| torque(k, 10.0, 21)));
        a
    };
    let file = StudyFile {
        title: Some(format!("{} (taut explore)", net.name())),
        network: Some(spec.to_string()),
        networks: None,
        cable_set: None,
        gravity: None,
        metrics: ["s_inf", "s_ls", "margin"].map(String::from).to_vec(),
        fields: None,
        yield_force: None,
        dtype: None,
        chunk_points: None,
        q: None,
        tau: None,
        torque_box: None,
        axes,
        reduce: Vec::new(),
        plot: Vec::new(),
        layouts: None,
        rank: None,
    };
    toml::to_string(&file).map_err(|e| StudyError::Invalid {
        path: spec.to_string(),
        message: e.to_string(),
    })
}

impl Explorer {
    /// An explorer of the study `text` (read from `path`, if any).
    pub fn new(
        text: String,
        path: Option<&Path>,
        backend: Box<dyn Backend>,
        threads: usize,
        limits: Limits,
    ) -> Result<Explorer, StudyError> {
        let study = Study::parse(&text, path)?;
        if study.streamed() {
            return Err(StudyError::invalid(
                path.map(|p| p.display().to_string()).unwrap_or_default().as_str(),
                format!(
                    "{} layouts, streamed by the bounded search: explore the result of `taut run` (the study of the top layouts) instead",
                    study.layouts.as_ref().map_or(0, |l| l.count)
                ),
            ));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("taut-explore-{i}"))
            .build()
            .expect("a thread pool");
        Ok(Explorer {
            study,
            text,
            dir: path.and_then(|p| p.parent()).map(Path::to_path_buf),
            source: path.map(Path::to_path_buf),
            backend,
            pool,
            limits,
            prepared: Arc::new(PreparedCache::new(PREPARED_CACHE_BYTES)),
            cache_geometries: true,
            views: Mutex::new(Views::default()),
        })
    }

    pub fn describe(&self) -> Description {
        let s = &self.study;
        let axes: Vec<AxisInfo> = s
            .axes
            .iter()
            .map(|a| AxisInfo {
                name: a.name.clone(),
                unit: a.unit.clone(),
                label: view::axis_view(a).label(),
                class: match a.class {
                    AxisClass::Network => "network",
                    AxisClass::Geometry => "geometry",
                    AxisClass::Torque => "torque",
                },
                values: a.values.clone(),
                labels: (a.class == AxisClass::Network)
                    .then(|| s.networks.iter().map(|n| n.name().to_string()).collect()),
            })
            .collect();
        let mut wide = s
            .axes
            .iter()
            .filter(|a| a.len() > 1 && a.class != AxisClass::Network)
            .chain(
                s.axes
                    .iter()
                    .filter(|a| a.len() > 1 && a.class == AxisClass::Network),
            )
            .chain(s.axes.iter().filter(|a| a.len() <= 1))
            .map(|a| a.name.clone());
        let x = wide.next().unwrap_or_default();
        let y = wide.next().unwrap_or_else(|| x.clone());
        Description {
            title: s.title.clone(),
            n: s.n,
            axes,
            metrics: s
                .metrics
                .iter()
                .map(|m| {
                    let q = taut_plot::schema::Quantity::of(m.name());
                    MetricInfo {
                        name: m.name().to_string(),
                        quantity: q.label(),
                        scale: q.scale,
                        percent: q.is_saturation(),
                    }
                })
                .collect(),
            x,
            y,
            backend: self.backend.describe(),
            max_points: self.limits.max_points,
            max_side: self.limits.max_side,
            dtype: match s.dtype {
                taut_core::study::Dtype::F32 => "f32",
                taut_core::study::Dtype::F64 => "f64",
            },
            parameters: edit::parameters(s),
            nodes: s.networks[0]
                .node_names()
                .into_iter()
                .map(String::from)
                .collect(),
            tendons: s.networks[0]
                .tendon_names()
                .into_iter()
                .map(String::from)
                .collect(),
            gravity: s.gravity.is_some(),
            space: s.networks[0].space_dim(),
        }
    }

    /// The view's study, checked against the limits.
    fn map_slice(
        &self,
        req: &MapRequest,
    ) -> Result<(view::Slice, taut_core::study::Metric), ExploreError> {
        let s = &self.study;
        req.check(s.axes.len())?;
        let xi = view::axis_index(s, &req.x)?;
        let yi = view::axis_index(s, &req.y)?;
        if xi == yi {
            return Err(ExploreError::SameAxis(req.x.clone()));
        }
        let metric = view::metric_of(s, req.metric.as_deref())?;
        let nx = req.nx.unwrap_or(s.axes[xi].len()) as u64;
        let ny = req.ny.unwrap_or(s.axes[yi].len()) as u64;
        let points = nx.saturating_mul(ny);
        if points > self.limits.max_points {
            return Err(ExploreError::TooLarge {
                points,
                max: self.limits.max_points,
            });
        }
        let sl = view::slice(
            s,
            [Some((xi, req.nx)), Some((yi, req.ny))],
            &req.at,
            &req.edit,
            &self.limits,
        )?;
        Ok((sl, metric))
    }

    /// The map of `req`; `stale()` is asked between chunks.
    pub fn map(
        &self,
        req: &MapRequest,
        stale: &(dyn Fn() -> bool + Sync),
    ) -> Result<view::Map, ExploreError> {
        let (mut sl, metric) = self.map_slice(req)?;
        if self.cache_geometries {
            sl.study.prepared_cache = self.cache_view(&sl, &req.edit);
        }
        let t0 = Instant::now();
        let values = view::evaluate_map(&sl, metric, self.backend.as_ref(), &self.pool, stale)?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let head = view::map_head(
            req,
            &sl,
            metric,
            &values,
            self.backend.name().to_string(),
            ms,
        );
        Ok(view::Map { head, values })
    }

    /// The cache's view of `sl` edited by `edit`, when its geometries were
    /// asked for before: a map's geometries go into the cache the second
    /// time they are asked for (a torque moved, another metric), so a map
    /// whose geometries are new — a geometry slider moving — does not pay
    /// for keeping them. The view id: its held network and the edit decide
    /// its networks (the rest of a geometry is in each entry's key).
    fn cache_view(&self, sl: &view::Slice, edit: &edit::Edit) -> Option<CacheView> {
        let sig = format!(
            "{:?}|{}",
            sl.network,
            serde_json::to_string(edit).unwrap_or_default()
        );
        let mut views = self.views.lock().expect("not poisoned");
        if views.ids.len() >= MAX_VIEWS && !views.ids.contains_key(&sig) {
            // Ids are never reused: the old views' entries become unreachable.
            views.ids.clear();
        }
        let next = views.next;
        let view = *views.ids.entry(sig).or_insert(next);
        if view == next {
            views.next += 1;
        }
        // The map's geometry set: the view and every non-torque axis' values.
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        view.hash(&mut h);
        for a in &sl.study.axes {
            if a.class != AxisClass::Torque {
                a.internal.iter().for_each(|v| v.to_bits().hash(&mut h));
            }
        }
        let set = h.finish();
        let seen = views.recent.contains(&set);
        if !seen {
            if views.recent.len() >= RECENT_MAPS {
                views.recent.pop_front();
            }
            views.recent.push_back(set);
        }
        seen.then(|| CacheView {
            cache: self.prepared.clone(),
            view,
        })
    }

    /// The view's network with the request's edit applied (and no axis
    /// parameter), as a network TOML file: the file an exported edited
    /// view names ([`EDITED_NETWORK`]).
    pub fn export_network(&self, req: &MapRequest) -> Result<String, ExploreError> {
        let (sl, _) = self.map_slice(req)?;
        let net = match sl.study.networks.as_slice() {
            [one] => one,
            _ => {
                return Err(ExploreError::BadEdit(
                    "the map's network axis shows several networks: hold it to export one".into(),
                ))
            }
        };
        taut_core::model::file::any_to_toml(net).map_err(|e| ExploreError::Draw(e.to_string()))
    }

    pub fn point(&self, req: &point::PointRequest) -> Result<point::PointInfo, ExploreError> {
        point::point(&self.study, req, &self.limits)
    }

    /// The view of `req` as a study file: the map axes at the view's
    /// resolution, every other axis at its one held value, the fields and a
    /// `[[plot]]` of the map (`explore.png`); reductions, rankings and the
    /// study's own plots left out. Network files are named by absolute path.
    pub fn export_toml(&self, req: &MapRequest) -> Result<String, ExploreError> {
        let (sl, metric) = self.map_slice(req)?;
        let mut doc: toml::Table = self
            .text
            .parse()
            .map_err(|e: toml::de::Error| ExploreError::Internal(e.to_string()))?;
        for key in ["plot", "reduce", "rank"] {
            doc.remove(key);
        }
        let title = format!("{} — explorer view", self.study.title);
        doc.insert("title".into(), title.into());
        doc.insert(
            "fields".into(),
            toml::Value::Array(vec![metric.name().into()]),
        );
        let absolute = |v: &toml::Value| -> toml::Value {
            match (v.as_str(), &self.dir) {
                (Some(name), Some(dir)) if dir.join(name).is_file() => dir
                    .join(name)
                    .canonicalize()
                    .map(|p| toml::Value::String(p.display().to_string()))
                    .unwrap_or_else(|_| v.clone()),
                _ => v.clone(),
            }
        };
        if let Some(v) = doc.get("network").cloned() {
            doc.insert("network".into(), absolute(&v));
        }
        let mut fix = toml::Table::new();
        let edited = !req.edit.is_empty();
        if edited {
            // The edited network is its own file (`/api/network`), saved
            // beside the study.
            if doc.contains_key("layouts") || (doc.contains_key("networks") && sl.network.is_none())
            {
                return Err(ExploreError::BadEdit(
                    "an edited view exports one network: hold the network axis (not on the map), and export a layout study's network with `network TOML`".into(),
                ));
            }
            doc.remove("networks");
            doc.remove("yield");
            doc.insert("network".into(), EDITED_NETWORK.into());
        } else if let (Some(i), Some(list)) = (sl.network, doc.get("networks").cloned()) {
            // A held network: the study of that one network.
            if let Some(one) = list.as_array().and_then(|a| a.get(i)) {
                doc.remove("networks");
                doc.insert("network".into(), absolute(one));
            }
        } else if let Some(list) = doc.get("networks").cloned() {
            if let Some(a) = list.as_array() {
                let a: Vec<toml::Value> = a.iter().map(absolute).collect();
                doc.insert("networks".into(), toml::Value::Array(a));
            }
        }
        if let Some(h) = sl.held.iter().find(|h| h.label.is_some()) {
            // A layout axis stays whole; the figure picks the held layout.
            if doc.contains_key("layouts") {
                fix.insert(h.name.clone(), h.label.clone().unwrap_or_default().into());
            }
        }
        let axes = doc
            .get_mut("axes")
            .and_then(|a| a.as_array_mut())
            .ok_or_else(|| ExploreError::Internal("the study text has no [[axes]]".into()))?;
        for t in axes.iter_mut().filter_map(|a| a.as_table_mut()) {
            let name = t
                .get("name")
                .and_then(|n| n.as_str())
                .unwrap_or("")
                .to_string();
            let mapped = sl
                .study
                .axes
                .iter()
                .enumerate()
                .find(|(i, a)| a.name == name && (Some(*i) == sl.x || Some(*i) == sl.y));
            if let Some((i, a)) = mapped {
                if a.len() != self.study.axes[i].len() {
                    t.remove("values");
                    t.insert(
                        "range".into(),
                        toml::Value::Array(vec![a.values[0].into(), a.values[a.len() - 1].into()]),
                    );
                    t.insert("steps".into(), (a.len() as i64).into());
                }
            } else if let Some(h) = sl.held.iter().find(|h| h.name == name) {
                t.remove("range");
                t.remove("steps");
                t.insert("values".into(), toml::Value::Array(vec![h.value.into()]));
            }
        }
        let q = taut_plot::schema::Quantity::of(metric.name());
        let mut plot = toml::Table::new();
        plot.insert("file".into(), "explore.png".into());
        plot.insert("x".into(), req.x.clone().into());
        plot.insert("y".into(), req.y.clone().into());
        let levels = req.levels.clone().unwrap_or_else(|| {
            if q.is_saturation() {
                vec![0.2, 0.6, 1.0]
            } else {
                Vec::new()
            }
        });
        if !levels.is_empty() {
            plot.insert(
                "levels".into(),
                toml::Value::Array(levels.iter().map(|l| (l * q.scale).into()).collect()),
            );
        }
        let mut panel = toml::Table::new();
        panel.insert("metric".into(), metric.name().into());
        if !fix.is_empty() {
            panel.insert("fix".into(), toml::Value::Table(fix));
        }
        plot.insert(
            "panels".into(),
            toml::Value::Array(vec![toml::Value::Table(panel)]),
        );
        doc.insert(
            "plot".into(),
            toml::Value::Array(vec![toml::Value::Table(plot)]),
        );
        let body = toml::to_string(&doc).map_err(|e| ExploreError::Internal(e.to_string()))?;
        let beside = if edited {
            format!("\n# The network is the edited one: save `network TOML` as {EDITED_NETWORK} beside this file.")
        } else {
            String::new()
        };
        Ok(format!(
            "# Exported by `taut explore` from {}: `taut run THIS.toml --out DIR` writes\n# the map as DIR/{}.npy (and the figure DIR/explore.png).{beside}\n{body}",
            // Quoted as a TOML string: a newline in the path stays inside the comment.
            self.source.as_ref().map_or("a network".to_string(), |d| {
                taut_core::util::toml_string(&d.display().to_string())
            }),
            metric.name()
        ))
    }
}
