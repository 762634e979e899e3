//! The workspace's layering (docs/ARCHITECTURE.md), checked on the
//! manifests and the sources.
//!
//! Between crates: each crate under `crates/` (and the root package) has a
//! layer in [`CRATES`], and its `[dependencies]` name only taut crates of
//! lower layers (Cargo forbids cycles; this keeps the declared order, and
//! keeps crates of one layer independent of each other).
//!
//! Inside each crate, every path a file names outside its tests and
//! comments — `crate::a::b`, `super::x`, `self::y`, and each leaf of a
//! grouped import such as `use super::{a, b::{c, d}}` — is resolved to the
//! module it reaches. Then:
//! - in a crate with [`MODULE_LAYERS`], a top-level module uses only modules
//!   of its own or a lower layer;
//! - in every folder (the crate root included) the modules beside each
//!   other form no import cycle: `figure.rs` may use `legend.rs`, or the
//!   other way round, not both (a folder's own `mod.rs` is their parent and
//!   not counted: a child reaching an item of its parent is not a cycle).
//!
//! A new upward import or a cycle fails here, naming the files.

use super::common::files_under;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The workspace's crates by layer, lowest first, as (package name,
/// directory). A crate may depend only on crates of lower layers.
const CRATES: &[&[(&str, &str)]] = &[
    &[("taut-multibody", "crates/multibody")],
    &[("taut-core", "crates/core")],
    &[
        ("taut-gpu", "crates/gpu"),
        ("taut-plot", "crates/plot"),
        ("taut-cluster", "crates/cluster"),
    ],
    &[
        ("taut-rank", "crates/rank"),
        ("taut-explore", "crates/explore"),
        ("taut-motion", "crates/motion"),
    ],
    &[("taut-job", "crates/job")],
    &[("taut", ".")],
];

/// The top-level modules of a crate that holds several layers, lowest
/// first. A module may use modules of its own layer or a lower one (and no
/// cycle may form).
const MODULE_LAYERS: &[(&str, &[&[&str]])] = &[
    (
        "crates/core",
        &[
            &["util", "numeric", "simd"],
            &["model"],
            &["saturation", "lp"],
            &["metric"],
            &["study"],
            &["engine"],
            &["output"],
            &["run"],
            &["verify"],
        ],
    ),
    ("crates/motion", &[&["trajectory"], &["control"]]),
];

fn crate_layer(name: &str) -> Option<usize> {
    CRATES
        .iter()
        .position(|l| l.iter().any(|(n, _)| *n == name))
}

fn layer_of(layers: &[&[&str]], m: &str) -> Option<usize> {
    layers.iter().position(|l| l.contains(&m))
}

/// The module path of a file under a crate's `src/`: `verify/compare.rs` →
/// `[verify, compare]`, `verify/mod.rs` → `[verify]`, `lib.rs` → `[]`.
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") {
        parts.push(stem.to_string());
    }
    parts
}

/// The code of a file without its `#[cfg(test)]` part, comments and string
/// literals (so a path in a doc comment or a message is not an import).
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let end = text[i + 2..].find("*/").map_or(b.len(), |e| i + 2 + e + 2);
            i = end;
        } else if b[i] == b'r'
            && (i == 0 || !is_ident(b[i - 1] as char))
            && text[i + 1..].trim_start_matches('#').starts_with('"')
        {
            // a raw string r#"…"#: to the quote and as many hashes
            let hashes = text[i + 1..].len() - text[i + 1..].trim_start_matches('#').len();
            let close = format!("\"{}", "#".repeat(hashes));
            let open = i + 1 + hashes + 1;
            i = text[open..]
                .find(&close)
                .map_or(b.len(), |e| open + e + close.len());
            out.push_str("\"\"");
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // a char literal ('"', '\\', '\''), not a lifetime
            let close = text[i + 2..].find('\'').map_or(b.len(), |e| i + 2 + e + 1);
            i = close;
            out.push_str("' '");
        } else {
            let c = text[i..].chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Every path `code` names that starts at `crate`, `super` or `self`, as
/// its segments; grouped imports expanded to one path per leaf.
fn paths(code: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts_word = i == 0 || !(is_ident(chars[i - 1]) || chars[i - 1] == ':');
        let rest: String = chars[i..chars.len().min(i + 7)].iter().collect();
        let root = ["crate::", "super::", "self::"]
            .into_iter()
            .find(|r| rest.starts_with(r));
        if let (true, Some(_)) = (starts_word, root) {
            let (tree, end) = parse_tree(&chars, i);
            out.extend(tree);
            i = end.max(i + 1);
        } else {
            i += 1;
        }
    }
    out
}

/// A path tree at `chars[i..]` (`a::b::{c, d::e}`), expanded to its leaf
/// paths; and where it ends.
fn parse_tree(chars: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let skip_ws = |i: &mut usize| {
        while *i < chars.len() && chars[*i].is_whitespace() {
            *i += 1;
        }
    };
    let mut prefix = Vec::new();
    loop {
        skip_ws(&mut i);
        if i < chars.len() && chars[i] == '{' {
            i += 1;
            let mut leaves = Vec::new();
            loop {
                skip_ws(&mut i);
                if i >= chars.len() {
                    break;
                }
                if chars[i] == '}' {
                    i += 1;
                    break;
                }
                if chars[i] == ',' {
                    i += 1;
                    continue;
                }
                let (sub, end) = parse_tree(chars, i);
                for s in sub {
                    let mut p = prefix.clone();
                    // `self` in a group (`use super::plot::{self, x}`) is the prefix itself
                    if s != ["self"] {
                        p.extend(s);
                    }
                    leaves.push(p);
                }
                if end == i {
                    i += 1; // not a path: step over it
                } else {
                    i = end;
                }
            }
            return (leaves, i);
        }
        let start = i;
        while i < chars.len() && is_ident(chars[i]) {
            i += 1;
        }
        if i == start {
            return (
                if prefix.is_empty() {
                    vec![]
                } else {
                    vec![prefix]
                },
                i,
            );
        }
        prefix.push(chars[start..i].iter().collect());
        if chars.get(i) == Some(&':') && chars.get(i + 1) == Some(&':') {
            i += 2;
        } else {
            return (vec![prefix], i);
        }
    }
}

/// `path` (from a file of module `here`) as an absolute module path, cut
/// to the longest prefix that is a module of the crate.
fn resolve(
    here: &[String],
    path: &[String],
    modules: &BTreeSet<Vec<String>>,
) -> Option<Vec<String>> {
    let mut abs: Vec<String> = Vec::new();
    let mut segs = path.iter().peekable();
    match segs.next()?.as_str() {
        "crate" => {}
        "self" => abs.extend(here.iter().cloned()),
        "super" => {
            // `here` is the file's module (`a/b.rs` and `a/b/mod.rs` are both
            // a::b): one `super` drops one segment
            abs.extend(here.iter().cloned());
            abs.pop()?;
            while segs.peek().is_some_and(|s| *s == "super") {
                segs.next();
                abs.pop()?;
            }
        }
        _ => return None,
    }
    abs.extend(segs.cloned());
    while !abs.is_empty() && !modules.contains(&abs) {
        abs.pop();
    }
    Some(abs)
}

struct Edge {
    from: Vec<String>,
    to: Vec<String>,
    file: PathBuf,
}

/// The import edges between the modules of the crate whose sources are
/// in `src`, and its modules.
fn edges(src: &Path) -> (Vec<Edge>, BTreeSet<Vec<String>>) {
    let mut files = Vec::new();
    files_under(src, Some("rs"), &mut files);
    files.sort();
    let modules: BTreeSet<Vec<String>> = files
        .iter()
        .map(|f| module_of(f.strip_prefix(src).unwrap()))
        .collect();
    let mut out = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(src).unwrap();
        let here = module_of(rel);
        if here.is_empty() {
            continue; // lib.rs, main.rs: the crate root declares and re-exports
        }
        let code = code_of(&std::fs::read_to_string(f).unwrap());
        for p in paths(&code) {
            if let Some(to) = resolve(&here, &p, &modules) {
                out.push(Edge {
                    from: here.clone(),
                    to,
                    file: f.clone(),
                });
            }
        }
    }
    (out, modules)
}

/// The cycles among the children of each folder: for folder `d`, an edge
/// child A → child B for every path from a file inside A to something
/// inside B. Returns one line per cycle found.
fn sibling_cycles(src: &str, edges: &[Edge], modules: &BTreeSet<Vec<String>>) -> Vec<String> {
    let mut found = Vec::new();
    let folders: BTreeSet<Vec<String>> = std::iter::once(Vec::new())
        .chain(
            modules
                .iter()
                .filter(|m| {
                    modules
                        .iter()
                        .any(|c| c.len() > m.len() && c.starts_with(m))
                })
                .cloned(),
        )
        .collect();
    for d in &folders {
        // child → (child → a file that makes the edge)
        let mut g: BTreeMap<String, BTreeMap<String, PathBuf>> = BTreeMap::new();
        for e in edges {
            if e.from.len() > d.len()
                && e.to.len() > d.len()
                && e.from.starts_with(d)
                && e.to.starts_with(d)
                && e.from[d.len()] != e.to[d.len()]
            {
                g.entry(e.from[d.len()].clone())
                    .or_default()
                    .entry(e.to[d.len()].clone())
                    .or_insert_with(|| e.file.clone());
            }
        }
        // depth-first search; each back edge is a cycle
        fn visit(
            m: &str,
            g: &BTreeMap<String, BTreeMap<String, PathBuf>>,
            state: &mut BTreeMap<String, u8>,
            stack: &mut Vec<String>,
            found: &mut Vec<String>,
            d: &[String],
            src: &str,
        ) {
            state.insert(m.to_string(), 1);
            stack.push(m.to_string());
            for (n, file) in g.get(m).into_iter().flatten() {
                match state.get(n.as_str()) {
                    Some(1) => {
                        let at = stack.iter().position(|s| s == n).unwrap();
                        let mut cycle = stack[at..].to_vec();
                        cycle.push(n.clone());
                        let folder = if d.is_empty() {
                            src.to_string()
                        } else {
                            format!("{src}/{}", d.join("/"))
                        };
                        found.push(format!(
                            "{folder}: {} (the last step in {})",
                            cycle.join(" → "),
                            file.display()
                        ));
                    }
                    Some(_) => {}
                    None => visit(n, g, state, stack, found, d, src),
                }
            }
            stack.pop();
            state.insert(m.to_string(), 2);
        }
        let mut state = BTreeMap::new();
        for m in g.keys() {
            if !state.contains_key(m.as_str()) {
                visit(m, &g, &mut state, &mut Vec::new(), &mut found, d, src);
            }
        }
    }
    found
}

/// Every crate of the workspace: its manifest's directory and its sources.
fn crate_dirs() -> Vec<(&'static str, &'static str)> {
    CRATES.iter().flat_map(|l| l.iter().copied()).collect()
}

#[test]
fn crates_depend_only_on_lower_layers() {
    let root: toml::Value =
        toml::from_str(&std::fs::read_to_string("Cargo.toml").unwrap()).unwrap();
    let members: BTreeSet<String> = root["workspace"]["members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap().to_string())
        .collect();
    let mut on_disk = BTreeSet::from([".".to_string()]);
    for e in std::fs::read_dir("crates").unwrap() {
        on_disk.insert(format!(
            "crates/{}",
            e.unwrap().file_name().to_string_lossy()
        ));
    }
    let listed: BTreeSet<String> = crate_dirs().iter().map(|(_, d)| d.to_string()).collect();
    assert_eq!(
        listed, on_disk,
        "every crate under crates/ has a layer in CRATES (and docs/ARCHITECTURE.md)"
    );
    assert_eq!(members, on_disk, "every crate is a workspace member");
    let mut against = Vec::new();
    for (name, dir) in crate_dirs() {
        let manifest: toml::Value =
            toml::from_str(&std::fs::read_to_string(Path::new(dir).join("Cargo.toml")).unwrap())
                .unwrap();
        assert_eq!(
            manifest["package"]["name"].as_str(),
            Some(name),
            "{dir}/Cargo.toml"
        );
        let mine = crate_layer(name).unwrap();
        let deps = manifest
            .get("dependencies")
            .and_then(|d| d.as_table())
            .cloned()
            .unwrap_or_default();
        for dep in deps.keys().filter(|d| d.starts_with("taut")) {
            match crate_layer(dep) {
                Some(theirs) if theirs < mine => {}
                Some(theirs) => against.push(format!(
                    "{dir}/Cargo.toml: {name} (layer {mine}) depends on {dep} (layer {theirs})"
                )),
                None => against.push(format!("{dir}/Cargo.toml: {dep} has no layer in CRATES")),
            }
        }
    }
    assert!(
        against.is_empty(),
        "dependencies against the layering:\n{}",
        against.join("\n")
    );
}

#[test]
fn modules_import_only_their_own_or_lower_layers_and_form_no_cycle() {
    let mut upward = BTreeSet::new();
    let mut cycles = Vec::new();
    for (_, dir) in crate_dirs() {
        let src = Path::new(dir).join("src");
        let src_name = src.strip_prefix(".").unwrap_or(&src).display().to_string();
        let (edges, modules) = edges(&src);
        if let Some((_, layers)) = MODULE_LAYERS.iter().find(|(d, _)| *d == dir) {
            for m in modules.iter().filter(|m| m.len() == 1) {
                assert!(
                    layer_of(layers, &m[0]).is_some(),
                    "{src_name}/{}: a top-level module without a layer; add it to MODULE_LAYERS (and docs/ARCHITECTURE.md)",
                    m[0]
                );
            }
            upward.extend(
                edges
                    .iter()
                    .filter(|e| !e.to.is_empty() && e.from[0] != e.to[0])
                    .filter_map(|e| {
                        let (mine, theirs) =
                            (layer_of(layers, &e.from[0])?, layer_of(layers, &e.to[0])?);
                        (theirs > mine).then(|| {
                            format!(
                                "{} uses crate::{} (layer {theirs} above {mine})",
                                e.file.display(),
                                e.to.join("::")
                            )
                        })
                    }),
            );
        }
        cycles.extend(sibling_cycles(&src_name, &edges, &modules));
    }
    assert!(
        upward.is_empty(),
        "imports against the layering:\n{}",
        upward.into_iter().collect::<Vec<_>>().join("\n")
    );
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

/// The reader sees what a text scan of `crate::` missed: `super::` paths,
/// grouped imports, `self` in a group, and nothing in comments or strings.
#[test]
fn the_import_reader_expands_groups_and_super() {
    let code = code_of(
        "use super::{a, b::{c, self}, d::e};\n\
         // use crate::commented;\n\
         let s = \"crate::in_a_string\"; let r = r#\"crate::raw \"q\" \"#;\n\
         let x = crate::plot::font::FONT; let y = self::z::w;\n",
    );
    let got: BTreeSet<String> = paths(&code).iter().map(|p| p.join("::")).collect();
    let want: BTreeSet<String> = [
        "super::a",
        "super::b::c",
        "super::b",
        "super::d::e",
        "crate::plot::font::FONT",
        "self::z::w",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(got, want);
    let modules: BTreeSet<Vec<String>> = [
        vec!["verify"],
        vec!["verify", "load"],
        vec!["verify", "compare"],
    ]
    .into_iter()
    .map(|m| m.into_iter().map(String::from).collect())
    .collect();
    let here: Vec<String> = vec!["verify".into(), "compare".into()];
    let p = |s: &str| s.split("::").map(String::from).collect::<Vec<_>>();
    assert_eq!(
        resolve(&here, &p("super::load::Field"), &modules),
        Some(p("verify::load"))
    );
    assert_eq!(
        resolve(&here, &p("super::RATIO"), &modules),
        Some(p("verify"))
    );
    // a cycle between two files of a folder is found, whichever way it is written
    let e = |from: &str, to: &str| Edge {
        from: p(from),
        to: p(to),
        file: PathBuf::from(format!("src/{}.rs", from.replace("::", "/"))),
    };
    let cycles = sibling_cycles(
        "crates/core/src",
        &[
            e("verify::compare", "verify::load"),
            e("verify::load", "verify::compare"),
        ],
        &modules,
    );
    assert_eq!(cycles.len(), 1, "{cycles:?}");
    assert!(
        cycles[0].starts_with("crates/core/src/verify: "),
        "{cycles:?}"
    );
    assert!(sibling_cycles(
        "crates/core/src",
        &[
            e("verify::compare", "verify::load"),
            e("verify::load", "verify")
        ],
        &modules
    )
    .is_empty());
}
