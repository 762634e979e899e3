//! The documentation against what it documents: the README stays a short
//! front page (≤ 200 lines, the two commands, every command of the binary
//! in its table), every relative link of the README and `docs/` reaches a
//! file (and a heading, for `#anchor`s), and `docs/guide/commands.md` is
//! the binary's own `--help` text. `TAUT_BLESS=1 cargo test --release
//! --test it docs::` rewrites that file after a change to the commands.

use super::common::{files_under, taut};
use std::path::{Path, PathBuf};

fn help(args: &[&str]) -> String {
    let o = taut().args(args).arg("--help").output().unwrap();
    assert!(o.status.success(), "taut {args:?} --help");
    String::from_utf8(o.stdout).unwrap()
}

/// The subcommands `taut --help` lists (without `help`).
fn commands() -> Vec<String> {
    let top = help(&[]);
    let list = top
        .split("Commands:")
        .nth(1)
        .unwrap()
        .split("Options:")
        .next()
        .unwrap();
    list.lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

/// The command reference as generated from the binary.
fn reference() -> String {
    let mut out = String::from(
        "# Command reference\n\n[taut](../../README.md) › [guide](README.md)\n\n\
         Generated from `taut --help` and each command's `--help`; `tests/it/docs.rs` \
         fails when it drifts, and `TAUT_BLESS=1 cargo test --release --test it docs::` \
         rewrites it.\n",
    );
    let block =
        |title: &str, text: &str| format!("\n## `{title}`\n\n```text\n{}\n```\n", text.trim_end());
    out.push_str(&block("taut", &help(&[])));
    for c in commands() {
        out.push_str(&block(&format!("taut {c}"), &help(&[&c])));
    }
    out
}

#[test]
fn the_command_reference_is_the_binarys_help() {
    let path = Path::new("docs/guide/commands.md");
    let want = reference();
    if std::env::var("TAUT_BLESS").as_deref() == Ok("1") {
        std::fs::write(path, &want).unwrap();
        eprintln!("notice: wrote {}", path.display());
        return;
    }
    let got = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        got == want,
        "{} is not the binary's --help text; rerun with TAUT_BLESS=1 to rewrite it",
        path.display()
    );
}

#[test]
fn the_readme_is_a_short_front_page_with_every_command() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let lines = readme.lines().count();
    assert!(
        lines <= 200,
        "README.md has {lines} lines; the reference belongs in docs/guide/"
    );
    for cmd in [
        "cargo run --release -- run studies/paper-fig3.toml --out out/fig3",
        "cargo test --release",
    ] {
        assert!(readme.contains(cmd), "README.md lacks `{cmd}`");
    }
    assert!(Path::new("studies/paper-fig3.toml").is_file());
    for c in commands() {
        assert!(
            readme.contains(&format!("| `{c}` |")),
            "README.md's command table lacks `{c}`"
        );
    }
}

/// GitHub's anchor of a heading: lower case, spaces to `-`, punctuation dropped.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

#[test]
fn every_relative_link_reaches_a_file_and_heading() {
    let mut files = vec![PathBuf::from("README.md")];
    files_under(Path::new("docs"), Some("md"), &mut files);
    files_under(Path::new("python"), Some("md"), &mut files);
    files.retain(|f| !f.starts_with("python/target"));
    let mut broken = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let mut rest = text.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let end = after.find(')').unwrap_or(after.len());
            let target = &after[..end];
            rest = &after[end..];
            if target.contains("://") || target.starts_with("mailto:") || target.is_empty() {
                continue;
            }
            let (file, anchor) = target.split_once('#').unwrap_or((target, ""));
            let path = if file.is_empty() {
                f.clone()
            } else {
                f.parent().unwrap().join(file)
            };
            if !path.exists() {
                broken.push(format!("{}: {target}", f.display()));
                continue;
            }
            if !anchor.is_empty() {
                let doc = std::fs::read_to_string(&path).unwrap_or_default();
                let found = doc
                    .lines()
                    .filter(|l| l.starts_with('#'))
                    .any(|l| slug(l.trim_start_matches('#')) == anchor);
                if !found {
                    broken.push(format!("{}: {target} (no such heading)", f.display()));
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// The metric table of docs/guide/studies.md, generated from the registry.
fn metric_table() -> String {
    use taut::metric::{FeasibleRule, Metric};
    let mut t = String::from(
        "| metric | what | shown as | unsaturated when | GPU |\n|---|---|---|---|---|\n",
    );
    for m in Metric::all() {
        let d = m.def();
        let shown = d.shown();
        let unit = if shown.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", shown.unit)
        };
        let rule = match d.feasible_rule() {
            FeasibleRule::BelowOne => "< 1",
            FeasibleRule::Positive => "> 0",
            FeasibleRule::AtLeastOne => "≥ 1",
            FeasibleRule::Never => "— (no `feasible_fraction`)",
        };
        let needs = if m.needs().torque_box {
            " Needs `[torque_box]`."
        } else {
            ""
        };
        t.push_str(&format!(
            "| `{}` | {}.{needs} | {}{unit} | {rule} | {} |\n",
            m.name(),
            d.summary(),
            shown.symbol,
            if d.wgsl().is_some() {
                "yes"
            } else {
                "CPU only"
            }
        ));
    }
    t
}

/// The part of `path` between the lines `begin` and `end` is `content`:
/// `TAUT_BLESS=1` rewrites it, else a difference fails naming `what`.
fn generated_section(path: &Path, begin: &str, end: &str, content: &str, what: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    let (Some(a), Some(b)) = (text.find(begin), text.find(end)) else {
        panic!("{} has no markers for {what}", path.display());
    };
    let want = format!("{}{begin}{content}{}", &text[..a], &text[b..]);
    if std::env::var("TAUT_BLESS").as_deref() == Ok("1") {
        std::fs::write(path, &want).unwrap();
        eprintln!("notice: wrote {}", path.display());
        return;
    }
    assert!(
        text == want,
        "{what} in {} has drifted; rerun with TAUT_BLESS=1 to rewrite it",
        path.display()
    );
}

/// The metric list in the guide is the registry's (names, summaries,
/// labels, rules): `TAUT_BLESS=1` rewrites it between its markers.
#[test]
fn the_guides_metric_table_is_the_registry() {
    generated_section(
        Path::new("docs/guide/studies.md"),
        "<!-- metrics: generated from crates/core/src/metric/ by tests/it/docs.rs -->\n",
        "<!-- end metrics -->",
        &metric_table(),
        "the metric table (the registry's)",
    );
}

/// The study file's tables as their Rust structs (`crates/core/src/study/`),
/// in the order the reference lists them.
const STUDY_TABLES: &[(&str, &str, &str)] = &[
    ("top level", "file.rs", "StudyFile"),
    ("`[torque_box]`", "file.rs", "TorqueBoxFile"),
    ("`[[axes]]`", "file.rs", "AxisFile"),
    (
        "`[[axes]]` `bind = [{ … }]` terms",
        "file.rs",
        "BindTermFile",
    ),
    ("`[[reduce]]`", "file.rs", "ReduceFile"),
    ("`[[plot]]`", "file.rs", "PlotFile"),
    ("`[[plot.panels]]`", "file.rs", "PanelFile"),
    ("`[layouts]`", "layouts.rs", "LayoutsFile"),
    ("`[[layouts.candidates]]`", "layouts.rs", "CandidateFile"),
    ("`[rank]`", "file.rs", "RankFile"),
    ("`[rank.crossover]`", "file.rs", "CrossoverFile"),
];

/// The fields of `pub struct NAME` in `src`: (TOML key — the serde
/// `rename` if any —, its doc comment joined into one line).
fn struct_fields(src: &str, name: &str) -> Vec<(String, String)> {
    let start = src
        .find(&format!("pub struct {name} {{"))
        .unwrap_or_else(|| panic!("no struct {name}"));
    let body = &src[start..];
    let body = &body[body.find('{').unwrap() + 1..body.find("\n}").unwrap()];
    let mut out = Vec::new();
    let (mut doc, mut rename) = (Vec::<String>::new(), None::<String>);
    for line in body.lines().map(str::trim) {
        if let Some(d) = line.strip_prefix("///") {
            doc.push(d.trim().to_string());
        } else if let Some(r) = line.split("rename = \"").nth(1) {
            rename = Some(r.split('"').next().unwrap().to_string());
        } else if let Some(f) = line.strip_prefix("pub ") {
            let field = f.split(':').next().unwrap().trim().to_string();
            out.push((
                rename.take().unwrap_or(field),
                std::mem::take(&mut doc).join(" "),
            ));
        }
    }
    out
}

/// The study-file reference of docs/guide/studies.md, generated from the
/// doc comments of the typed study file.
fn study_keys() -> String {
    let mut t = String::new();
    for (table, file, name) in STUDY_TABLES {
        let src = std::fs::read_to_string(Path::new("crates/core/src/study").join(file)).unwrap();
        t.push_str(&format!(
            "\n**{table}** (`{name}`)\n\n| key | meaning |\n|---|---|\n"
        ));
        for (key, doc) in struct_fields(&src, name) {
            assert!(
                !doc.is_empty(),
                "crates/core/src/study/{file}: `{name}::{key}` has no doc comment (the study reference is made of them)"
            );
            // intra-doc links read as code in the guide
            let doc = doc
                .replace("[`", "`")
                .replace("`]", "`")
                .replace('|', "\\|");
            t.push_str(&format!("| `{key}` | {doc} |\n"));
        }
    }
    t
}

/// Every key a study file may have is in the guide, with the doc comment
/// of its field in the typed study file (`deny_unknown_fields` makes those
/// structs the whole schema); `TAUT_BLESS=1` rewrites it between its markers.
#[test]
fn the_guides_study_file_reference_is_the_typed_study() {
    generated_section(
        Path::new("docs/guide/studies.md"),
        "<!-- study keys: generated from crates/core/src/study/ by tests/it/docs.rs -->\n",
        "<!-- end study keys -->",
        &format!("{}\n", study_keys()),
        "the study-file reference (the typed study's)",
    );
    // and the reader sees what serde sees: every field of a table, a rename
    let keys: Vec<String> = struct_fields(
        &std::fs::read_to_string("crates/core/src/study/file.rs").unwrap(),
        "StudyFile",
    )
    .into_iter()
    .map(|(k, _)| k)
    .collect();
    assert!(keys.contains(&"yield".to_string()) && !keys.contains(&"yield_force".to_string()));
    let file: taut::study::file::StudyFile =
        toml::from_str("metrics = [\"s_inf\"]\nnetwork = \"single-link-tensegrity\"").unwrap();
    let serialized = toml::to_string(&file).unwrap();
    for k in serialized.lines().filter_map(|l| l.split(" =").next()) {
        assert!(
            keys.iter().any(|x| x == k.trim()),
            "`{k}` missing from the reference"
        );
    }
}
