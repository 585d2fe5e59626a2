//! Headless Chromium for the tests of the HTML pages (`report`, `compare`):
//! a screenshot and a DOM dump of a page, with no console error, every
//! figure present and no image of a missing file. Without a browser the
//! check is skipped, except under `CI=true`, where it fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The Chromium binary: `$CHROMIUM`, else `chromium` or `chromium-browser` on PATH.
fn chromium() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("CHROMIUM") {
        return Some(PathBuf::from(path));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|dir| ["chromium", "chromium-browser"].map(|name| dir.join(name)))
        .find(|candidate| candidate.is_file())
}

/// Runs headless Chromium with `extra` on `page`; returns (stdout, stderr).
fn run_chromium(browser: &Path, page: &Path, profile: &Path, extra: &[String]) -> (String, String) {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let mut args: Vec<String> = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ]
    .map(String::from)
    .to_vec();
    args.push(format!("--user-data-dir={}", profile.display()));
    args.extend_from_slice(extra);
    args.push(url);
    let out_path = profile.with_extension("stdout");
    let err_path = profile.with_extension("stderr");
    let mut child = Command::new(browser)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", browser.display()));
    // A hung browser must not hang the suite.
    let deadline = Instant::now() + Duration::from_secs(180);
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("chromium did not finish within 180 s: {args:?}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    (
        std::fs::read_to_string(&out_path).unwrap_or_default(),
        std::fs::read_to_string(&err_path).unwrap_or_default(),
    )
}

fn console_errors(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| {
            let lower = l.to_lowercase();
            l.contains("CONSOLE") && (lower.contains("error") || l.contains("Uncaught"))
        })
        .collect()
}

/// Screenshot and DOM dump of `page`: no console error, every figure in
/// the DOM, no `<img>` of a missing file; the screenshot is kept in the
/// target directory as `shot_name`.
pub fn render_in_chromium(page: &Path, figure_ids: &[String], tmp: &Path, shot_name: &str) {
    let Some(browser) = chromium() else {
        // Outside CI a missing browser only skips the rendering; in CI
        // (`CI=true`, set by .ci/run's callers) it is a failure, so the test
        // cannot pass there without having rendered the page.
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but no chromium on PATH and no $CHROMIUM: .ci/run installs Debian's chromium"
        );
        println!("browser test SKIPPED: no chromium on PATH (install Debian's chromium)");
        return;
    };
    let screenshot = tmp.join("report-screenshot.png");
    let (_, stderr) = run_chromium(
        &browser,
        page,
        &tmp.join("profile-shot"),
        &[
            format!("--screenshot={}", screenshot.display()),
            "--window-size=1400,4000".into(),
        ],
    );
    assert!(
        console_errors(&stderr).is_empty(),
        "console errors: {stderr}"
    );
    assert!(screenshot.exists(), "no screenshot: {stderr}");
    let png = std::fs::read(&screenshot).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "the screenshot is a PNG");
    let target = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("the target directory")
        .join(shot_name);
    std::fs::copy(&screenshot, &target).unwrap();
    println!("screenshot: {}", target.display());

    let (dom, stderr) = run_chromium(
        &browser,
        page,
        &tmp.join("profile-dom"),
        &["--dump-dom".into()],
    );
    assert!(
        console_errors(&stderr).is_empty(),
        "console errors: {stderr}"
    );
    for id in figure_ids {
        assert!(
            dom.contains(&format!("id=\"{id}\"")),
            "figure {id} missing from the DOM"
        );
    }
    let base = page.parent().unwrap();
    for img in dom.split("<img").skip(1) {
        let src = img
            .split("src=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .unwrap_or("");
        assert!(base.join(src).exists(), "<img> of a missing file {src}");
    }
}
