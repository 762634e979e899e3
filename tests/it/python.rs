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
