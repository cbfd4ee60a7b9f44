//! `penumbra view` in a real window, on an X server of its own (Xvfb, which scripts/setup.sh
//! installs: these tests fail rather than skip without it), on lavapipe.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// An Xvfb server on a free display, stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        // Displays from 90 + a per-process offset, skipping ones whose lock file exists (another
        // server, or a test binary running beside this one).
        let first = 90 + std::process::id() % 400;
        for n in first..first + 100 {
            if Path::new(&format!("/tmp/.X{n}-lock")).exists() {
                continue;
            }
            let child = Command::new("Xvfb")
                .args([format!(":{n}"), "-screen".into(), "0".into(), "1600x1200x24".into(), "-nolisten".into(), "tcp".into()])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn();
            let mut child = match child {
                Ok(child) => child,
                Err(e) => panic!("cannot start Xvfb ({e}): install it (apt-get install xvfb; scripts/setup.sh does)"),
            };
            let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(10) {
                if let Ok(Some(_)) = child.try_wait() {
                    break; // lost the race for this display; try the next
                }
                if socket.exists() {
                    return Xvfb { child, display: format!(":{n}") };
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        panic!("no free X display for Xvfb");
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn penumbra(args: &[&str], display: Option<&str>) -> Output {
    let runtime = std::env::temp_dir().join("penumbra-xdg");
    std::fs::create_dir_all(&runtime).unwrap();
    let mut command = Command::new(env!("CARGO_BIN_EXE_penumbra"));
    command.args(args).env("XDG_RUNTIME_DIR", runtime).env_remove("WAYLAND_DISPLAY");
    match display {
        Some(display) => command.env("DISPLAY", display),
        None => command.env_remove("DISPLAY"),
    };
    command.output().expect("run penumbra")
}

fn ok(args: &[&str], display: Option<&str>) -> String {
    let out = penumbra(args, display);
    assert!(out.status.success(), "penumbra {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).to_string()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("penumbra-view-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn rgb(path: &Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8()
}

/// The printed `penumbra render ...` line, as words (the test's paths need no quoting).
fn render_command(stdout: &str) -> Vec<String> {
    let line = stdout.lines().find(|l| l.starts_with("penumbra render ")).unwrap_or_else(|| panic!("no render command printed:\n{stdout}"));
    line.split_whitespace().skip(1).map(str::to_string).collect()
}

/// The screenshot is `penumbra render`'s PNG to the bit: the viewer encodes levels by the CPU
/// encoding's own thresholds (penumbra-view's display.rs), not by the GPU's pow().
const MAX_LEVEL_DIFFERENCE: u8 = 0;
const MAX_DIFFERING_FRACTION: f64 = 0.0;

fn assert_same_image(a: &Path, b: &Path) {
    let (a_img, b_img) = (rgb(a), rgb(b));
    assert_eq!(a_img.dimensions(), b_img.dimensions(), "{} vs {}", a.display(), b.display());
    let (mut differing, mut worst) = (0usize, 0u8);
    for (p, q) in a_img.as_raw().iter().zip(b_img.as_raw()) {
        let d = p.abs_diff(*q);
        worst = worst.max(d);
        differing += (d > 0) as usize;
    }
    let fraction = differing as f64 / a_img.as_raw().len() as f64;
    eprintln!("{} vs {}: worst {worst} levels, {:.4} % of channels differ", a.display(), b.display(), 100.0 * fraction);
    assert!(worst <= MAX_LEVEL_DIFFERENCE && fraction <= MAX_DIFFERING_FRACTION, "{} vs {}: worst {worst} levels, {:.4} % of channels differ", a.display(), b.display(), 100.0 * fraction);
}

#[test]
fn the_viewport_screenshot_is_the_render_of_the_same_view() {
    let x = Xvfb::start();
    let dir = temp_dir("screenshot");
    for (scene, technique, sets) in [
        ("plane-sphere", "shadow_map", vec![]),
        ("columns", "shadow_volume", vec![]),
        ("area-light", "shadow_map", vec!["--set", "filter=pcss"]),
        // A technique whose radiance is its own, computed on the CPU and uploaded.
        ("cornell", "reference", vec!["--set", "light_samples=16"]),
        // Under an ambient sky with ambient occlusion: the printed command carries both.
        ("columns", "none", vec!["--ambient", "0.7", "--ao", "gtao", "--set", "ao.radius=0.5"]),
    ] {
        let shot = dir.join(format!("{scene}-{technique}-view.png"));
        let mut args = vec!["view", "--scene", scene, "--technique", technique, "--width", "160", "--height", "120", "--frames", "3", "--screenshot", s(&shot)];
        args.extend_from_slice(&sets);
        let stdout = ok(&args, Some(&x.display));
        assert_eq!(rgb(&shot).dimensions(), (160, 120), "the screenshot is the viewport's size");
        // The command the viewer printed renders the same frame...
        let mut command = render_command(&stdout);
        let out = command.iter().position(|w| w == "--out").expect("--out") + 1;
        let rendered = dir.join(format!("{scene}-{technique}-render.png"));
        command[out] = s(&rendered).to_string();
        let command: Vec<&str> = command.iter().map(String::as_str).collect();
        ok(&command, None);
        assert_same_image(&shot, &rendered);
        // ... and so does plain `render` of the scene's camera at that size, since the camera
        // was not moved.
        let plain = dir.join(format!("{scene}-{technique}-plain.png"));
        let mut args = vec!["render", "--scene", scene, "--technique", technique, "--width", "160", "--height", "120", "--out", s(&plain)];
        args.extend_from_slice(&sets);
        ok(&args, None);
        assert_same_image(&shot, &plain);
    }
}

#[test]
fn a_moved_camera_screenshot_is_the_render_of_its_printed_command() {
    let x = Xvfb::start();
    let dir = temp_dir("moved");
    let shot = dir.join("view.png");
    let look = ["--look-from", "4,3,6", "--look-at", "0,0.5,0", "--fov", "50"];
    let mut args = vec!["view", "--scene", "plane-sphere", "--technique", "shadow_volume", "--width", "128", "--height", "96", "--frames", "2", "--screenshot", s(&shot)];
    args.extend_from_slice(&look);
    let stdout = ok(&args, Some(&x.display));
    let command = render_command(&stdout);
    assert!(command.windows(2).any(|w| w[0] == "--look-from" && w[1] == "4,3,6"), "{command:?}");
    let plain = dir.join("render.png");
    let mut args = vec!["render", "--scene", "plane-sphere", "--technique", "shadow_volume", "--width", "128", "--height", "96", "--out", s(&plain)];
    args.extend_from_slice(&look);
    ok(&args, None);
    assert_same_image(&shot, &plain);
}

#[test]
fn the_ui_screenshot_is_the_whole_window() {
    let x = Xvfb::start();
    let dir = temp_dir("ui");
    let (viewport, window) = (dir.join("viewport.png"), dir.join("window.png"));
    let base = ["view", "--scene", "plane-sphere", "--width", "160", "--height", "120", "--frames", "2", "--screenshot"];
    ok(&[&base[..], &[s(&viewport)]].concat(), Some(&x.display));
    ok(&[&base[..], &[s(&window), "--screenshot-ui"]].concat(), Some(&x.display));
    let (v, w) = (rgb(&viewport), rgb(&window));
    assert!(w.width() > v.width() && w.height() == v.height(), "window {:?}, viewport {:?}", w.dimensions(), v.dimensions());
    // The viewport is the window's right part.
    let x0 = w.width() - v.width();
    let differing = (0..v.height()).flat_map(|y| (0..v.width()).map(move |x| (x, y))).filter(|&(x, y)| v.get_pixel(x, y) != w.get_pixel(x0 + x, y)).count();
    assert!(differing < (v.width() * v.height() / 100) as usize, "{differing} viewport pixels differ in the window");
}

#[test]
fn no_display_and_bad_input_are_errors_with_status_1() {
    let dir = temp_dir("errors");
    let shot = dir.join("x.png");
    let cases: &[(&[&str], &str)] = &[
        (&["view", "--scene", "plane-sphere", "--frames", "1"], "display"),
        (&["view", "--scene", "plane-sphere", "--technique", "nope", "--frames", "1"], "known techniques"),
        (&["view", "--scene", "plane-sphere", "--set", "taps=4", "--frames", "1"], "known keys"),
        (&["view", "--scene", "no-such-scene.glb", "--frames", "1"], "no-such-scene.glb"),
        (&["view", "--scene", "plane-sphere", "--screenshot", s(&shot)], "--frames"),
        (&["view", "--scene", "plane-sphere", "--look-from", "1,2", "--look-at", "0,0,0"], "--look-from"),
    ];
    for (args, expected) in cases {
        let out = penumbra(args, None);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "penumbra {args:?}: {stderr}");
        assert!(stderr.contains("error:") && stderr.contains(expected) && !stderr.contains("panicked"), "penumbra {args:?}: {stderr}");
    }
    // A display but no GPU adapter.
    let x = Xvfb::start();
    let runtime = std::env::temp_dir().join("penumbra-xdg");
    let out = Command::new(env!("CARGO_BIN_EXE_penumbra"))
        .args(["view", "--scene", "plane-sphere", "--frames", "1"])
        .env("XDG_RUNTIME_DIR", runtime)
        .env("DISPLAY", &x.display)
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error:") && stderr.contains("no GPU adapter found") && !stderr.contains("panicked"), "{stderr}");
}

#[test]
fn view_has_help() {
    let stdout = ok(&["view", "--help"], None);
    for flag in ["--scene", "--technique", "--set", "--frames", "--screenshot", "--screenshot-ui", "--look-from", "--look-at", "--fov"] {
        assert!(stdout.contains(flag), "view --help lacks {flag}:\n{stdout}");
    }
}

#[test]
fn the_printed_command_carries_the_flags_that_change_the_frame() {
    let x = Xvfb::start();
    let dir = temp_dir("flags");
    let shot = dir.join("view.png");
    let flags = ["--light", "point:-1,3,2:20", "--ambient", "0.05", "--exposure", "2", "--terminator", "raw", "--set", "filter=pcf", "--set", "taps=9"];
    let mut args = vec!["view", "--scene", "plane-sphere", "--technique", "shadow_map", "--width", "120", "--height", "90", "--frames", "2", "--screenshot", s(&shot)];
    args.extend_from_slice(&flags);
    let stdout = ok(&args, Some(&x.display));
    let mut command = render_command(&stdout);
    for pair in flags.chunks(2) {
        assert!(command.windows(2).any(|w| w[0] == pair[0] && w[1] == pair[1]), "{pair:?} missing from {command:?}");
    }
    let out = command.iter().position(|w| w == "--out").unwrap() + 1;
    let rendered = dir.join("render.png");
    command[out] = s(&rendered).to_string();
    let command: Vec<&str> = command.iter().map(String::as_str).collect();
    ok(&command, None);
    assert_same_image(&shot, &rendered);
}
