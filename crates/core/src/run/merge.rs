//! `taut merge`: shard directories joined into one result, byte for byte.

use super::*;

/// Joins shard directories into `out`: every chunk must be finished and
/// intact in one of them. Each chunk's bytes are copied from its shard's
/// field files to the same offsets in `out`'s, checked against their
/// journal checksum on the way; a chunk that fails is an error naming it.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Manifest> {
    let wall = Instant::now();
    let first = dirs.first().ok_or(RunError::NoDirectories)?;
    let plan = read_plan(first)?.ok_or_else(|| RunError::NotATautResult { dir: first.clone() })?;
    let mut eval_seconds = 0.0;
    let mut computed = 0;
    let mut backends = Vec::new();
    // Per chunk: the first directory whose journal records it, and the record.
    let mut source: Vec<Option<(usize, Record)>> = vec![None; plan.chunks as usize];
    let mut sources = Vec::new();
    for (di, d) in dirs.iter().enumerate() {
        let p = read_plan(d)?.ok_or_else(|| RunError::NotATautResult { dir: d.clone() })?;
        if !p.same_work(&plan) {
            return Err(RunError::MergeOtherStudy {
                dir: d.clone(),
                first: first.clone(),
                why: plan.difference(&p),
            });
        }
        for e in std::fs::read_dir(d)?.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with("shard-") && name.ends_with(".json") {
                let v: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(e.path())?)?;
                eval_seconds += v["eval_seconds"].as_f64().unwrap_or(0.0);
                computed += v["chunks_computed"].as_u64().unwrap_or(0);
                if let Some(b) = v["backend"].as_str() {
                    if !backends.contains(&b.to_string()) {
                        backends.push(b.to_string());
                    }
                }
            }
        }
        let jpath = journal_path(d);
        let contents = match std::fs::read(&jpath) {
            Ok(b) => journal::decode(&b, &plan.identity()).map_err(|why| RunError::Journal {
                path: jpath.clone(),
                why,
            })?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Default::default(),
            Err(e) => return Err(RunError::io(IoOp::Access, &jpath)(e)),
        };
        for rec in contents.records {
            if let Some(slot @ None) = source.get_mut(rec.index as usize) {
                *slot = Some((di, rec));
            }
        }
        sources.push(FieldFiles::open_read(d, &plan)?);
    }
    let missing: Vec<u64> = (0..plan.chunks)
        .filter(|&c| source[c as usize].is_none())
        .collect();
    if !missing.is_empty() {
        return Err(RunError::ShardsMissing {
            missing,
            total: plan.chunks,
        });
    }
    if out.is_dir() {
        check_out_dir(out, &plan)?; // before the lock file, as in `prepare_dir`
    }
    std::fs::create_dir_all(out).map_err(RunError::io(IoOp::Create, out))?;
    let _lock = DirLock::acquire(out)?;
    check_out_dir(out, &plan)?;
    write_atomic(
        &out.join("plan.json"),
        serde_json::to_string_pretty(&plan)?.as_bytes(),
    )?;
    if let Ok(text) = std::fs::read(first.join("study.toml")) {
        write_atomic(&out.join("study.toml"), &text)?;
    }
    let dst = FieldFiles::open(out, &plan, true)?;
    let mut fold = Fold::new(&plan);
    let mut jbytes = journal::header(&plan.identity());
    let mut buf = Vec::new();
    for (c, slot) in source.into_iter().enumerate() {
        let (di, rec) = slot.expect("no chunk is missing");
        let (start, end) = chunk_range(&plan, c as u64);
        let chunk_runs = runs(&plan, start, end);
        if rec.fields.len() != plan.fields.len() {
            return Err(RunError::RecordMismatch {
                dir: dirs[di].clone(),
                chunk: c as u64,
            });
        }
        for (fi, sum) in rec.fields.iter().enumerate() {
            sources[di].read(fi, &chunk_runs, &mut buf)?;
            if crc32fast::hash(&buf) != sum.crc {
                return Err(RunError::ChunkChecksum {
                    file: sources[di].path(fi).to_path_buf(),
                    journal: journal_path(&dirs[di]),
                    chunk: c as u64,
                });
            }
            dst.write(fi, &chunk_runs, &buf)?;
        }
        jbytes.extend(journal::encode(&rec));
        fold.add(rec)?;
    }
    dst.sync()?;
    write_atomic(&journal_path(out), &jbytes)?;
    let info = RunInfo {
        backend: if backends.is_empty() {
            "unknown".into()
        } else {
            backends.join("+")
        },
        backend_detail: format!("merged from {} directories", dirs.len()),
        chunks_computed: computed,
        chunks_reused: 0,
        eval_seconds,
        evaluated_points: plan.points,
    };
    finalize(&plan, out, &fold, &info, wall)
}
