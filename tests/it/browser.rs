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
    if let Some(why) = missing() {
        if std::env::var("TAUT_REQUIRE_BROWSER").as_deref() == Ok("1") {
            panic!("TAUT_REQUIRE_BROWSER=1 but {why}");
        }
        eprintln!("notice: skipping the browser test: {why}");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let shots = std::env::var("TAUT_SCREENSHOTS")
        .unwrap_or_else(|_| root.join("target/screenshots").display().to_string());
    let o = Command::new("python3")
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "tests/browser",
        ])
        .current_dir(root)
        .env("TAUT_BIN", assert_cmd::cargo::cargo_bin("taut"))
        .env("TAUT_SCREENSHOTS", &shots)
        .env("TAUT_REQUIRE_BROWSER", "1")
        .output()
        .unwrap();
    let out = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "pytest tests/browser failed:\n{out}");
    eprintln!("browser test passed; screenshots in {shots}");
}
