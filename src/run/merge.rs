//! `taut merge`: shard directories joined into one result, byte for byte.

use super::*;

/// Joins shard directories into `out`: every chunk must be finished and
/// intact in one of them. Each chunk's bytes are copied from its shard's
/// field files to the same offsets in `out`'s, checked against their
/// journal checksum on the way; a chunk that fails is an error naming it.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Manifest> {
    let wall = Instant::now();
    let first = dirs
        .first()
        .ok_or_else(|| anyhow!("taut merge needs at least one directory"))?;
    let plan = read_plan(first)?
        .ok_or_else(|| anyhow!("{} is not a taut result (no plan.json)", first.display()))?;
    let mut eval_seconds = 0.0;
    let mut computed = 0;
    let mut backends = Vec::new();
    // Per chunk: the first directory whose journal records it, and the record.
    let mut source: Vec<Option<(usize, Record)>> = vec![None; plan.chunks as usize];
    let mut sources = Vec::new();
    for (di, d) in dirs.iter().enumerate() {
        let p = read_plan(d)?
            .ok_or_else(|| anyhow!("{} is not a taut result (no plan.json)", d.display()))?;
        if !p.same_work(&plan) {
            bail!(
                "{} holds another study than {} ({})",
                d.display(),
                first.display(),
                plan.difference(&p)
            );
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
            Ok(b) => journal::decode(&b, &plan.identity())
                .map_err(|e| anyhow!("{}: {e}", jpath.display()))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Default::default(),
            Err(e) => bail!("{}: {e}", jpath.display()),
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
        let show: Vec<String> = missing.iter().take(10).map(|c| c.to_string()).collect();
        bail!(
            "{} of {} chunks are missing (e.g. {}); run the remaining shards first",
            missing.len(),
            plan.chunks,
            show.join(", ")
        );
    }
    if out.is_dir() {
        check_out_dir(out, &plan)?; // before the lock file, as in `prepare_dir`
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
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
            bail!(
                "{}: chunk {c}'s journal record does not match the plan",
                dirs[di].display()
            );
        }
        for (fi, sum) in rec.fields.iter().enumerate() {
            sources[di].read(fi, &chunk_runs, &mut buf)?;
            if crc32fast::hash(&buf) != sum.crc {
                bail!(
                    "{}: chunk {c} does not match its checksum in {}; rerun that shard with `--resume`",
                    sources[di].path(fi).display(),
                    journal_path(&dirs[di]).display()
                );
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
