//! Finishing a result: the reduction CSVs and the manifest, from the fold.

use super::*;

/// How the chunks were produced, for the manifest.
#[derive(Clone, Debug)]
pub struct RunInfo {
    pub backend: String,
    pub backend_detail: String,
    pub chunks_computed: u64,
    pub chunks_reused: u64,
    pub eval_seconds: f64,
    pub evaluated_points: u64,
}

/// Each reduction's file name and CSV text, from the fold of every chunk.
pub(super) fn reduction_texts(plan: &Plan, fold: &Fold) -> Vec<(String, String)> {
    plan.reductions
        .iter()
        .enumerate()
        .map(|(ri, r)| {
            let kept = kept_of(plan.axes.len(), &r.over);
            (
                plan.reduction_file(r),
                reduction_csv(plan, &kept, &r.ops, &fold.cells[ri]),
            )
        })
        .collect()
}

/// `--resume` of a finished result: every field chunk passed its CRC, so
/// what is left to check is the other files the manifest lists. Each
/// reduction CSV is regenerated from the journal's partials and rewritten
/// where it is missing or differs; the names rewritten are returned.
pub(super) fn repair_reductions(plan: &Plan, dir: &Path, fold: &Fold) -> Result<Vec<String>> {
    let mut fixed = Vec::new();
    for (file, csv) in reduction_texts(plan, fold) {
        let path = dir.join(&file);
        if std::fs::read(&path).ok().as_deref() != Some(csv.as_bytes()) {
            write_atomic(&path, csv.as_bytes()).map_err(RunError::io(IoOp::Write, &path))?;
            fixed.push(file);
        }
    }
    Ok(fixed)
}

/// Writes the reductions and the manifest of a result whose fields are in
/// place in `dir`, from the fold of every chunk's record.
pub fn finalize(
    plan: &Plan,
    dir: &Path,
    fold: &Fold,
    info: &RunInfo,
    wall: Instant,
) -> Result<Manifest> {
    let t_write = Instant::now();
    let (cells, infeasible) = (&fold.cells, &fold.infeasible);
    let mut field_entries = Vec::new();
    for (fi, m) in plan.fields.iter().enumerate() {
        field_entries.push(FieldEntry {
            name: m.name().to_string(),
            file: Plan::field_file(*m),
            dtype: match plan.dtype {
                Dtype::F32 => "float32".into(),
                Dtype::F64 => "float64".into(),
            },
            shape: plan.shape(),
            axes: plan.axes.iter().map(|a| a.name.clone()).collect(),
            infeasible: infeasible[fi],
        });
    }
    let mut red_entries = Vec::new();
    for (ri, (r, (file, csv))) in plan
        .reductions
        .iter()
        .zip(reduction_texts(plan, fold))
        .enumerate()
    {
        write_atomic(&dir.join(&file), csv.as_bytes())?;
        red_entries.push(ReductionEntry {
            metric: r.metric.name().to_string(),
            over: r.over.iter().map(|&a| plan.axes[a].name.clone()).collect(),
            ops: r.ops.iter().map(|o| o.name().to_string()).collect(),
            file,
            infeasible: cells[ri].iter().map(|c| c.points - c.numeric).sum(),
        });
    }
    let write_seconds = t_write.elapsed().as_secs_f64();
    let manifest = Manifest {
        taut_version: plan.taut_version.clone(),
        title: plan.title.clone(),
        study_path: plan.study_path.clone(),
        study_hash: plan.study_hash.clone(),
        inputs: plan.inputs.clone(),
        backend: info.backend.clone(),
        backend_detail: info.backend_detail.clone(),
        networks: plan.networks.clone(),
        axes: plan
            .axes
            .iter()
            .map(|a| AxisEntry {
                name: a.name.clone(),
                unit: a.unit.clone(),
                bind: a.bind.clone(),
                values: a.values.clone(),
                labels: (a.class == AxisClass::Network).then(|| plan.networks.clone()),
                label: a.label.clone(),
            })
            .collect(),
        fields: field_entries,
        reductions: red_entries,
        points: plan.points,
        chunks: plan.chunks,
        chunk_points: plan.chunk_points,
        chunks_computed: info.chunks_computed,
        chunks_reused: info.chunks_reused,
        eval_seconds: info.eval_seconds,
        write_seconds,
        wall_seconds: wall.elapsed().as_secs_f64(),
        points_per_second: info.evaluated_points as f64 / info.eval_seconds.max(1e-12),
        verify: None,
        ranking: None,
    };
    manifest.write(dir)?;
    Ok(manifest)
}

/// The CSV of one reduction: kept axis values (network names for the network
/// axis), the requested ops, then `points` and `infeasible` per cell.
/// Empty cells (no numeric value) print `nan` for max/min/mean.
pub(super) fn reduction_csv(plan: &Plan, kept: &[usize], ops: &[Op], cells: &[Agg]) -> String {
    let mut s = String::new();
    let mut head: Vec<String> = kept.iter().map(|&a| plan.axes[a].name.clone()).collect();
    head.extend(ops.iter().map(|o| o.name().to_string()));
    head.push("points".into());
    head.push("infeasible".into());
    s.push_str(&head.join(","));
    s.push('\n');
    let dims: Vec<usize> = kept.iter().map(|&a| plan.axes[a].len()).collect();
    for c in cells {
        let mut row = Vec::new();
        let mut r = c.cell as usize;
        let mut idx = vec![0; dims.len()];
        for k in (0..dims.len()).rev() {
            idx[k] = r % dims[k];
            r /= dims[k];
        }
        for (k, &a) in kept.iter().enumerate() {
            let ax = &plan.axes[a];
            row.push(if ax.class == AxisClass::Network {
                plan.networks[idx[k]].clone()
            } else {
                format!("{}", ax.values[idx[k]])
            });
        }
        for o in ops {
            let v = match o {
                Op::Max if c.numeric > 0 => c.max,
                Op::Min if c.numeric > 0 => c.min,
                Op::Mean if c.numeric > 0 => c.sum / c.numeric as f64,
                Op::FeasibleFraction => c.feasible as f64 / c.points.max(1) as f64,
                _ => f64::NAN,
            };
            row.push(format!("{v}"));
        }
        row.push(c.points.to_string());
        row.push((c.points - c.numeric).to_string());
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}
