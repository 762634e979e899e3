//! One range of points through the device in one submission: the
//! geometry table (pass 1 on the device, or the host's records), the
//! points pass, the reduction passes and the read-backs
//! ([`GpuBackend::eval_range`]; chunks are cut into ranges by
//! `eval_chunk_into` in `lib.rs`).

use super::*;

impl GpuBackend {
    /// Evaluates internal points `start..end` in one submission: the
    /// range's geometry table ([`Self::table_pass`]), the points pass, the
    /// reduction passes ([`Self::run_passes`]) and the read-backs
    /// ([`Self::read_results`]). The buffers each step makes live in what
    /// it returns until the submission has completed.
    pub(crate) fn eval_range(
        &self,
        study: &Study,
        sb: &StudyBuffers,
        start: u64,
        end: u64,
    ) -> Result<SubResult, BackendError> {
        use wgpu::BufferUsages as U;
        let len = end - start;
        let enc = &sb.enc;
        let nmetrics = enc.pts.nmetrics as u64;
        let max_groups = self.limits.max_compute_workgroups_per_dimension as u64;
        // the geometries this range touches, and its first point's offset in the first
        let t = enc.t_count;
        let (g_first, g_last) = (start / t, (end - 1) / t);
        let geometries = g_last - g_first + 1;
        let t_up = Instant::now();
        let order = study.internal_order();
        let table = self.table_pass(study, &order, sb, g_first, geometries);
        let mut hdr = enc.pts;
        // rows of geometries when each has at least a workgroup of points
        // (and they fit one dispatch dimension), else straight through
        let (gx, gy) = if t >= WG && geometries <= max_groups {
            hdr.by_geometry = 1;
            (t.div_ceil(WG), geometries)
        } else {
            self.grid(len)
        };
        hdr.chunk_len = len as u32;
        hdr.groups_x = gx as u32;
        hdr.r0 = (start - g_first * t) as u32;
        let header = self.uniform("points header", bytemuck::bytes_of(&hdr));
        let out = self.storage("values", 4 * nmetrics * len, U::STORAGE | U::COPY_SRC);
        let status = self.storage("status", 4 * len, U::STORAGE | U::COPY_SRC);
        let list = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("cpu list"),
                contents: bytemuck::cast_slice(&vec![0u32; len as usize + 1]),
                usage: U::STORAGE | U::COPY_SRC,
            });
        let mut upload = t_up.elapsed().as_secs_f64() - table.host_seconds;

        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let pts_bg = self.bind(
            &self.pipes.pts_layout,
            &[&header, &table.table, &sb.data, &out, &status, &list],
        );
        let runs = self.run_passes(study, &order, enc, start..end, &out, &status);

        let t_disp = Instant::now();
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            if let Some(g) = &table.device_pass {
                pass.set_pipeline(&self.pipes.geo);
                pass.set_bind_group(0, &g.bind, &[]);
                pass.dispatch_workgroups(g.groups.0 as u32, g.groups.1 as u32, 1);
            }
            pass.set_pipeline(&self.pipes.pts);
            pass.set_bind_group(0, &pts_bg, &[]);
            pass.dispatch_workgroups(gx as u32, gy as u32, 1);
        }
        let mut pass_seconds = 0.0;
        if self.split.load(std::sync::atomic::Ordering::Relaxed) {
            self.queue.submit([encoder.finish()]);
            self.wait()?;
            pass_seconds = t_disp.elapsed().as_secs_f64();
            encoder = self.device.create_command_encoder(&Default::default());
        }
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            for r in runs.iter().flatten() {
                pass.set_pipeline(&self.pipes.red);
                pass.set_bind_group(0, &r.bind, &[]);
                pass.dispatch_workgroups(r.groups_x as u32, r.nruns.div_ceil(r.groups_x) as u32, 1);
            }
        }
        self.queue.submit([encoder.finish()]);
        self.wait()?;
        let dispatch = t_disp.elapsed().as_secs_f64();
        if let Some(e) = pollster::block_on(oom.pop()) {
            return Err(BackendError::Device(format!("out of GPU memory: {e}")));
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(BackendError::Device(format!("GPU validation error: {e}")));
        }

        let t_read = Instant::now();
        let need_values = !study.fields.is_empty() || runs.iter().any(Option::is_none);
        let read = self.read_results(&list, need_values.then_some(&out), nmetrics, len, &runs)?;
        upload += t_read.elapsed().as_secs_f64();
        Ok(SubResult {
            start,
            len,
            cpu_points: read.cpu_points,
            values_f32: read.values,
            runs: read.runs,
            first_lens: runs
                .iter()
                .map(|r| r.as_ref().map(|r| r.first_len))
                .collect(),
            dispatch,
            pass_seconds,
            transfer: upload,
            host_table: table.host_seconds,
            host_tables: if table.device_pass.is_none() {
                geometries
            } else {
                0
            },
        })
    }

    /// A 2-D dispatch of `items` invocations: (workgroups along x, along y).
    fn grid(&self, items: u64) -> (u64, u64) {
        let max_groups = self.limits.max_compute_workgroups_per_dimension as u64;
        let groups = items.div_ceil(WG);
        let gx = groups.min(max_groups).max(1);
        (gx, groups.div_ceil(gx))
    }

    fn uniform(&self, label: &str, contents: &[u8]) -> wgpu::Buffer {
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::UNIFORM,
            })
    }

    /// A bind group of `bufs` at bindings 0, 1, … of `layout`.
    fn bind(&self, layout: &wgpu::BindGroupLayout, bufs: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        let entries: Vec<_> = bufs
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout,
            entries: &entries,
        })
    }

    /// The geometry table of geometries `g_first..g_first + geometries`:
    /// a buffer pass 1 fills on the device, or the host's f64 records
    /// uploaded when the device cannot model the networks.
    fn table_pass(
        &self,
        study: &Study,
        order: &[usize],
        sb: &StudyBuffers,
        g_first: u64,
        geometries: u64,
    ) -> TablePass {
        let enc = &sb.enc;
        match &enc.device_pass1 {
            Ok(()) => {
                let od = Odometer::new(&study.axes, order, g_first * enc.t_count);
                let mut h = enc.geo;
                h.count = geometries as u32;
                let groups = self.grid(geometries);
                h.groups_x = groups.0 as u32;
                for (k, &d) in od.idx.iter().enumerate() {
                    h.start_digits[k / 4][k % 4] = d as u32;
                }
                let table = self.storage(
                    "table",
                    geometries * enc.layout.bytes(),
                    wgpu::BufferUsages::STORAGE,
                );
                let header = self.uniform("geometry header", bytemuck::bytes_of(&h));
                let bind = self.bind(
                    &self.pipes.geo_layout,
                    &[&header, &sb.cfg, &sb.data, &table],
                );
                TablePass {
                    table,
                    device_pass: Some(DevicePass {
                        _header: header,
                        bind,
                        groups,
                    }),
                    host_seconds: 0.0,
                }
            }
            Err(_) => {
                let t_host = Instant::now();
                let records = table::cpu_records(study, &enc.layout, g_first, geometries);
                let host_seconds = t_host.elapsed().as_secs_f64();
                let table = self
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("table"),
                        contents: bytemuck::cast_slice(&records),
                        usage: wgpu::BufferUsages::STORAGE,
                    });
                TablePass {
                    table,
                    device_pass: None,
                    host_seconds,
                }
            }
        }
    }

    /// The reduction passes over the internal `points`: per
    /// reduction, runs of the trailing internal axes it covers, aggregated
    /// on the device (`None`: its runs are shorter than [`MIN_GPU_RUN`] and
    /// the host reduces the values).
    fn run_passes(
        &self,
        study: &Study,
        order: &[usize],
        enc: &Encoded,
        points: std::ops::Range<u64>,
        out: &wgpu::Buffer,
        status: &wgpu::Buffer,
    ) -> Vec<Option<GpuRun>> {
        let (start, len) = (points.start, points.end - points.start);
        let evaluated = study.evaluated();
        study
            .reductions
            .iter()
            .map(|r| {
                let run_len = run_len(study, order, r);
                if run_len < MIN_GPU_RUN {
                    return None;
                }
                let first_len = run_len - start % run_len;
                let nruns = if len <= first_len {
                    1
                } else {
                    1 + (len - first_len).div_ceil(run_len)
                };
                let groups_x = nruns
                    .min(self.limits.max_compute_workgroups_per_dimension as u64)
                    .max(1);
                let mi = evaluated
                    .iter()
                    .position(|m| *m == r.metric)
                    .expect("evaluated");
                let rh = RunHeader {
                    chunk_len: len as u32,
                    run_len: run_len.min(u32::MAX as u64) as u32,
                    first_len: first_len.min(len) as u32,
                    nruns: nruns as u32,
                    slot: enc.slot_of[mi],
                    rule: encode::rule_code(r.metric.feasible_rule()),
                    groups_x: groups_x as u32,
                    _pad: 0,
                };
                let header = self.uniform("run header", bytemuck::bytes_of(&rh));
                let aggs = self.storage(
                    "runs",
                    32 * nruns,
                    wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                );
                let bind = self.bind(&self.pipes.red_layout, &[&header, out, status, &aggs]);
                Some(GpuRun {
                    nruns,
                    groups_x,
                    first_len: first_len.min(len),
                    aggs,
                    bind,
                    _header: header,
                })
            })
            .collect()
    }

    /// Reads back the list of points handed to the host, the values (when
    /// `out` is given: fields or host reductions need them) and each
    /// device reduction's run aggregates.
    fn read_results(
        &self,
        list: &wgpu::Buffer,
        out: Option<&wgpu::Buffer>,
        nmetrics: u64,
        len: u64,
        runs: &[Option<GpuRun>],
    ) -> Result<ReadBack, BackendError> {
        let mut encoder = self.device.create_command_encoder(&Default::default());
        let list_st = self.read_back(&mut encoder, list, 4 * (len + 1));
        let out_st = out.map(|o| self.read_back(&mut encoder, o, 4 * nmetrics * len));
        let run_st: Vec<Option<wgpu::Buffer>> = runs
            .iter()
            .map(|r| {
                r.as_ref()
                    .map(|r| self.read_back(&mut encoder, &r.aggs, 32 * r.nruns))
            })
            .collect();
        self.queue.submit([encoder.finish()]);
        let list_bytes = self.map(&list_st, 4 * (len + 1))?;
        let list_u: &[u32] = bytemuck::cast_slice(&list_bytes);
        let count = list_u[0] as usize;
        let mut cpu_points: Vec<u32> = list_u[1..1 + count].to_vec();
        cpu_points.sort_unstable();
        let values = match &out_st {
            Some(b) => Some(bytemuck::cast_slice(&self.map(b, 4 * nmetrics * len)?).to_vec()),
            None => None,
        };
        let mut aggs: Vec<Option<Vec<RunAgg>>> = Vec::new();
        for (r, st) in runs.iter().zip(&run_st) {
            aggs.push(match (r, st) {
                (Some(r), Some(b)) => {
                    Some(bytemuck::cast_slice(&self.map(b, 32 * r.nruns)?).to_vec())
                }
                _ => None,
            });
        }
        Ok(ReadBack {
            cpu_points,
            values,
            runs: aggs,
        })
    }
}

/// Points of the longest run of trailing internal axes that reduction `r`
/// covers: consecutive points that fall in one reduction cell.
pub(crate) fn run_len(study: &Study, order: &[usize], r: &taut_core::study::Reduction) -> u64 {
    order
        .iter()
        .rev()
        .take_while(|a| r.over.contains(a))
        .map(|&a| study.axes[a].len() as u64)
        .product()
}

/// One reduction's run dispatch over a range of points.
struct GpuRun {
    /// Runs (reduction cells) the range touches.
    nruns: u64,
    /// Workgroups along x of its dispatch.
    groups_x: u64,
    /// Points of its first run that lie in the range.
    first_len: u64,
    /// Where the device writes one [`RunAgg`] per run.
    aggs: wgpu::Buffer,
    bind: wgpu::BindGroup,
    _header: wgpu::Buffer,
}

/// A range's geometry table: filled on the device by pass 1
/// (`device_pass`), or computed by the host in `host_seconds`.
struct TablePass {
    table: wgpu::Buffer,
    device_pass: Option<DevicePass>,
    host_seconds: f64,
}

/// Pass 1's dispatch: its bindings and workgroups (x, y).
struct DevicePass {
    _header: wgpu::Buffer,
    bind: wgpu::BindGroup,
    groups: (u64, u64),
}

/// What a range's read-back gives: the points the host evaluates, the f32
/// values, the run aggregates of each reduction.
struct ReadBack {
    cpu_points: Vec<u32>,
    values: Option<Vec<f32>>,
    runs: Vec<Option<Vec<RunAgg>>>,
}

/// What one range gave: the values, the host's points, timings.
pub(crate) struct SubResult {
    pub(crate) start: u64,
    pub(crate) len: u64,
    pub(crate) cpu_points: Vec<u32>,
    pub(crate) values_f32: Option<Vec<f32>>,
    pub(crate) runs: Vec<Option<Vec<RunAgg>>>,
    pub(crate) first_lens: Vec<Option<u64>>,
    pub(crate) dispatch: f64,
    pub(crate) pass_seconds: f64,
    pub(crate) transfer: f64,
    pub(crate) host_table: f64,
    pub(crate) host_tables: u64,
}
