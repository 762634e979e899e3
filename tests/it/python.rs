//! The Python module's pytest suite (`python/tests`), run from `cargo test`
//! so that the README's one test command covers it. It tests the module
//! installed in `python3` (`pip install ./python`; `.ci/run` installs it
//! from this checkout first). Without it the test skips with a notice,
//! unless `TAUT_REQUIRE_PYTHON=1` (set by `.ci/run`) makes that a failure.

use std::process::Command;

fn missing() -> Option<String> {
    let probe = Command::new("python3")
        .args([
            "-c",
            "import taut, numpy, scipy, pytest; print(taut.__file__)",
        ])
        .output();
    match &probe {
        Err(e) => Some(format!("python3: {e}")),
        Ok(o) if !o.status.success() => Some(format!(
            "the module is not installed (pip install ./python; also numpy scipy pytest): {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )),
        Ok(_) => None,
    }
}

#[test]
fn python_module_pytest_suite() {
    if let Some(out) = super::common::pytest("python/tests", &[], "TAUT_REQUIRE_PYTHON", missing())
    {
        eprintln!(
            "{}",
            out.lines()
                .rev()
                .find(|l| l.contains("passed"))
                .unwrap_or("")
        );
    }
}

/// `cargo tree` of `manifest`'s normal dependencies, or why not.
fn dependency_tree(manifest: &str) -> Result<String, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .args([
            "tree",
            "--offline",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--manifest-path",
            manifest,
        ])
        .output()
        .map_err(|e| format!("cargo: {e}"))?;
    if !o.status.success() {
        return Err(String::from_utf8_lossy(&o.stderr).into_owned());
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

/// The Python module is built without the explorer's server: no axum,
/// tokio or hyper among its dependencies (the root crate, with its default
/// `server` feature, has them, so the check can see them).
#[test]
fn the_python_module_links_no_server() {
    let server = |tree: &str| -> Vec<String> {
        tree.lines()
            .filter_map(|l| l.split_whitespace().next())
            .filter(|c| matches!(*c, "axum" | "axum-core" | "tokio" | "hyper" | "hyper-util"))
            .map(String::from)
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect()
    };
    let root = dependency_tree("Cargo.toml").expect("cargo tree of the root crate");
    assert!(
        server(&root).contains(&"axum".to_string()),
        "the root's tree lists no axum:\n{root}"
    );
    match dependency_tree("python/Cargo.toml") {
        Ok(tree) => {
            assert!(
                server(&tree).is_empty(),
                "python/ links {:?}",
                server(&tree)
            );
            // nor the crates it does not call: the explorer, the command line
            for c in ["taut-explore", "taut", "clap"] {
                assert!(
                    !tree.lines().any(|l| l.split_whitespace().next() == Some(c)),
                    "python/ depends on {c}:\n{tree}"
                );
            }
            assert!(tree.lines().any(|l| l.starts_with("taut-job ")), "{tree}");
        }
        // offline, its own dependencies (pyo3, numpy) may not be fetched yet
        Err(e) if std::env::var("TAUT_REQUIRE_PYTHON").as_deref() != Ok("1") => {
            eprintln!(
                "notice: cargo tree of python/ failed offline; skipped: {}",
                e.lines().last().unwrap_or("")
            )
        }
        Err(e) => panic!("TAUT_REQUIRE_PYTHON=1 but cargo tree of python/ failed: {e}"),
    }
}
