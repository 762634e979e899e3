//! Try to load every CASPR model under a folder and print a markdown table.
//!
//! ```text
//! cargo run --example survey -- /path/to/CASPR/data/model_config/models
//! ```
//!
//! Every `*_bodies.xml` below the folder is loaded with the cables file
//! beside it and its default cable set. The family is the first folder
//! below the given one (SCDM, MCDM, HCDM, examples).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use taut_multibody::{read_bodies, Model};

fn find_bodies(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            find_bodies(&p, out);
        } else if p.to_string_lossy().ends_with("_bodies.xml") {
            out.push(p);
        }
    }
}

/// Cable element kinds and count in the default set, read directly (for
/// models that do not load).
fn default_set_summary(cables: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(cables) else {
        return "?".into();
    };
    let opt = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let Ok(doc) = roxmltree::Document::parse_with_options(&text, opt) else {
        return "?".into();
    };
    let root = doc.root_element();
    let default = root.attribute("default_cable_set").unwrap_or("");
    let Some(set) = root
        .children()
        .find(|c| c.has_tag_name("cable_set") && c.attribute("id") == Some(default))
    else {
        return "?".into();
    };
    let kinds: Vec<&str> = set
        .children()
        .filter(|c| c.is_element())
        .map(|c| c.tag_name().name())
        .collect();
    let uniq: BTreeSet<&str> = kinds.iter().copied().collect();
    format!(
        "{} ({})",
        kinds.len(),
        uniq.into_iter().collect::<Vec<_>>().join(", ")
    )
}

/// Joint kinds and n_q read directly from the bodies file (for models the
/// reader refuses, e.g. with actuated joints); actuated joints are starred.
fn joints_summary(bodies: &Path) -> (String, String) {
    let Ok(text) = std::fs::read_to_string(bodies) else {
        return ("?".into(), "?".into());
    };
    let opt = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let Ok(doc) = roxmltree::Document::parse_with_options(&text, opt) else {
        return ("?".into(), "?".into());
    };
    let (mut seen, mut nq, mut links) = (Vec::<String>::new(), 0, 0);
    for j in doc.descendants().filter(|n| n.has_tag_name("joint")) {
        links += 1;
        let ty = j.attribute("type").unwrap_or("?");
        nq += taut_multibody::JointKind::from_caspr_name(ty).map_or(0, |k| k.num_q());
        let star = if j.attribute("actuated") == Some("true") {
            "*"
        } else {
            ""
        };
        let k = format!("{ty}{star}");
        if !seen.contains(&k) {
            seen.push(k);
        }
    }
    (
        format!("{} ({links} links)", seen.join(", ")),
        nq.to_string(),
    )
}

fn range(v: &[f64]) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if v.is_empty() {
        "—".into()
    } else if lo == hi {
        format!("{lo}")
    } else {
        format!("{lo} … {hi}")
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn main() {
    let Some(root) = std::env::args().nth(1).map(PathBuf::from) else {
        eprintln!("usage: survey MODELS_FOLDER");
        std::process::exit(2);
    };
    let mut files = Vec::new();
    find_bodies(&root, &mut files);
    println!("| family | model | joint kinds | n_q | cables (default set) | f_min | f_max | loads | error |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let (mut ok, mut total) = (0, 0);
    for b in &files {
        total += 1;
        let rel = b.strip_prefix(&root).unwrap_or(b);
        let family = rel
            .components()
            .next()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .unwrap_or_default();
        let name = b
            .file_name()
            .map(|f| f.to_string_lossy().replace("_bodies.xml", ""))
            .unwrap_or_default();
        let (kinds, nq) = match read_bodies(b) {
            Ok(links) => {
                let mut seen: Vec<String> = Vec::new();
                for l in &links {
                    let k = l.joint.kind.caspr_name().to_string();
                    if !seen.contains(&k) {
                        seen.push(k);
                    }
                }
                let nq: usize = links.iter().map(|l| l.joint.num_q()).sum();
                (
                    format!("{} ({} links)", seen.join(", "), links.len()),
                    nq.to_string(),
                )
            }
            Err(_) => joints_summary(b),
        };
        match Model::from_caspr_bodies(b, None) {
            Ok(m) => {
                ok += 1;
                println!(
                    "| {family} | {name} | {kinds} | {nq} | {} (`{}`) | {} | {} | yes | |",
                    m.num_cables(),
                    cell(&m.cable_set.id),
                    range(&m.f_min()),
                    range(&m.f_max()),
                );
            }
            Err(e) => {
                let cables = taut_multibody::cables_beside(b)
                    .map(|c| default_set_summary(&c))
                    .unwrap_or_else(|_| "?".into());
                let msg = e.to_string();
                let msg = msg
                    .strip_prefix(&format!("{}", root.display()))
                    .unwrap_or(&msg)
                    .trim_start_matches('/');
                println!(
                    "| {family} | {name} | {kinds} | {nq} | {} | | | no | {} |",
                    cell(&cables),
                    cell(msg)
                );
            }
        }
    }
    println!();
    println!("{ok} of {total} models load. A star marks an actuated joint (`actuated=\"true\"`).");
}
