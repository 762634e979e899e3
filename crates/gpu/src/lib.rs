//! The GPU backend, in f32 through wgpu 30, two passes per dispatch
//! (MATH.md §4.4):
//! 1. **geometry**: once per geometry (grid point of the non-torque axes)
//!    `G`, its rank test, the facets and the least-squares map, as one record
//!    of the geometry table ([`table`]): on the device by
//!    `shaders/geometry.wgsl` for the planar networks it models, else on the
//!    host in f64 ([`table::cpu_records`]) and uploaded;
//! 2. **points**: `shaders/points.wgsl`, per point, the torque-dependent part
//!    only: a multiply-add and a max per facet row and tendon row.
//!
//! `shaders/reduce.wgsl` then reduces runs of points that share a reduction
//! cell, so a study with reductions reads back aggregates, not points.
//!
//! Points the kernel does not trust in f32 (their geometry's `G` rank
//! deficient or close to it, a tendon near zero length, a model a parameter
//! made invalid) are listed by pass 2 and evaluated here by the f64 CPU path
//! ([`taut_core::engine::line::eval_values`]), so infeasible points and rank decisions are
//! always the reference's.
//!
//! Chunks are split into dispatches that respect the adapter's limits
//! (storage binding size for the values and the table, workgroups per
//! dimension: 2-D dispatch).

mod dispatch;
use dispatch::run_len;
pub mod encode;
pub mod select;
pub mod table;

use encode::{encode, Encoded, RunAgg, RunHeader};
use std::sync::Mutex;
use std::time::Instant;
use taut_core::engine::line::{eval_values, reduce_values};
use taut_core::engine::{
    kept_axes, Agg, Backend, BackendError, Chunk, FieldData, FieldSink, Odometer,
};
use taut_core::study::Study;
use wgpu::util::DeviceExt;

pub use taut_core::engine::F32_VALUE_RTOL;

/// Loop iterations one shader invocation gets on a software adapter:
/// lavapipe (Mesa's gallivm) shares `LP_MAX_TGSI_LOOP_ITERATIONS` = 65 535
/// among all loops of a shader function and silently ends any loop that
/// finds it spent (`tests/it/gpu_loops.rs` reproduces it with two counting
/// loops). Hardware adapters have no such limit.
pub const SOFTWARE_LOOP_BUDGET: u64 = 65_535;

pub const GEOMETRY_WGSL: &str = include_str!("../../../shaders/geometry.wgsl");
pub const POINTS_WGSL: &str = include_str!("../../../shaders/points.wgsl");
pub const REDUCE_WGSL: &str = include_str!("../../../shaders/reduce.wgsl");
/// Every shader, by file name (the layout and constant tests walk them).
pub const SHADERS: [(&str, &str); 3] = [
    ("geometry.wgsl", GEOMETRY_WGSL),
    ("points.wgsl", POINTS_WGSL),
    ("reduce.wgsl", REDUCE_WGSL),
];
/// The variable that caps the storage binding size the GPU engine uses
/// (bytes), below the adapter's own limit.
pub const MAX_BINDING_VAR: &str = "TAUT_GPU_MAX_BINDING";
/// Workgroup size (`WG` of the kernels).
const WG: u64 = encode::WG as u64;
/// Runs shorter than this are reduced on the host from read-back values.
pub const MIN_GPU_RUN: u64 = 64;

use encode::BIG;

struct Pipelines {
    geo: wgpu::ComputePipeline,
    geo_layout: wgpu::BindGroupLayout,
    pts: wgpu::ComputePipeline,
    pts_layout: wgpu::BindGroupLayout,
    red: wgpu::ComputePipeline,
    red_layout: wgpu::BindGroupLayout,
}

/// Per-study buffers (kept while chunks of the same study come in).
struct StudyBuffers {
    hash: String,
    enc: Encoded,
    cfg: wgpu::Buffer,
    data: wgpu::Buffer,
}

/// Time spent, for the benchmark: kernels vs uploads and readbacks.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Both passes and the reductions, on the device.
    pub dispatch_seconds: f64,
    /// Of which the two passes, and the reductions: measured apart only
    /// with [`GpuBackend::split_timings`] (one more wait per dispatch).
    pub pass_seconds: f64,
    pub reduce_seconds: f64,
    pub transfer_seconds: f64,
    /// Host path (points handed back) and assembling the results.
    pub host_seconds: f64,
    /// Pass 1 on the host, for studies the device cannot model.
    pub table_seconds: f64,
    pub points: u64,
    pub cpu_points: u64,
    /// Geometries whose table the host computed.
    pub host_tables: u64,
}

/// Why no GPU backend was opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error("no GPU adapter")]
    NoAdapter,
    /// The only adapter is a software renderer and software was not allowed.
    #[error("the only GPU adapter is {0}, a software renderer on the CPU cores")]
    SoftwareOnly(String),
    #[error("{0}")]
    Device(String),
}

/// Keeps the Vulkan loader's display probing quiet: Mesa's device-select
/// layer connects to Wayland and X to learn the display's GPU, and prints
/// `XDG_RUNTIME_DIR is invalid` where there is none. A compute-only tool
/// has no display; `NODEVICE_SELECT=1` turns the layer off (unless the user
/// set it). Call it before any thread starts (it sets an environment
/// variable): `taut`'s `main` does.
pub fn quiet_display_probing() {
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY-equivalent: called at the start of `main`, single-threaded.
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

pub struct GpuBackend {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    pipes: Pipelines,
    state: Mutex<Option<StudyBuffers>>,
    timings: Mutex<Timings>,
    split: std::sync::atomic::AtomicBool,
}

/// Storage/uniform binding-layout entry for binding `i`.
fn entry(i: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: i,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// One kernel's source turned into a pipeline and its bind-group layout,
/// the layout read off the shader itself ([`bindings`]).
fn pipeline(
    device: &wgpu::Device,
    label: &str,
    source: &str,
) -> Result<(wgpu::ComputePipeline, wgpu::BindGroupLayout), String> {
    let full = encode::wgsl_source(source);
    let kinds = bindings(&full).map_err(|e| format!("{label}.wgsl: {e}"))?;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(full.into()),
    });
    let entries: Vec<_> = kinds
        .iter()
        .enumerate()
        .map(|(i, k)| entry(i as u32, *k))
        .collect();
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &entries,
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    Ok((p, bgl))
}

/// The buffer bindings of a kernel (its whole source, prelude included),
/// in binding order, from naga's reflection of it: `var<uniform>` →
/// uniform, `var<storage, read>` → read-only storage, `read_write` →
/// writable storage. Every binding is in group 0 and they are numbered
/// 0, 1, … without gaps (the order the dispatch binds its buffers in).
pub fn bindings(source: &str) -> Result<Vec<wgpu::BufferBindingType>, String> {
    use naga::AddressSpace as S;
    use wgpu::BufferBindingType as B;
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    let mut found: Vec<(u32, B)> = Vec::new();
    for (_, g) in module.global_variables.iter() {
        let Some(rb) = &g.binding else { continue };
        let name = g.name.as_deref().unwrap_or("?");
        if rb.group != 0 {
            return Err(format!("`{name}` is in group {}, not 0", rb.group));
        }
        let kind = match g.space {
            S::Uniform => B::Uniform,
            S::Storage { access } => B::Storage {
                read_only: !access.contains(naga::StorageAccess::STORE),
            },
            other => return Err(format!("`{name}`: a binding in {other:?}, not a buffer")),
        };
        found.push((rb.binding, kind));
    }
    found.sort_by_key(|(b, _)| *b);
    for (i, (b, _)) in found.iter().enumerate() {
        if *b != i as u32 {
            return Err(format!(
                "bindings {:?} are not 0, 1, … in order",
                found.iter().map(|f| f.0).collect::<Vec<_>>()
            ));
        }
    }
    Ok(found.into_iter().map(|(_, k)| k).collect())
}

impl GpuBackend {
    /// Opens the best adapter wgpu finds: a hardware one (discrete, then
    /// integrated, then any other that is not a CPU renderer), else, only
    /// with `allow_software`, a software renderer (lavapipe/llvmpipe,
    /// SwiftShader, WARP: wgpu's [`wgpu::DeviceType::Cpu`]), which runs on the
    /// same cores as the CPU engine and is several times slower than it.
    pub fn open_with(allow_software: bool) -> Result<GpuBackend, OpenError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu | wgpu::DeviceType::Other => 2,
            wgpu::DeviceType::Cpu => 3,
        };
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let adapter = match adapters.into_iter().next() {
            None => return Err(OpenError::NoAdapter),
            Some(a) if a.get_info().device_type == wgpu::DeviceType::Cpu && !allow_software => {
                return Err(OpenError::SoftwareOnly(a.get_info().name))
            }
            Some(a) => a,
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let mut used = limits.clone();
        if let Some(v) = std::env::var_os(MAX_BINDING_VAR) {
            // a value that is not a byte count is an error, not a silent no-cap
            let cap = v
                .to_str()
                .and_then(|v| v.trim().parse::<u64>().ok())
                .filter(|c| *c > 0)
                .ok_or_else(|| {
                    OpenError::Device(format!(
                        "{MAX_BINDING_VAR}={v:?} is not a positive number of bytes"
                    ))
                })?;
            used.max_storage_buffer_binding_size = used.max_storage_buffer_binding_size.min(cap);
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("taut"),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| OpenError::Device(format!("cannot open a device on {}: {e}", info.name)))?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let kernel = |label: &str, source: &str| {
            pipeline(&device, label, source).map_err(|e| {
                OpenError::Device(format!("the kernels do not compile on {}: {e}", info.name))
            })
        };
        let (geo, geo_layout) = kernel("geometry", GEOMETRY_WGSL)?;
        let (pts, pts_layout) = kernel("points", POINTS_WGSL)?;
        let (red, red_layout) = kernel("reduce", REDUCE_WGSL)?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(OpenError::Device(format!(
                "the kernels do not compile on {}: {e}",
                info.name
            )));
        }
        Ok(GpuBackend {
            device,
            queue,
            info,
            limits: used,
            pipes: Pipelines {
                geo,
                geo_layout,
                pts,
                pts_layout,
                red,
                red_layout,
            },
            state: Mutex::new(None),
            timings: Mutex::new(Timings::default()),
            split: std::sync::atomic::AtomicBool::new(false),
        })
    }

    /// [`GpuBackend::open_with`], software renderers included (what
    /// `--backend gpu` and the GPU tests use).
    pub fn open() -> Result<GpuBackend, String> {
        Self::open_with(true).map_err(|e| e.to_string())
    }

    /// The device and queue (for tests that run their own shaders on the
    /// adapter the engine opened).
    pub fn device_and_queue(&self) -> (&wgpu::Device, &wgpu::Queue) {
        (&self.device, &self.queue)
    }

    /// Whether the adapter is a software renderer (lavapipe), which cuts
    /// an invocation's loops short past [`SOFTWARE_LOOP_BUDGET`].
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// Name, backend and driver of the adapter, for the user and the manifest.
    pub fn adapter(&self) -> String {
        format!(
            "{} ({:?}, {:?}, driver {} {})",
            self.info.name,
            self.info.backend,
            self.info.device_type,
            self.info.driver,
            self.info.driver_info
        )
    }

    /// Whether the kernels can evaluate `study` at all (else: why not); see
    /// [`GpuBackend::fits`] for this adapter's limits.
    pub fn supports(study: &Study) -> Result<(), String> {
        encode(study).map(|_| ())
    }

    /// Whether `study`'s geometry table fits this adapter's storage binding
    /// (a few geometries per dispatch) and, on a software adapter, one
    /// point's loops fit its loop budget ([`SOFTWARE_LOOP_BUDGET`]); else
    /// which limit it exceeds.
    pub fn fits(&self, study: &Study) -> Result<(), String> {
        let lay = table::TableLayout::of(study)?;
        let binding = self.binding_limit();
        if 3 * lay.bytes() > binding {
            return Err(format!(
                "a geometry's table takes {} bytes ({} facet rows of {} words); three of them exceed the adapter's max_storage_buffer_binding_size of {binding} bytes{}",
                lay.bytes(),
                lay.facet_rows(),
                lay.facet_row,
                if std::env::var_os(MAX_BINDING_VAR).is_some() {
                    format!(" (capped by {MAX_BINDING_VAR})")
                } else {
                    String::new()
                }
            ));
        }
        let loops = lay.point_loop_iterations();
        if self.is_software() && loops > SOFTWARE_LOOP_BUDGET {
            return Err(format!(
                "a point's loops run up to {loops} iterations ({} facet rows × {} words), more than the {SOFTWARE_LOOP_BUDGET} a software adapter lets one invocation run before it silently ends its loops",
                lay.facet_rows(),
                1 + lay.nt
            ));
        }
        Ok(())
    }

    /// Largest storage binding the engine uses (bytes).
    fn binding_limit(&self) -> u64 {
        self.limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
    }

    pub fn timings(&self) -> Timings {
        *self.timings.lock().expect("timings")
    }

    /// Submits the passes and the reductions apart and times them apart
    /// (for the benchmark; costs one more wait per dispatch).
    pub fn split_timings(&self, on: bool) {
        self.split.store(on, std::sync::atomic::Ordering::Relaxed);
    }

    pub fn reset_timings(&self) {
        *self.timings.lock().expect("timings") = Timings::default();
    }

    /// Most points one dispatch may cover, from the adapter's limits: the
    /// values, and the table of the geometries they touch (at most
    /// `len / T + 2`), must each fit one storage binding.
    fn max_dispatch_points(&self, enc: &Encoded, nmetrics: u64) -> u64 {
        let binding = self.binding_limit();
        let by_values = binding / (4 * nmetrics.max(1));
        let geometries = (binding / enc.layout.bytes()).saturating_sub(2).max(1);
        let by_table = geometries.saturating_mul(enc.t_count);
        let by_groups = self.limits.max_compute_workgroups_per_dimension as u64 * WG * 1024;
        by_values.min(by_table).min(by_groups).clamp(1, 1 << 22)
    }

    fn storage(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16),
            usage,
            mapped_at_creation: false,
        })
    }

    /// Copies `src[..size]` to the host.
    fn read_back(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        src: &wgpu::Buffer,
        size: u64,
    ) -> wgpu::Buffer {
        let staging = self.storage(
            "staging",
            size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        encoder.copy_buffer_to_buffer(src, 0, &staging, 0, size.div_ceil(4) * 4);
        staging
    }

    /// Waits until the device has done everything submitted.
    fn wait(&self) -> Result<(), BackendError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| BackendError::Device(format!("device lost or timed out: {e}")))
    }

    fn map(&self, b: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, BackendError> {
        let slice = b.slice(..size.max(16));
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| BackendError::Device("readback callback lost".into()))?
            .map_err(|e| BackendError::Device(format!("readback failed: {e}")))?;
        let v = slice
            .get_mapped_range()
            .map_err(|e| BackendError::Device(format!("readback failed: {e:?}")))?[..size as usize]
            .to_vec();
        b.unmap();
        Ok(v)
    }
}

impl Backend for GpuBackend {
    fn describe(&self) -> String {
        format!("gpu: {} (f32)", self.adapter())
    }

    fn name(&self) -> &'static str {
        "gpu"
    }

    fn eval_chunk_into(
        &self,
        study: &Study,
        chunk: Chunk,
        sink: &mut dyn FieldSink,
    ) -> Result<Vec<Vec<Agg>>, BackendError> {
        let mut state = self
            .state
            .lock()
            .map_err(|_| BackendError::Device("GPU state poisoned".into()))?;
        if state.as_ref().is_none_or(|s| s.hash != study.hash) {
            let enc = encode(study).map_err(BackendError::Device)?;
            self.fits(study).map_err(BackendError::Device)?;
            let mk = |label: &str, bytes: &[u8]| {
                self.device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(label),
                        contents: if bytes.is_empty() { &[0u8; 16] } else { bytes },
                        usage: wgpu::BufferUsages::STORAGE,
                    })
            };
            let cfg = mk("cfg", bytemuck::cast_slice(&enc.cfg));
            let data = mk("data", bytemuck::cast_slice(&enc.data));
            *state = Some(StudyBuffers {
                hash: study.hash.clone(),
                enc,
                cfg,
                data,
            });
        }
        let sb = state.as_ref().expect("set above");
        let evaluated = study.evaluated();
        let nmetrics = evaluated.len() as u64;
        let step = self.max_dispatch_points(&sb.enc, nmetrics);
        let mut fields: Vec<FieldData> = study
            .fields
            .iter()
            .map(|_| FieldData::new(study.dtype, (chunk.end - chunk.start) as usize))
            .collect();
        let mut reductions: Vec<Vec<Agg>> = vec![Vec::new(); study.reductions.len()];
        let order = study.internal_order();
        let mut s = chunk.start;
        while s < chunk.end {
            let e = (s + step).min(chunk.end);
            let sub = self.eval_range(study, sb, s, e)?;
            let t_host = Instant::now();
            // f64 values of the points the kernel handed over
            let cpu_vals: Vec<Vec<Vec<f64>>> = sub
                .cpu_points
                .iter()
                .map(|&l| eval_values(study, sub.start + l as u64, sub.start + l as u64 + 1))
                .collect();
            let slot = |m: &taut_core::study::Metric| {
                evaluated.iter().position(|e| e == m).expect("evaluated")
            };
            let metric_values = |mi: usize| -> Vec<f64> {
                let vf = sub.values_f32.as_ref().expect("values read back");
                let gslot = sb.enc.slot_of[mi] as usize;
                let mut v: Vec<f64> = vf[gslot * sub.len as usize..(gslot + 1) * sub.len as usize]
                    .iter()
                    .map(|&x| if x >= BIG { f64::INFINITY } else { x as f64 })
                    .collect();
                for (p, cv) in sub.cpu_points.iter().zip(&cpu_vals) {
                    v[*p as usize] = cv[mi][0];
                }
                v
            };
            for (fi, f) in study.fields.iter().enumerate() {
                fields[fi].extend(&metric_values(slot(f)));
            }
            for (ri, r) in study.reductions.iter().enumerate() {
                let kept = kept_axes(study, &r.over);
                match (&sub.runs[ri], sub.first_lens[ri]) {
                    (Some(runs), Some(first_len)) => {
                        let run_len = run_len(study, &order, r);
                        for (k, ra) in runs.iter().enumerate() {
                            let lo = if k == 0 {
                                0
                            } else {
                                first_len + (k as u64 - 1) * run_len
                            };
                            let od = Odometer::new(&study.axes, &order, sub.start + lo);
                            let mut a = Agg::new(od.flat_in(&study.axes, &kept));
                            a.points = ra.points as u64;
                            a.numeric = ra.numeric as u64;
                            a.feasible = ra.feasible as u64;
                            if ra.numeric > 0 {
                                a.sum = ra.sum as f64;
                                a.min = ra.min_v as f64;
                                a.max = if ra.max_v >= BIG {
                                    f64::INFINITY
                                } else {
                                    ra.max_v as f64
                                };
                            }
                            reductions[ri].push(a);
                        }
                        let mi = slot(&r.metric);
                        for (p, cv) in sub.cpu_points.iter().zip(&cpu_vals) {
                            let od = Odometer::new(&study.axes, &order, sub.start + *p as u64);
                            let mut a = Agg::new(od.flat_in(&study.axes, &kept));
                            a.push(r.metric, cv[mi][0]);
                            reductions[ri].push(a);
                        }
                    }
                    _ => {
                        let v = metric_values(slot(&r.metric));
                        reductions[ri].extend(reduce_values(study, r, sub.start, &v));
                    }
                }
            }
            let mut t = self.timings.lock().expect("timings");
            t.dispatch_seconds += sub.dispatch;
            t.pass_seconds += sub.pass_seconds;
            t.reduce_seconds += sub.dispatch - sub.pass_seconds;
            t.transfer_seconds += sub.transfer;
            t.host_seconds += t_host.elapsed().as_secs_f64();
            t.table_seconds += sub.host_table;
            t.host_tables += sub.host_tables;
            t.points += sub.len;
            t.cpu_points += sub.cpu_points.len() as u64;
            s = e;
        }
        for (fi, f) in fields.iter().enumerate() {
            sink.put(fi, f)?;
        }
        Ok(reductions)
    }
}
