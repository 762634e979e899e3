//! Every shipped study against its outputs as they were before the engine
//! was rewritten for speed: `tests/oracle/<study>/` holds the
//! `.npy` fields and CSVs of `taut run studies/<study>.toml --backend cpu`
//! from that version. A run today must give them back: float32 fields
//! within 2 ulp (bit-identical where the arithmetic is unchanged, which is
//! everywhere today), f64 values (CSV cells) within 1e-12 relative, NaN
//! masks and every text cell exactly, rankings in the same order.
//!
//! When a change alters results on purpose, regenerate the oracle with the
//! new binary and say why in the commit.

use super::common::files_under;
use std::path::Path;

const STUDIES: &[&str] = &[
    "codesign-single-link",
    "codesign-single-link-ratio",
    "codesign-two-link-layouts",
    "codesign-two-link-ratio",
    "paper-bounds",
    "paper-fig3",
    "plant1-workspace",
    "plant2-tendon-sets",
    "plant2-twist",
];

/// The studies with `[layouts]` and `[rank]`.
pub const LAYOUTS: &[&str] = &["codesign-two-link-layouts", "plant2-tendon-sets"];

/// The f32 values of a `.npy` file as their bits, ordered so that adjacent
/// floats differ by 1 (the ulp distance is then a subtraction).
fn ordered_bits(bytes: &[u8]) -> (Vec<usize>, Vec<Option<i64>>) {
    let (shape, v) = taut::output::npy::read(bytes).unwrap();
    let bits = v
        .iter()
        .map(|&x| {
            let f = x as f32; // exact: the file holds f32
            (!f.is_nan()).then(|| {
                let b = f.to_bits() as i32;
                (if b < 0 { i32::MIN - b } else { b }) as i64
            })
        })
        .collect();
    (shape, bits)
}

fn compare_npy(want: &[u8], got: &[u8], what: &str) -> Vec<String> {
    let mut bad = Vec::new();
    let hlen = |b: &[u8]| u16::from_le_bytes([b[8], b[9]]) as usize;
    let head = |b: &[u8]| String::from_utf8_lossy(&b[10..10 + hlen(b)]).into_owned();
    if head(want) != head(got) {
        return vec![format!("{what}: header {} ≠ {}", head(got), head(want))];
    }
    if head(want).contains("'<f8'") {
        let (_, a) = taut::output::npy::read(want).unwrap();
        let (_, b) = taut::output::npy::read(got).unwrap();
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            if x.is_nan() != y.is_nan() || (!x.is_nan() && (x - y).abs() > 1e-12 * x.abs()) {
                bad.push(format!("{what}[{i}]: {y} ≠ {x}"));
                break;
            }
        }
        return bad;
    }
    let (_, a) = ordered_bits(want);
    let (_, b) = ordered_bits(got);
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        match (x, y) {
            (None, None) => {}
            (Some(x), Some(y)) if (x - y).abs() <= 2 => {}
            _ => {
                bad.push(format!("{what}[{i}]: {y:?} ≠ {x:?} (ordered f32 bits)"));
                break;
            }
        }
    }
    bad
}

fn compare_csv(want: &str, got: &str, what: &str) -> Vec<String> {
    let (a, b): (Vec<&str>, Vec<&str>) = (want.lines().collect(), got.lines().collect());
    if a.len() != b.len() {
        return vec![format!("{what}: {} rows ≠ {}", b.len(), a.len())];
    }
    for (r, (x, y)) in a.iter().zip(&b).enumerate() {
        let (xs, ys): (Vec<&str>, Vec<&str>) = (x.split(',').collect(), y.split(',').collect());
        if xs.len() != ys.len() {
            return vec![format!("{what} row {r}: `{y}` ≠ `{x}`")];
        }
        for (cx, cy) in xs.iter().zip(&ys) {
            if cx == cy {
                continue;
            }
            let close = match (cx.parse::<f64>(), cy.parse::<f64>()) {
                (Ok(p), Ok(q)) => (p - q).abs() <= 1e-12 * p.abs().max(q.abs()),
                _ => false,
            };
            if !close {
                return vec![format!("{what} row {r}: `{cy}` ≠ `{cx}`")];
            }
        }
    }
    Vec::new()
}

#[test]
fn every_shipped_study_gives_the_oracle_values() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let mut bad = Vec::new();
    for name in STUDIES {
        let out = tmp.path().join(name);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_taut"))
            .args([
                "run",
                root.join("studies")
                    .join(format!("{name}.toml"))
                    .to_str()
                    .unwrap(),
            ])
            .args(["--out", out.to_str().unwrap(), "--backend", "cpu", "-q"])
            // the whole ranking (the layout studies default to the bounded
            // search, whose top rows tests/it/search.rs compares with it)
            .args(if LAYOUTS.contains(name) {
                &["--search", "exhaustive"][..]
            } else {
                &[]
            })
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let oracle = root.join("tests/oracle").join(name);
        let mut want = Vec::new();
        files_under(&oracle, None, &mut want);
        assert!(!want.is_empty(), "{name}: no oracle files");
        for w in want {
            let rel = w.strip_prefix(&oracle).unwrap();
            let what = format!("{name}/{}", rel.display());
            let Ok(got) = std::fs::read(out.join(rel)) else {
                bad.push(format!("{what}: missing"));
                continue;
            };
            let expect = std::fs::read(&w).unwrap();
            if got == expect {
                continue;
            }
            bad.extend(if rel.extension().is_some_and(|e| e == "npy") {
                compare_npy(&expect, &got, &what)
            } else {
                compare_csv(
                    &String::from_utf8_lossy(&expect),
                    &String::from_utf8_lossy(&got),
                    &what,
                )
            });
        }
    }
    assert!(
        bad.is_empty(),
        "differences from the oracle:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_oracle_comparison_catches_a_difference() {
    // The comparison itself: 3 ulp in one float32, a NaN mask, a CSV cell.
    let header = taut::output::npy::header(taut::study::Dtype::F32, &[3]);
    let file = |v: [f32; 3]| {
        let mut b = header.clone();
        v.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
        b
    };
    let base = file([1.0, 0.5, f32::NAN]);
    let ulps = |k: u32| file([f32::from_bits(1.0f32.to_bits() + k), 0.5, f32::NAN]);
    assert!(compare_npy(&base, &ulps(2), "x").is_empty());
    assert_eq!(compare_npy(&base, &ulps(3), "x").len(), 1);
    assert_eq!(compare_npy(&base, &file([1.0, 0.5, 0.0]), "x").len(), 1);
    assert!(compare_csv("a,b\n1,0.5\n", "a,b\n1,0.5000000000000001\n", "c").is_empty());
    assert_eq!(compare_csv("a,b\n1,0.5\n", "a,b\n1,0.5001\n", "c").len(), 1);
    assert_eq!(compare_csv("n\nplant1\n", "n\nplant2\n", "c").len(), 1);
}
