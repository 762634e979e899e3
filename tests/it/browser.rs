//! The browser test of `taut explore` (`tests/browser/test_explore.py`:
//! Debian's Chromium driven by Playwright), run from `cargo test` so that
//! the README's one test command covers it. Without Python, Playwright or
//! Chromium it skips with a notice, unless `TAUT_REQUIRE_BROWSER=1` (set by
//! `.ci/run`, which installs them) makes that a failure.

use std::path::Path;
use std::process::Command;

fn missing() -> Option<String> {
    let py = Command::new("python3")
        .args(["-c", "import playwright.sync_api, pytest"])
        .output();
    match py {
        Err(e) => return Some(format!("python3: {e}")),
        Ok(o) if !o.status.success() => {
            return Some("the Python packages playwright and pytest are not installed".into())
        }
        Ok(_) => {}
    }
    let chromium = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .any(|p| Path::new(p).exists());
    (!chromium).then(|| "Chromium is not installed (apt-get install chromium)".into())
}

#[test]
fn explorer_in_chromium() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let shots = std::env::var("TAUT_SCREENSHOTS")
        .unwrap_or_else(|_| root.join("target/screenshots").display().to_string());
    let env = [
        ("TAUT_SCREENSHOTS", shots.clone()),
        ("TAUT_REQUIRE_BROWSER", "1".to_string()),
    ];
    if super::common::pytest("tests/browser", &env, "TAUT_REQUIRE_BROWSER", missing()).is_some() {
        eprintln!("browser test passed; screenshots in {shots}");
    }
}
