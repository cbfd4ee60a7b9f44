//! report.html in a real browser: Debian's headless Chromium loads the page from disk, runs its
//! onload script, and dumps the DOM; every image must resolve and nothing may reach the console.
//!
//! CI installs Chromium (scripts/setup.sh), so a missing browser fails the test rather than
//! skipping it.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";
/// Generous: a cold start on a loaded 2-core machine takes a few seconds.
const TIMEOUT: Duration = Duration::from_secs(120);

struct Run {
    dom: String,
    log: String,
}

/// Headless, offline and stateless: a fresh profile, no network services, no GPU; the
/// virtual-time budget lets the load event (and the page's script) finish before the dump.
fn dump_dom(page: &Path, scratch: &Path) -> Run {
    let profile = scratch.join("profile");
    let (dom_path, log_path) = (scratch.join("dom.html"), scratch.join("chromium.log"));
    let mut child = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("file://{}", page.display()))
        .stdin(Stdio::null())
        // Files, not pipes: the DOM dump can outgrow a pipe buffer while we wait.
        .stdout(std::fs::File::create(&dom_path).unwrap())
        .stderr(std::fs::File::create(&log_path).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {CHROMIUM}: {e}"));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            child.kill().ok();
            child.wait().ok();
            panic!("{CHROMIUM} did not finish within {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let run = Run { dom: std::fs::read_to_string(dom_path).unwrap(), log: std::fs::read_to_string(log_path).unwrap() };
    assert!(status.success(), "{CHROMIUM} exited with {status}; its log:\n{}", run.log);
    run
}

/// The value of `name="…"` in the first tag that has it.
fn attribute<'a>(dom: &'a str, name: &str) -> Option<&'a str> {
    let start = dom.find(&format!(" {name}=\""))? + name.len() + 3;
    dom[start..].split('"').next()
}

/// The opening tag of the `<svg>` whose `data-chart` is `chart`, as the browser left it.
fn chart_tag<'a>(dom: &'a str, chart: &str) -> &'a str {
    let at = dom.find(&format!("data-chart=\"{chart}\"")).unwrap_or_else(|| panic!("no {chart} chart in the DOM"));
    let start = dom[..at].rfind("<svg").unwrap();
    &dom[start..start + dom[start..].find('>').unwrap()]
}

/// The laid-out size the page's script wrote on a chart, in CSS pixels.
fn rendered_size(tag: &str) -> (u32, u32) {
    let size = attribute(tag, "data-rendered-size").unwrap_or_else(|| panic!("the script did not measure {tag}"));
    let (w, h) = size.split_once('x').unwrap();
    (w.parse().unwrap(), h.parse().unwrap())
}

#[test]
fn report_renders_in_headless_chromium_with_every_image_and_no_console_output() {
    assert!(
        Path::new(CHROMIUM).exists(),
        "{CHROMIUM} is missing: install Debian's Chromium with `apt-get install -y chromium` \
         (CI installs it through scripts/setup.sh); this test does not skip"
    );
    let dir = tempfile::tempdir().unwrap();
    let comparison = common::write_fake_comparison(dir.path());
    let files = penumbra_metrics::write_report(dir.path(), &comparison).unwrap();
    let expected_images = std::fs::read_to_string(&files.html).unwrap().matches("<img ").count();
    assert!(expected_images >= 20, "the fake report shows {expected_images} images");

    let scratch = tempfile::tempdir().unwrap();
    let run = dump_dom(&files.html, scratch.path());

    let total = attribute(&run.dom, "data-images-total");
    let loaded = attribute(&run.dom, "data-images-loaded");
    let expected = expected_images.to_string();
    assert_eq!(total, Some(expected.as_str()), "the onload script did not run over every image");
    assert_eq!(loaded, Some(expected.as_str()), "images failed to load");

    assert_eq!(run.dom.matches("class=\"summary-row\"").count(), comparison.techniques.len());
    assert!(run.dom.contains("data-technique=\"shadow-map\""));
    assert!(run.dom.contains("<title>fake &lt;scene&gt; &amp; co"), "the injected script ran or the title is wrong");

    // Both charts are laid out with a size; the error-versus-time chart draws every ranked
    // entry's point inside itself, once per panel.
    let (w, h) = rendered_size(chart_tag(&run.dom, "summary"));
    assert!(w > 100 && h > 20, "summary chart laid out at {w}x{h}");
    let tag = chart_tag(&run.dom, "error-vs-time");
    let (w, h) = rendered_size(tag);
    assert!(w > 300 && h > 150, "error-vs-time chart laid out at {w}x{h}");
    let points = 2 * comparison.techniques.iter().filter(|t| !t.baseline).count();
    assert_eq!(attribute(tag, "data-points-drawn"), Some(points.to_string().as_str()), "{tag}");
    let svg = run.dom.split("id=\"error-vs-time\"").nth(1).unwrap().split("</svg>").next().unwrap();
    assert_eq!(svg.matches("<circle class=\"point").count(), points);

    let console: Vec<&str> = run.log.lines().filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught")).collect();
    assert!(console.is_empty(), "the page wrote to the console:\n{}", console.join("\n"));
}
