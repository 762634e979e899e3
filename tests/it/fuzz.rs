//! Fuzzing the parsers and the result-file decoders with mutated copies of
//! what taut ships and writes: the study files of `studies/`, the network
//! TOML of every built-in plant, the CASPR models (bodies and cables XML)
//! of `studies/models/` and crates/multibody's tests, and a finished result directory (its
//! manifest, plan, journal and `.npy` field). Every mutant must give a
//! value or an error that names the file — never a panic or an abort.
//!
//! Cases per target: `TAUT_FUZZ_CASES` (default 200, so CI spends a few
//! seconds here; run with e.g. `TAUT_FUZZ_CASES=5000` for a longer search).

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use taut::study::Study;

fn cases() -> u32 {
    std::env::var("TAUT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

/// Replacements for a number: non-finite, extreme, tiny, negative, huge
/// integers and things that are not numbers at all.
const NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-0.0",
    "1e-320",
    "1e13",
    "-1",
    "99999999999999999999",
    "4294967297",
    "\"7\"",
    "[]",
    "{}",
];

/// One mutation of a text (seeded by `pos`, `pick`).
fn mutate_text(src: &str, kind: u8, pos: usize, pick: usize) -> String {
    let lines: Vec<&str> = src.lines().collect();
    let line = pos % lines.len().max(1);
    match kind % 7 {
        // a number token replaced
        0 | 1 => {
            let spans: Vec<(usize, usize)> = number_spans(src);
            if spans.is_empty() {
                return src.to_string();
            }
            let (a, b) = spans[pos % spans.len()];
            format!(
                "{}{}{}",
                &src[..a],
                NUMBERS[pick % NUMBERS.len()],
                &src[b..]
            )
        }
        2 => lines
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != line)
            .map(|(_, l)| *l)
            .collect::<Vec<_>>()
            .join("\n"),
        3 => {
            let mut v = lines.clone();
            v.insert(line, lines.get(line).copied().unwrap_or(""));
            v.join("\n")
        }
        4 => {
            let mut cut = pos % (src.len() + 1);
            while !src.is_char_boundary(cut) {
                cut -= 1;
            }
            src[..cut].to_string()
        }
        5 => {
            let mut b = src.as_bytes().to_vec();
            if !b.is_empty() {
                let i = pos % b.len();
                let set = b"[]{}=,\"#\n 0.-e";
                b[i] = set[pick % set.len()];
            }
            String::from_utf8_lossy(&b).into_owned()
        }
        _ => {
            let mut v = lines.clone();
            v.insert(
                line,
                [
                    "[[axes]]",
                    "[torque_box]",
                    "[[reduce]]",
                    "[[plot]]",
                    "[layouts]",
                ][pick % 5],
            );
            v.join("\n")
        }
    }
}

/// Byte ranges of the number literals of a TOML text.
fn number_spans(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word =
            i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        if starts && !after_word {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"._eE+-".contains(&b[i])) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn shipped_studies() -> &'static Vec<(PathBuf, String)> {
    static S: OnceLock<Vec<(PathBuf, String)>> = OnceLock::new();
    S.get_or_init(|| {
        let mut v: Vec<(PathBuf, String)> = std::fs::read_dir("studies")
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .map(|p| {
                let t = std::fs::read_to_string(&p).unwrap();
                (p, t)
            })
            .collect();
        v.sort();
        v
    })
}

fn builtin_networks() -> &'static Vec<(String, String)> {
    static S: OnceLock<Vec<(String, String)>> = OnceLock::new();
    S.get_or_init(|| {
        let mut v = Vec::new();
        for (name, _) in taut::model::builtin::PLANTS {
            let net: taut::model::AnyNetwork = taut::model::builtin::by_name(name).unwrap().into();
            v.push((
                name.to_string(),
                taut::model::file::any_to_toml(&net).unwrap(),
            ));
        }
        for (name, _) in taut::model::spatial::SPATIAL_PLANTS {
            let net: taut::model::AnyNetwork = taut::model::spatial::by_name(name).unwrap().into();
            v.push((
                name.to_string(),
                taut::model::file::any_to_toml(&net).unwrap(),
            ));
        }
        v
    })
}

/// A finished result of a small study (fields, a reduction, the journal),
/// made once per test process.
fn reference_result() -> &'static Path {
    static D: OnceLock<tempfile::TempDir> = OnceLock::new();
    static R: OnceLock<PathBuf> = OnceLock::new();
    R.get_or_init(|| D.get_or_init(make_reference_result).path().join("result"))
}

fn make_reference_result() -> tempfile::TempDir {
    {
        let tmp = tempfile::tempdir().unwrap();
        let study_path = tmp.path().join("s.toml");
        std::fs::write(
            &study_path,
            "network = \"single-link-tensegrity\"\nmetrics = [\"s_inf\", \"s_ls\"]\nchunk_points = 20\n\n\
             [[axes]]\nname = \"theta\"\nbind = \"q.0\"\nrange = [30.0, 150.0]\nsteps = 7\nunit = \"deg\"\n\n\
             [[axes]]\nname = \"tau\"\nbind = \"tau.0\"\nrange = [-40.0, 40.0]\nsteps = 9\nunit = \"Nm\"\n\n\
             [[reduce]]\nmetric = \"s_inf\"\nover = [\"tau\"]\nops = [\"max\", \"mean\", \"feasible_fraction\"]\n",
        )
        .unwrap();
        let study = Study::load(&study_path).unwrap();
        let opts = taut::run::RunOptions {
            out: tmp.path().join("result"),
            shard: None,
            resume: false,
            quiet: true,
            max_points: 1 << 20,
            threads: Some(1),
        };
        taut::run::run_study(&study, &taut::engine::cpu::CpuBackend { threads: 1 }, &opts).unwrap();
        tmp
    }
}

const RESULT_FILES: &[&str] = &[
    "manifest.json",
    "plan.json",
    "journal.bin",
    "s_inf.npy",
    "s_inf_over_tau.csv",
];

/// One mutation of a binary file: a byte set, a truncation, or an
/// extension with garbage.
fn mutate_bytes(b: &[u8], kind: u8, pos: usize, pick: usize) -> Vec<u8> {
    let mut v = b.to_vec();
    match kind % 4 {
        0 if !v.is_empty() => {
            let i = pos % v.len();
            v[i] = (pick % 256) as u8;
        }
        // the first 128 bytes hold every header: hit them more often
        1 if !v.is_empty() => {
            let i = pos % v.len().min(128);
            v[i] ^= 1 << (pick % 8);
        }
        2 => v.truncate(pos % (v.len() + 1)),
        _ => v.extend((0..pick % 64).map(|k| (k * 37 + pos) as u8)),
    }
    v
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// The CASPR models taut ships and tests with: (bodies path, bodies text,
/// cables path, cables text).
fn caspr_models() -> &'static Vec<(PathBuf, String, PathBuf, String)> {
    static M: OnceLock<Vec<(PathBuf, String, PathBuf, String)>> = OnceLock::new();
    M.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut bodies: Vec<PathBuf> = Vec::new();
        for dir in [
            "crates/multibody/tests/models",
            "studies/models/cdpr8",
            "studies/models/arm4",
            "studies/models/point_xz",
        ] {
            for e in std::fs::read_dir(root.join(dir)).unwrap().flatten() {
                if e.path().to_string_lossy().ends_with("_bodies.xml") {
                    bodies.push(e.path());
                }
            }
        }
        bodies.sort();
        bodies
            .into_iter()
            .map(|b| {
                let c = taut_multibody::cables_beside(&b).unwrap();
                let (bt, ct) = (
                    std::fs::read_to_string(&b).unwrap(),
                    std::fs::read_to_string(&c).unwrap(),
                );
                (b, bt, c, ct)
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_studies_parse_or_fail_naming_the_file(
        which in any::<usize>(), kind in any::<u8>(), pos in any::<usize>(), pick in any::<usize>()
    ) {
        let studies = shipped_studies();
        let (path, text) = &studies[which % studies.len()];
        let src = mutate_text(text, kind, pos, pick);
        if let Err(e) = Study::parse(&src, Some(path)) {
            let msg = e.to_string();
            prop_assert!(msg.contains(&path.display().to_string()), "{msg}");
        }
    }

    #[test]
    fn mutated_networks_parse_or_fail_naming_the_file(
        which in any::<usize>(), kind in any::<u8>(), pos in any::<usize>(), pick in any::<usize>()
    ) {
        let nets = builtin_networks();
        let (name, text) = &nets[which % nets.len()];
        let src = mutate_text(text, kind, pos, pick);
        let origin = format!("fuzz/{name}.toml");
        if let Err(e) = taut::model::file::parse_any(&src, &origin, name) {
            let msg = e.to_string();
            prop_assert!(msg.contains(&origin), "{msg}");
        }
    }

    /// A mutated bodies or cables file of a CASPR model: a model or an
    /// error naming the file (and evaluating what loads never panics).
    #[test]
    fn mutated_caspr_models_load_or_fail_naming_the_file(
        which in any::<usize>(), kind in any::<u8>(), pos in any::<usize>(), pick in any::<usize>(),
        cables in any::<bool>()
    ) {
        let models = caspr_models();
        let (bp, bt, cp, ct) = &models[which % models.len()];
        let (bt, ct) = if cables {
            (bt.clone(), mutate_text(ct, kind, pos, pick))
        } else {
            (mutate_text(bt, kind, pos, pick), ct.clone())
        };
        match taut_multibody::Model::from_caspr_str(&bt, bp, &ct, cp, None) {
            Ok(m) => {
                let net = taut::model::bodies::BodyNetwork::new(m, bp.clone());
                if net.validate().is_ok() {
                    let q = net.model.q_initial();
                    if q.iter().all(|x| x.is_finite()) {
                        let _ = net.coupling(&q);
                    }
                }
            }
            Err(e) => {
                let msg = e.to_string();
                let named = if cables { cp } else { bp };
                prop_assert!(msg.contains(&named.display().to_string()), "{msg}");
            }
        }
    }

    #[test]
    fn mutated_results_verify_or_fail_naming_the_file(
        which in any::<usize>(), kind in any::<u8>(), pos in any::<usize>(), pick in any::<usize>(),
        as_text in any::<bool>()
    ) {
        let src = reference_result();
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("r");
        copy_dir(src, &dir);
        let file = RESULT_FILES[which % RESULT_FILES.len()];
        let bytes = std::fs::read(dir.join(file)).unwrap();
        let mutated = if as_text && !file.ends_with(".bin") && !file.ends_with(".npy") {
            mutate_text(&String::from_utf8_lossy(&bytes), kind, pos, pick).into_bytes()
        } else {
            mutate_bytes(&bytes, kind, pos, pick)
        };
        std::fs::write(dir.join(file), &mutated).unwrap();
        // The decoders themselves, on the raw bytes.
        let _ = taut::output::npy::read(&mutated);
        let _ = taut::output::journal::decode(&mutated, "0");
        // Everything `taut verify` reads.
        let opts = taut::verify::VerifyOptions { samples: Some(2), seed: 1 };
        match taut::verify::verify_dir(&dir, &opts) {
            Ok(report) => {
                // A mutation verify accepts left the values as they were,
                // or is one the report itself flags.
                let _ = report.render();
            }
            Err(e) => {
                let msg = format!("{e:#}");
                prop_assert!(msg.contains(file) || msg.contains(&dir.display().to_string()), "{file}: {msg}");
            }
        }
        // `--resume` on the mutated result: recomputes or refuses, never panics.
        if let Ok(study) = Study::load(&src.parent().unwrap().join("s.toml")) {
            let opts = taut::run::RunOptions {
                out: dir.clone(),
                shard: None,
                resume: true,
                quiet: true,
                max_points: 1 << 20,
                threads: Some(1),
            };
            if let Err(e) = taut::run::run_study(&study, &taut::engine::cpu::CpuBackend { threads: 1 }, &opts) {
                let msg = format!("{e:#}");
                prop_assert!(msg.contains(file) || msg.contains(&dir.display().to_string()), "resume, {file}: {msg}");
            }
        }
    }
}
