//! The Python module's pytest suite (`python/tests`), run from `cargo test`
//! so that the README's one test command covers it. It tests the module
//! installed in `python3` (`pip install ./python`; `.ci/run` installs it
//! from this checkout first). Without it the test skips with a notice,
//! unless `TAUT_REQUIRE_PYTHON=1` (set by `.ci/run`) makes that a failure.

use std::path::Path;
use std::process::Command;

#[test]
fn python_module_pytest_suite() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let probe = Command::new("python3")
        .args([
            "-c",
            "import taut, numpy, scipy, pytest; print(taut.__file__)",
        ])
        .output();
    let why = match &probe {
        Err(e) => Some(format!("python3: {e}")),
        Ok(o) if !o.status.success() => Some(format!(
            "the module is not installed (pip install ./python; also numpy scipy pytest): {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )),
        Ok(_) => None,
    };
    if let Some(why) = why {
        if std::env::var("TAUT_REQUIRE_PYTHON").as_deref() == Ok("1") {
            panic!("TAUT_REQUIRE_PYTHON=1 but {why}");
        }
        eprintln!("notice: skipping the Python module's tests: {why}");
        return;
    }
    let o = Command::new("python3")
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "python/tests",
        ])
        .current_dir(root)
        .env("TAUT_BIN", assert_cmd::cargo::cargo_bin("taut"))
        .output()
        .unwrap();
    let out = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "pytest python/tests failed:\n{out}");
    eprintln!(
        "{}",
        out.lines()
            .rev()
            .find(|l| l.contains("passed"))
            .unwrap_or("")
    );
}
