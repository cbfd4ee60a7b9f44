//! `--look-from X,Y,Z --look-at X,Y,Z --fov DEG` on `render`, `compare` and `bench`: they move
//! the camera, and bad values are one `error:` line with exit status 1.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn penumbra(args: &[&str]) -> Output {
    let runtime = std::env::temp_dir().join("penumbra-xdg");
    std::fs::create_dir_all(&runtime).unwrap();
    Command::new(env!("CARGO_BIN_EXE_penumbra")).args(args).env("XDG_RUNTIME_DIR", runtime).output().expect("run penumbra")
}

fn ok(args: &[&str]) {
    let out = penumbra(args);
    assert!(out.status.success(), "penumbra {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("penumbra-look-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn pixels(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgb8().into_raw()
}

#[test]
fn look_flags_move_the_camera() {
    let dir = temp_dir("move");
    let render = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec!["render", "--scene", "plane-sphere", "--width", "48", "--height", "32", "--out", s(&out)];
        args.extend_from_slice(extra);
        ok(&args);
        pixels(&out)
    };
    let own = render("own.png", &[]);
    let moved = render("moved.png", &["--look-from", "3,4,5", "--look-at", "0,0.5,0"]);
    let wider = render("wider.png", &["--look-from", "3,4,5", "--look-at", "0,0.5,0", "--fov", "90"]);
    let fov_only = render("fov.png", &["--fov", "20"]);
    let differing = |a: &[u8], b: &[u8]| a.iter().zip(b).filter(|(x, y)| x.abs_diff(**y) > 8).count();
    for (label, image) in [("moved", &moved), ("wider", &wider), ("fov only", &fov_only)] {
        assert!(differing(&own, image) > 100, "{label}: only {} channels changed", differing(&own, image));
    }
    assert!(differing(&moved, &wider) > 100, "--fov changed nothing");
    // The same look is the same image (negative numbers after a space work too).
    assert_eq!(render("again.png", &["--look-from", "3,4,5", "--look-at", "0,0.5,0"]), moved);
    ok(&["render", "--scene", "plane-sphere", "--width", "16", "--look-from", "-3,2,-4", "--look-at", "0,0,0", "--out", s(&dir.join("neg.png"))]);
    ok(&["compare", "--scene", "plane-sphere", "--techniques", "none", "--width", "16", "--look-from", "3,4,5", "--look-at", "0,0,0", "--fov", "40", "--out", s(&dir.join("report"))]);
    ok(&["bench", "--scene", "plane-sphere", "--width", "16", "--height", "16", "--frames", "1", "--warmup", "0", "--look-from", "3,4,5", "--look-at", "0,0,0", "--fov", "40"]);
}

#[test]
fn bad_look_values_are_errors_with_status_1() {
    let dir = temp_dir("bad");
    let png = dir.join("x.png");
    let cases: &[(&[&str], &str)] = &[
        (&["--look-from", "1,2", "--look-at", "0,0,0"], "--look-from"),
        (&["--look-from", "1,2,x", "--look-at", "0,0,0"], "--look-from"),
        (&["--look-from", "1,2,3", "--look-at", "0,nan,0"], "--look-at"),
        (&["--look-from", "1,2,3"], "needs --look-at"),
        (&["--look-at", "1,2,3"], "needs --look-from"),
        (&["--look-from", "1,2,3", "--look-at", "1,2,3"], "same point"),
        (&["--fov", "0"], "--fov"),
        (&["--fov", "180"], "--fov"),
        (&["--fov", "-10"], "--fov"),
        (&["--fov", "wide"], "--fov"),
    ];
    for (command, extra) in [("render", vec!["--out", s(&png)]), ("compare", vec!["--techniques", "none", "--out", s(&dir)]), ("bench", vec!["--frames", "1"])] {
        for (flags, expected) in cases {
            let mut args = vec![command, "--scene", "plane-sphere", "--width", "16"];
            args.extend_from_slice(&extra);
            args.extend_from_slice(flags);
            let out = penumbra(&args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "penumbra {args:?}: {stderr}");
            assert!(stderr.starts_with("error:") && stderr.contains(expected) && !stderr.contains("panicked"), "penumbra {args:?}: {stderr}");
            assert_eq!(stderr.lines().count(), 1, "penumbra {args:?}: {stderr}");
        }
    }
}
