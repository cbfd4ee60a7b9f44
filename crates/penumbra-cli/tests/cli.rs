//! The CLI contract, run as a user runs it: every command, every AOV, and bad input that must
//! end in one clear error and a non-zero exit, never a panic.

use glam::Vec3;
use penumbra::frame::View;
use penumbra::frame::images::read_exr;
use penumbra_scene::LightKind;
use penumbra_scene::radiometry::{lambertian_radiance, punctual_irradiance};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn command(args: &[&str]) -> Command {
    let runtime = std::env::temp_dir().join("penumbra-xdg");
    std::fs::create_dir_all(&runtime).unwrap();
    let mut command = Command::new(env!("CARGO_BIN_EXE_penumbra"));
    command.args(args).env("XDG_RUNTIME_DIR", runtime);
    command
}

fn penumbra(args: &[&str]) -> Output {
    command(args).output().expect("run penumbra")
}

fn ok(args: &[&str]) -> Output {
    let out = penumbra(args);
    assert!(out.status.success(), "penumbra {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    out
}

/// Runs a command that must fail cleanly; returns its stderr.
fn fails(args: &[&str]) -> String {
    let out = penumbra(args);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "penumbra {args:?} should have failed");
    assert!(!stderr.contains("panicked"), "penumbra {args:?} panicked:\n{stderr}");
    assert!(stderr.contains("error"), "penumbra {args:?} printed no error:\n{stderr}");
    stderr
}

/// A fresh directory per test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("penumbra-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn channel<'a>(channels: &'a [(String, Vec<f32>)], name: &str) -> &'a [f32] {
    &channels.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no channel {name}")).1
}

#[test]
fn help_works_for_every_command() {
    for args in [
        vec!["--help"],
        vec!["render", "--help"],
        vec!["techniques", "--help"],
        vec!["scene", "--help"],
        vec!["scene", "list", "--help"],
        vec!["scene", "export", "--help"],
        vec!["scene", "info", "--help"],
        vec!["bench", "--help"],
    ] {
        let out = ok(&args);
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"), "{args:?}");
    }
}

#[test]
fn techniques_lists_the_registry_as_text_and_json() {
    let text = String::from_utf8(ok(&["techniques"]).stdout).unwrap();
    assert!(text.contains("none"));
    let json: serde_json::Value = serde_json::from_slice(&ok(&["techniques", "--json"]).stdout).unwrap();
    let names: Vec<&str> = json.as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    let registry: Vec<&str> = penumbra::REGISTRY.iter().map(|t| t.name).collect();
    assert_eq!(names, registry);
    // Debug AOVs are listed with their technique.
    let shadow_map = json.as_array().unwrap().iter().find(|t| t["name"] == "shadow_map").unwrap();
    let aovs: Vec<&str> = shadow_map["debug_aovs"].as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap()).collect();
    assert_eq!(aovs, ["shadow_map", "texel_density"]);
    // What each technique makes of cut-outs and translucent casters, in both forms.
    for t in json.as_array().unwrap() {
        let materials = &t["materials"];
        assert!(materials["cutouts"].as_str().is_some_and(|s| !s.is_empty()) && materials["translucent"].as_str().is_some_and(|s| !s.is_empty()), "{t}");
    }
    assert_eq!(shadow_map["materials"]["cutouts"], penumbra::registry::find("shadow_map").unwrap().materials.cutouts);
    let text = String::from_utf8(ok(&["techniques"]).stdout).unwrap();
    assert!(text.contains("    cut-outs: alpha-tested in the caster pass") && text.contains("    translucent casters: a transmittance map"), "{text}");
    assert!(text.contains("--aov texel_density=FILE.exr") && text.contains("warp=<one of uniform|psm|lispsm|cascades>"), "{text}");
    // Every parameter's accepted words or range, for tools that build widgets from the table.
    let params = shadow_map["params"].as_array().unwrap();
    let param = |key: &str| params.iter().find(|p| p["key"] == key).unwrap();
    assert_eq!(param("filter")["choices"], serde_json::json!(["none", "pcf", "poisson", "hardware", "pcss", "vsm", "esm"]));
    assert_eq!((param("size")["min"].as_i64(), param("size")["max"].as_i64()), (Some(16), Some(8192)));
    assert_eq!((param("lambda")["min"].as_f64(), param("lambda")["max"].as_f64()), (Some(0.0), Some(1.0)));
    assert!(param("receiver_plane").get("choices").is_none() && param("receiver_plane").get("min").is_none());
    for t in json.as_array().unwrap() {
        for p in t["params"].as_array().unwrap() {
            let typed = match p["type"].as_str().unwrap() {
                "choice" => p["choices"].as_array().is_some_and(|c| c.iter().any(|w| *w == p["default"])),
                "int" | "float" => p["min"].is_number() && p["max"].is_number(),
                _ => true,
            };
            assert!(typed, "{}.{}: {p}", t["name"], p["key"]);
        }
    }
    assert_eq!(shadow_map["rules"][0]["keys"], serde_json::json!(["filter", "taps"]));
    let inputs = |name: &str| json.as_array().unwrap().iter().find(|t| t["name"] == name).unwrap()["frame_inputs"].clone();
    assert_eq!(inputs("shadow_volume"), serde_json::json!(["camera_depth_stencil"]));
    assert_eq!(inputs("reference"), serde_json::json!(["cpu_gbuffer"]));
}

#[test]
fn a_rule_between_parameters_fails_before_any_gpu_work() {
    let dir = temp_dir("rules");
    let png = dir.join("x.png");
    // No adapter matches this name: had the GPU been opened first, that would be the error.
    let fails_without_gpu = |args: &[&str]| {
        let out = command(args).env("WGPU_ADAPTER_NAME", "no-such-adapter").output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(!out.status.success() && !stderr.contains("panicked") && !stderr.contains("WGPU_ADAPTER_NAME"), "{stderr}");
        stderr
    };
    let render = ["render", "--scene", "plane-sphere", "--technique", "shadow_map", "--set", "filter=pcf", "--set", "taps=10", "--out", s(&png)];
    let message = fails_without_gpu(&render);
    assert!(message.starts_with("error: ") && message.contains("filter=pcf") && message.contains("taps=10") && message.contains("square"), "{message}");
    let message = fails_without_gpu(&["bench", "--scene", "plane-sphere", "--technique", "shadow_map", "--set", "filter=poisson", "--set", "taps=40"]);
    assert!(message.contains("filter=poisson") && message.contains("taps=40"), "{message}");
    let compare = ["compare", "--scene", "plane-sphere", "--techniques", "none", "--variant", "shadow_map filter=pcss taps=33", "--out", s(&dir)];
    let message = fails_without_gpu(&compare);
    assert!(message.contains("filter=pcss") && message.contains("taps=33"), "{message}");
}

#[test]
fn every_builtin_scene_lists_exports_and_reloads() {
    let dir = temp_dir("export");
    let list = String::from_utf8(ok(&["scene", "list"]).stdout).unwrap();
    let names: Vec<&str> = list.lines().collect();
    assert_eq!(names, penumbra_scene::builtin::NAMES);
    for name in names {
        let glb = dir.join(format!("{name}.glb"));
        ok(&["scene", "export", name, "--out", s(&glb)]);
        let info: serde_json::Value = serde_json::from_slice(&ok(&["scene", "info", s(&glb), "--json"]).stdout).unwrap();
        let original = penumbra_scene::builtin::by_name(name).unwrap();
        assert_eq!(info["triangles"].as_u64().unwrap() as usize, original.triangle_count(), "{name}");
        assert_eq!(info["lights"].as_array().unwrap().len(), original.lights.len(), "{name}");
        assert_eq!(info["cameras"].as_u64().unwrap() as usize, original.cameras.len(), "{name}");
    }
}

#[test]
fn plane_sphere_ground_radiance_matches_the_closed_form() {
    let dir = temp_dir("closed-form");
    let (png, radiance, depth, normal, visibility) =
        (dir.join("x.png"), dir.join("r.exr"), dir.join("d.exr"), dir.join("n.exr"), dir.join("v.exr"));
    ok(&[
        "render", "--scene", "plane-sphere", "--technique", "none", "--out", s(&png),
        "--aov", &format!("radiance={}", s(&radiance)),
        "--aov", &format!("depth={}", s(&depth)),
        "--aov", &format!("normal={}", s(&normal)),
        "--aov", &format!("visibility={}", s(&visibility)),
    ]);
    let png_image = image::open(&png).unwrap();
    assert_eq!((png_image.width(), png_image.height()), (512, 512));

    let scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
    let LightKind::Point { .. } = scene.lights[0].kind else { panic!("plane-sphere has one point light") };
    let (w, h, rad) = read_exr(&radiance).unwrap();
    let (_, _, dep) = read_exr(&depth).unwrap();
    let (_, _, nor) = read_exr(&normal).unwrap();
    let (_, _, vis) = read_exr(&visibility).unwrap();
    assert_eq!((w, h), (512, 512));
    let view = View::new(&scene.cameras[0], w as f32 / h as f32);
    let world_from_clip = view.clip_from_world.inverse();
    let (r, g, b, z) = (channel(&rad, "R"), channel(&rad, "G"), channel(&rad, "B"), channel(&dep, "Z"));
    let (nx, ny, nz) = (channel(&nor, "R"), channel(&nor, "G"), channel(&nor, "B"));
    let s0 = channel(&vis, "light0");
    let ground_albedo = scene.materials[scene.meshes[0].material].base_color;
    let mut checked = 0;
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !z[i].is_finite() {
                assert_eq!(s0[i], 1.0, "background S_l must be 1");
                assert_eq!(r[i] + g[i] + b[i], 0.0, "background must be black");
                continue;
            }
            let n = Vec3::new(nx[i], ny[i], nz[i]);
            assert!((n.length() - 1.0).abs() < 1e-4, "normal AOV must be unit, got {n}");
            assert!(s0[i] == 0.0 || s0[i] == 1.0, "hard light S_l must be 0 or 1");
            // The pixel centre's ray, at the depth AOV's distance.
            let ndc = glam::Vec2::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / h as f32 * 2.0);
            let far = world_from_clip.project_point3(ndc.extend(0.5));
            let p = view.ws_eye + (far - view.ws_eye).normalize() * z[i];
            if p.y.abs() > 1e-3 || n.y < 0.999 {
                continue; // not the ground plane
            }
            let want = lambertian_radiance(ground_albedo, punctual_irradiance(&scene.lights[0].kind, p, n).unwrap());
            let got = Vec3::new(r[i], g[i], b[i]);
            let err = ((got - want).abs() / want.max(Vec3::splat(1e-4))).max_element();
            assert!(err < 5e-3, "ground pixel ({x},{y}) at {p}: {got} vs closed form {want} ({:.3} %)", err * 100.0);
            checked += 1;
        }
    }
    assert!(checked > 50_000, "only {checked} ground pixels checked");
}

#[test]
fn renders_are_deterministic() {
    let dir = temp_dir("determinism");
    let mut bytes = Vec::new();
    for i in 0..2 {
        let (png, exr) = (dir.join(format!("{i}.png")), dir.join(format!("{i}.exr")));
        ok(&["render", "--scene", "area-light", "--width", "96", "--out", s(&png), "--aov", &format!("visibility={}", s(&exr))]);
        bytes.push((std::fs::read(&png).unwrap(), std::fs::read(&exr).unwrap()));
    }
    assert!(bytes[0] == bytes[1], "two identical renders differ");
}

#[test]
fn every_builtin_scene_renders() {
    let dir = temp_dir("all-scenes");
    for name in penumbra_scene::builtin::NAMES {
        let exr = dir.join(format!("{name}.exr"));
        ok(&["render", "--scene", name, "--width", "64", "--out", s(&exr)]);
        let (_, _, channels) = read_exr(&exr).unwrap();
        let lit = channel(&channels, "R").iter().filter(|v| **v > 0.0).count();
        assert!(lit > 64 * 64 / 10, "{name}: only {lit} lit pixels");
    }
}

#[test]
fn bench_reports_every_pass_as_json() {
    let dir = temp_dir("bench");
    let json = dir.join("bench.json");
    ok(&["bench", "--scene", "plane-sphere", "--width", "64", "--height", "64", "--frames", "3", "--warmup", "1", "--json", s(&json)]);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let labels: Vec<&str> = report["passes"].as_array().unwrap().iter().map(|p| p["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["gbuffer", "visibility/light0", "shade"]);
    for pass in report["passes"].as_array().unwrap() {
        let (min, median, max) = (pass["min_ms"].as_f64().unwrap(), pass["median_ms"].as_f64().unwrap(), pass["max_ms"].as_f64().unwrap());
        assert!(0.0 <= min && min <= median && median <= max, "{pass}");
    }
}

/// `--opaque` renders the same geometry with every material opaque: shadow_map's transmittance
/// passes and the translucent layers, there for foliage's panes, go.
#[test]
fn opaque_renders_without_cut_outs_or_translucent_casters() {
    let dir = temp_dir("bench-opaque");
    let labels = |opaque: bool| {
        let json = dir.join(format!("{opaque}.json"));
        let mut args = vec!["bench", "--scene", "foliage-300", "--technique", "shadow_map", "--set", "size=256", "--width", "32", "--height", "32", "--frames", "1", "--warmup", "0", "--json", s(&json)];
        if opaque {
            args.push("--opaque");
        }
        ok(&args);
        let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        report["passes"].as_array().unwrap().iter().map(|p| p["label"].as_str().unwrap().to_string()).collect::<Vec<_>>()
    };
    let (materials, opaque) = (labels(false), labels(true));
    let transmittance = |labels: &[String]| labels.iter().filter(|l| l.starts_with("shadow_map/") && l.contains("transmittance")).count();
    // Two lights, a product and a nearest layer's product pass each; the panes' layers peeled.
    assert_eq!(transmittance(&materials), 4, "{materials:?}");
    assert!(materials.iter().any(|l| l.starts_with("translucent/peel")), "{materials:?}");
    // Each layer draws the maps of one light of the two again: it starts with the one the
    // atlas holds (the lights go back and forth, layer after layer).
    let layers = materials.iter().filter(|l| l.starts_with("translucent/shade")).count();
    for layer in 0..layers {
        let drawn: Vec<&String> = materials.iter().filter(|l| l.starts_with(&format!("translucent{layer}/shadow_map/casters/"))).collect();
        assert_eq!(drawn.len(), 1, "layer {layer}: {drawn:?}");
    }
    assert!(transmittance(&opaque) == 0 && !opaque.iter().any(|l| l.starts_with("translucent")), "{opaque:?}");
}

/// With no usable XDG_RUNTIME_DIR (CI, a container, ssh as root) Mesa would print "error:
/// XDG_RUNTIME_DIR is invalid or not set in the environment." on every device it opens;
/// penumbra gives it a private folder in the temporary directory instead, and removes it at
/// exit, on success and on error alike. stderr holds penumbra's own lines only.
#[test]
fn without_a_runtime_dir_stderr_holds_penumbra_s_own_lines_only() {
    let dir = temp_dir("runtime-dir");
    let (tmp, png) = (dir.join("tmp"), dir.join("out.png"));
    std::fs::create_dir_all(&tmp).unwrap();
    let run = |runtime: Option<&str>, scene: &str| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_penumbra"));
        command.args(["render", "--scene", scene, "--technique", "shadow_map", "--width", "32", "--out", s(&png)]).env("TMPDIR", &tmp);
        match runtime {
            Some(runtime) => command.env("XDG_RUNTIME_DIR", runtime),
            None => command.env_remove("XDG_RUNTIME_DIR"),
        };
        let out = command.output().expect("run penumbra");
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        for line in stderr.lines() {
            assert!(line.starts_with("warn: ") || line.starts_with("error: ") && !line.contains("XDG_RUNTIME_DIR"), "{runtime:?}: a line not penumbra's: {line:?}\n{stderr}");
        }
        let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(left.is_empty(), "{runtime:?}: left behind in the temporary directory: {left:?}");
        (out.status.success(), stderr)
    };
    for runtime in [None, Some("relative/folder"), Some("/nonexistent/runtime")] {
        assert_eq!(run(runtime, "plane-sphere"), (true, String::new()), "{runtime:?}");
        let (success, stderr) = run(runtime, s(&dir.join("missing.gltf")));
        assert!(!success && stderr.starts_with("error: "), "{runtime:?}: {stderr}");
    }
}

/// Two Ctrl-Cs end penumbra at once (exit 130), and the private runtime folder goes with it.
#[cfg(unix)]
#[test]
fn a_second_ctrl_c_exits_at_once_and_leaves_no_runtime_folder() {
    let dir = temp_dir("runtime-dir-ctrl-c");
    let (tmp, png) = (dir.join("tmp"), dir.join("out.png"));
    std::fs::create_dir_all(&tmp).unwrap();
    // Radiosity on spot-room: tens of seconds of CPU work, stopped two seconds in.
    let child = Command::new(env!("CARGO_BIN_EXE_penumbra"))
        .args(["render", "--scene", "spot-room", "--technique", "radiosity", "--width", "24", "--out", s(&png)])
        .env_remove("XDG_RUNTIME_DIR")
        .env("TMPDIR", &tmp)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run penumbra");
    std::thread::sleep(std::time::Duration::from_secs(2));
    assert_eq!(std::fs::read_dir(&tmp).unwrap().count(), 1, "the private runtime folder, while it runs");
    for _ in 0..2 {
        // SAFETY: kill has no memory-safety preconditions; the pid is our live child's.
        assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) }, 0);
        // Two signals pending at once are delivered as one.
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    // The second signal ends the process (130), unless the first has already stopped the work
    // and main returned (radiosity shows the solution it has: "stopped by Ctrl-C").
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() == Some(130) || stderr.contains("Ctrl-C") || stderr.contains("cancelled"), "{:?}: {stderr}", out.status);
    let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn bench_rays_reports_build_time_and_throughput() {
    let dir = temp_dir("bench-rays");
    let json = dir.join("rays.json");
    ok(&["bench", "rays", "--scene", "plane-sphere", "--width", "32", "--height", "32", "--seconds", "0.05", "--json", s(&json)]);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
    assert_eq!(report["triangles"].as_u64().unwrap() as usize, scene.triangle_count());
    let rays = report["rays"].as_u64().unwrap();
    assert!(rays > 100 && report["occluded"].as_u64().unwrap() < rays, "{report}");
    assert!(report["single_thread_rays_per_s"].as_f64().unwrap() > 0.0 && report["build_ms"].as_f64().unwrap() > 0.0);
    fails(&["bench", "rays", "--scene", "plane-sphere", "--light", "3"]);
}

/// A one-triangle glTF with an external buffer; `edit` changes the JSON before writing.
fn write_gltf(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0];
    std::fs::write(dir.join(format!("{name}.bin")), bytemuck_bytes(&positions)).unwrap();
    let mut json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"uri": format!("{name}.bin"), "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0.0, 0.0, -1.0], "max": [1.0, 0.0, 0.0]}],
    });
    edit(&mut json);
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_string(&json).unwrap()).unwrap();
    path
}

fn bytemuck_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn render_fails(dir: &Path, scene: &str) -> String {
    fails(&["render", "--scene", scene, "--width", "16", "--out", s(&dir.join("x.png"))])
}

#[test]
fn bad_scene_files_are_clear_errors() {
    let dir = temp_dir("bad-scenes");
    let missing = render_fails(&dir, s(&dir.join("missing.glb")));
    assert!(missing.contains("missing.glb"), "{missing}");
    let unknown = render_fails(&dir, "no-such-scene");
    assert!(unknown.contains("plane-sphere"), "the error should list the built-in scenes: {unknown}");

    // A truncated binary glTF.
    let glb = dir.join("whole.glb");
    ok(&["scene", "export", "plane-sphere", "--out", s(&glb)]);
    let bytes = std::fs::read(&glb).unwrap();
    let truncated = dir.join("truncated.glb");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    render_fails(&dir, s(&truncated));

    let out_of_range = write_gltf(&dir, "out-of-range", |j| j["accessors"][0]["count"] = 100.into());
    render_fails(&dir, s(&out_of_range));
    let view_past_buffer = write_gltf(&dir, "bad-view", |j| j["bufferViews"][0]["byteLength"] = 3600.into());
    render_fails(&dir, s(&view_past_buffer));
    let negative = write_gltf(&dir, "negative-light", |j| {
        j["extensionsUsed"] = serde_json::json!(["KHR_lights_punctual"]);
        j["extensions"] = serde_json::json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": -5.0}]}});
        j["nodes"] = serde_json::json!([{"mesh": 0}, {"translation": [0.0, 2.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}]);
        j["scenes"][0]["nodes"] = serde_json::json!([0, 1]);
    });
    let message = render_fails(&dir, s(&negative));
    assert!(message.contains("negative") || message.contains("intensity"), "{message}");

    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let nan = write("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 0 -1\nf 1 2 3\n");
    let message = render_fails(&dir, s(&nan));
    assert!(message.to_lowercase().contains("nan") || message.contains("finite"), "{message}");
    let infinite = write("inf.obj", "v 0 0 0\nv 1 0 0\nv inf 0 -1\nf 1 2 3\n");
    render_fails(&dir, s(&infinite));
    let empty = write("empty.obj", "v 0 0 0\nv 1 0 0\nv 0 0 -1\n");
    render_fails(&dir, s(&empty));
    let garbage = write("garbage.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n");
    render_fails(&dir, s(&garbage));
}

#[test]
fn degenerate_triangles_are_dropped_with_a_warning() {
    let dir = temp_dir("degenerate");
    let obj = dir.join("degenerate.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 0 -1\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n").unwrap();
    let out = ok(&["render", "--scene", s(&obj), "--width", "16", "--out", s(&dir.join("x.png"))]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("warn") && stderr.contains("degenerate"), "expected a warning, got:\n{stderr}");
}

#[test]
fn zero_area_lights_are_errors() {
    let dir = temp_dir("zero-area");
    // An emissive glTF triangle with all three corners on one line.
    let gltf = write_gltf(&dir, "line-light", |j| {
        j["materials"] = serde_json::json!([{"emissiveFactor": [1.0, 1.0, 1.0]}]);
        j["meshes"][0]["primitives"][0]["material"] = 0.into();
    });
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0];
    std::fs::write(dir.join("line-light.bin"), bytemuck_bytes(&positions)).unwrap();
    render_fails(&dir, s(&gltf));
}

#[test]
fn bad_arguments_are_clear_errors() {
    let dir = temp_dir("bad-args");
    let png = dir.join("x.png");
    let message = fails(&["render", "--scene", "plane-sphere", "--technique", "nope", "--out", s(&png)]);
    assert!(message.contains("nope") && message.contains("none"), "should list known techniques: {message}");
    let message = fails(&["render", "--scene", "plane-sphere", "--set", "taps=4", "--out", s(&png)]);
    assert!(message.contains("taps") && message.contains("known keys"), "{message}");
    fails(&["render", "--scene", "plane-sphere", "--set", "novalue", "--out", s(&png)]);
    let message = fails(&["render", "--scene", "plane-sphere", "--technique", "reference", "--set", "light_samples=many", "--out", s(&png)]);
    assert!(message.contains("light_samples") && message.contains("integer"), "{message}");
    let message = fails(&["render", "--scene", "plane-sphere", "--technique", "reference", "--set", "points=everywhere", "--out", s(&png)]);
    assert!(message.contains("gbuffer|traced"), "{message}");
    fails(&["render", "--scene", "plane-sphere", "--width", "abc", "--out", s(&png)]);
    fails(&["render", "--scene", "plane-sphere", "--exposure", "-1", "--out", s(&png)]);
    let message = fails(&["render", "--scene", "plane-sphere", "--width", "0", "--height", "8", "--out", s(&png)]);
    assert!(message.contains("between 1 and"), "{message}");
    let message = fails(&["render", "--scene", "plane-sphere", "--width", "1000000", "--height", "8", "--out", s(&png)]);
    assert!(message.contains("between 1 and"), "{message}");
    let message = fails(&["render", "--scene", "plane-sphere", "--aov", "stencil=s.exr", "--out", s(&png)]);
    assert!(message.contains("visibility"), "should list known AOV kinds: {message}");
    fails(&["render", "--scene", "plane-sphere", "--aov", "depth=d.png", "--out", s(&png)]);
    fails(&["render", "--scene", "plane-sphere", "--out", s(&dir.join("x.jpg"))]);
    fails(&["scene", "export", "plane-sphere", "--out", s(&dir.join("x.gltf"))]);
}

/// Ambient occlusion's bad input: one `error:` line each, before any GPU work; a method without
/// an ambient term to shadow renders with a warning; the AOV is written with channel `ao`.
#[test]
fn ambient_occlusion_flags_are_checked_and_its_aov_written() {
    let dir = temp_dir("ao");
    let png = dir.join("x.png");
    let render = |extra: &[&str]| {
        let mut args = vec!["render", "--scene", "plane-sphere", "--width", "24", "--out", s(&png)];
        args.extend_from_slice(extra);
        args.into_iter().map(str::to_string).collect::<Vec<_>>()
    };
    let fails_with = |extra: &[&str], needle: &str| {
        let args = render(extra);
        let message = fails(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(message.contains(needle) && message.lines().filter(|l| l.starts_with("error:")).count() == 1, "{extra:?}: {message}");
    };
    fails_with(&["--ao", "hemisphere"], "known methods: none, reference");
    fails_with(&["--ao", "reference", "--set", "ao.radius=0"], "radius");
    fails_with(&["--ao", "reference", "--set", "ao.radius=-2"], "radius");
    fails_with(&["--ao", "reference", "--set", "ao.radius=nan"], "ao.radius");
    fails_with(&["--ao", "reference", "--set", "ao.samples=0"], "ao.samples");
    fails_with(&["--ao", "reference", "--set", "ao.sample=4"], "known keys: ao.samples, ao.radius");
    fails_with(&["--set", "ao.samples=4"], "'none' takes no parameters");
    let args = render(&["--ao", "reference", "--set", "ao.samples=4"]);
    let out = ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(String::from_utf8_lossy(&out.stderr).contains("warn: ambient occlusion 'reference': the scene has no ambient light"), "{out:?}");
    let exr = dir.join("ao.exr");
    let aov = format!("ambient_occlusion={}", s(&exr));
    ok(&render(&["--ambient", "0.5", "--ao", "reference", "--set", "ao.samples=4", "--aov", &aov]).iter().map(String::as_str).collect::<Vec<_>>());
    let (_, _, channels) = penumbra::frame::images::read_exr(&exr).unwrap();
    let ao = channel(&channels, "ao");
    assert!(ao.iter().all(|a| (0.0..=1.0).contains(a)) && ao.iter().any(|&a| a < 0.9), "AO in [0, 1], occluded under the sphere");
    let text = String::from_utf8(ok(&["techniques", "--ao"]).stdout).unwrap();
    assert!(text.contains("--set ao.samples=<integer in [1, 65536]>") && !text.contains("shadow_map"), "{text}");
    assert!(text.contains("    translucent casters: not occluders: the G-buffer holds the opaque surfaces"), "{text}");
    // A screen-space method says, once, that foliage's panes occlude nothing for it.
    let foliage = ["render", "--scene", "foliage", "--width", "24", "--ambient", "1", "--ao", "gtao", "--out", s(&png)];
    let stderr = String::from_utf8_lossy(&ok(&foliage).stderr).to_string();
    assert_eq!(stderr.matches("occlude nothing in screen-space ambient occlusion").count(), 1, "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&ok(&["techniques", "--ao", "--json"]).stdout).unwrap();
    let names: Vec<&str> = json.as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
    let registry: Vec<&str> = penumbra::ambient_occlusion::AO_REGISTRY.iter().map(|m| m.name).collect();
    assert_eq!(names, registry);
    for (row, method) in json.as_array().unwrap().iter().zip(penumbra::ambient_occlusion::AO_REGISTRY) {
        assert_eq!(row["materials"]["translucent"], method.materials.translucent);
    }
}

#[test]
fn no_gpu_adapter_is_a_clear_error() {
    let dir = temp_dir("no-adapter");
    // No adapter of this backend exists on Linux, which is what a machine without any driver sees.
    let out = command(&["render", "--scene", "plane-sphere", "--width", "8", "--out", s(&dir.join("x.png"))])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && !stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("no GPU adapter found") && stderr.contains("mesa-vulkan-drivers"), "{stderr}");
}

#[test]
fn compare_writes_a_report_of_the_reference_and_every_technique() {
    let dir = temp_dir("compare");
    let out = dir.join("report");
    ok(&["compare", "--scene", "area-light", "--width", "64", "--set", "reference.light_samples=16", "--out", s(&out)]);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["reference"]["name"], "reference");
    let names: Vec<&str> = json["techniques"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    let expected: Vec<&str> = penumbra::REGISTRY.iter().map(|t| t.name).filter(|n| *n != "reference").collect();
    assert_eq!(names, expected);
    for t in json["techniques"].as_array().unwrap() {
        let image = t["images"]["image"].as_str().unwrap();
        assert!(out.join(image).is_file(), "{image} missing");
        let misclassified = t["metrics"]["visibility"]["all_lights"]["misclassified_fraction"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&misclassified));
    }
    // `none` ignores occluders, so under the area light's box and sphere it must be false-lit.
    let none = json["techniques"].as_array().unwrap().iter().find(|t| t["name"] == "none").unwrap();
    assert!(none["metrics"]["visibility"]["all_lights"]["false_lit"].as_u64().unwrap() > 50);
    assert_eq!(none["metrics"]["visibility"]["all_lights"]["false_shadowed"].as_u64().unwrap(), 0);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("area-light") && html.contains("none"));
    // An opaque scene's entries say nothing of cut-outs or translucent casters.
    assert!(json["techniques"].as_array().unwrap().iter().all(|t| t["materials"].is_null()) && json["reference"]["materials"].is_null());

    fails(&["compare", "--scene", "area-light", "--techniques", "nope", "--out", s(&out)]);
    fails(&["compare", "--scene", "area-light", "--set", "none.taps=4", "--out", s(&out)]);
    fails(&["compare", "--scene", "area-light", "--set", "shadow_map.size=4", "--out", s(&out)]);
}

/// On foliage (cut-outs and panes), every entry's parameter column says what its technique
/// makes of both, as its registry row does.
#[test]
fn compare_says_what_each_technique_makes_of_cut_outs_and_translucent_casters() {
    let dir = temp_dir("compare-materials");
    let out = dir.join("report");
    ok(&["compare", "--scene", "foliage", "--width", "48", "--techniques", "shadow_map,planar_projection", "--set", "reference.light_samples=4", "--out", s(&out)]);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let entries = json["techniques"].as_array().unwrap().iter().chain([&json["reference"]]);
    for entry in entries {
        let row = penumbra::registry::find(entry["name"].as_str().unwrap()).unwrap().materials;
        let expected = format!("cut-outs: {}; translucent: {}", row.cutouts, row.translucent);
        assert_eq!(entry["materials"], expected.as_str());
        let escaped = expected.replace('&', "&amp;").replace('\'', "&#39;");
        assert!(html.contains(&format!("<span class=\"materials\">{escaped}</span>")), "{escaped} not in the report");
    }
}

#[test]
fn compare_variants_are_entries_of_their_own() {
    let dir = temp_dir("compare-variants");
    let out = dir.join("report");
    ok(&[
        "compare", "--scene", "columns", "--width", "64", "--techniques", "", "--set", "shadow_map.size=512",
        "--variant", "shadow_map warp=uniform", "--variant", "shadow_map warp=cascades cascades=2", "--out", s(&out),
    ]);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let techniques = json["techniques"].as_array().unwrap();
    let labels: Vec<&str> = techniques.iter().map(|t| t["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["shadow_map warp=uniform", "shadow_map warp=cascades cascades=2"]);
    assert!(techniques.iter().all(|t| t["name"] == "shadow_map"));
    // The variant's own sets and the shared shadow_map.* ones both reach the technique.
    let params = |i: usize| -> Vec<String> {
        techniques[i]["params"].as_array().unwrap().iter().map(|p| format!("{}={}", p["key"].as_str().unwrap(), p["value"].as_str().unwrap())).collect()
    };
    assert!(params(1).contains(&"warp=cascades".to_string()) && params(1).contains(&"cascades=2".to_string()), "{:?}", params(1));
    assert!(params(0).contains(&"size=512".to_string()) && params(1).contains(&"size=512".to_string()));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("shadow_map warp=cascades cascades=2"));

    fails(&["compare", "--scene", "columns", "--variant", "shadow_map", "--out", s(&out)]);
    fails(&["compare", "--scene", "columns", "--variant", "shadow_map warp=nope", "--out", s(&out)]);
    fails(&["compare", "--scene", "columns", "--variant", "reference points=traced", "--out", s(&out)]);
    fails(&["compare", "--scene", "columns", "--techniques", "", "--out", s(&out)]);
}

#[test]
fn compare_sweeps_add_one_variant_entry_per_value() {
    let dir = temp_dir("compare-sweep");
    let out = dir.join("report");
    ok(&[
        "compare", "--scene", "plane-sphere", "--width", "32", "--height", "32", "--techniques", "none",
        "--set", "shadow_map.filter=pcf", "--sweep", "shadow_map size=256,512", "--sweep", "shadow_map filter=poisson taps=4,9",
        "--out", s(&out),
    ]);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let techniques = json["techniques"].as_array().unwrap();
    let labels: Vec<&str> = techniques.iter().map(|t| t["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["none", "shadow_map size=256", "shadow_map size=512", "shadow_map filter=poisson taps=4", "shadow_map filter=poisson taps=9"]);
    // Each value reaches its entry, with the shared --set unless the sweep's own words replace it.
    let param = |i: usize, key: &str| -> String {
        let p = techniques[i]["params"].as_array().unwrap().iter().find(|p| p["key"] == key).unwrap_or_else(|| panic!("{i} has no {key}"));
        p["value"].as_str().unwrap().to_string()
    };
    assert_eq!([param(1, "size"), param(2, "size"), param(1, "filter")], ["256", "512", "pcf"]);
    assert_eq!([param(3, "taps"), param(4, "taps"), param(4, "filter")], ["4", "9", "poisson"]);
    // The chart's points: every entry but the baseline, whose frame is listed apart.
    let points = json["error_vs_time"]["points"].as_array().unwrap();
    let point_labels: Vec<&str> = points.iter().map(|p| p["label"].as_str().unwrap()).collect();
    assert_eq!(point_labels, labels[1..]);
    assert!(points.iter().any(|p| p["pareto_rmse"] == true) && points.iter().any(|p| p["pareto_flip"] == true));
    assert_eq!(json["error_vs_time"]["baselines"][0]["label"], "none");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let chart = html.split("<svg id=\"error-vs-time\"").nth(1).expect("the error-vs-time chart").split("</svg>").next().unwrap();
    assert_eq!(chart.matches("<circle class=\"point").count(), 2 * points.len());
    assert!(chart.contains("none frame"));
}

#[test]
fn bad_sweeps_fail_before_any_gpu_work() {
    let dir = temp_dir("sweep-errors");
    // No adapter matches this name: had the GPU been opened first, that would be the error.
    let sweep_fails = |spec: &str, why: &str| {
        let args = ["compare", "--scene", "plane-sphere", "--techniques", "none", "--sweep", spec, "--out", s(&dir)];
        let out = command(&args).env("WGPU_ADAPTER_NAME", "no-such-adapter").output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(!out.status.success() && !stderr.contains("panicked") && !stderr.contains("WGPU_ADAPTER_NAME"), "{spec}: {stderr}");
        assert!(stderr.starts_with("error: ") && stderr.contains(&format!("--sweep {spec:?}")), "{spec}: names the spec: {stderr}");
        assert!(stderr.contains(why), "{spec}: expected {why:?} in {stderr}");
    };
    sweep_fails("shadow_map size=512", "no KEY=V1,V2,... list");
    sweep_fails("shadow_map size=256,512 taps=4,9", "2 comma lists (size, taps)");
    sweep_fails("shadow_mop size=256,512", "shadow_mop");
    sweep_fails("shadow_map sise=256,512", "sise");
    sweep_fails("shadow_map size=256,huge", "huge");
    sweep_fails("shadow_map size=4,512", "size=4");
    sweep_fails("shadow_map filter=pcf taps=4,10", "square");
    sweep_fails("shadow_map size=256,,512", "empty value");
    sweep_fails("shadow_map size=256,512,256", "size=256 is listed twice");
    sweep_fails("shadow_map size", "size");
    sweep_fails("reference light_samples=4,16", "--set reference.KEY=VALUE");
}

/// Runs a command that must succeed; returns its stderr (warnings).
fn succeeds_with_warnings(args: &[&str]) -> String {
    String::from_utf8_lossy(&ok(args).stderr).to_string()
}

#[test]
fn scenes_without_lights_get_a_default_sun_and_lights_can_be_added() {
    let dir = temp_dir("lights");
    let exr = dir.join("v.exr");
    // The bundled bunny (PLY: no lights) renders lit, with one warning line.
    let bunny = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/bunny/bunny.ply");
    let stderr = succeeds_with_warnings(&["render", "--scene", bunny, "--width", "32", "--out", s(&dir.join("b.png")), "--aov", &format!("radiance={}", s(&exr))]);
    assert_eq!(stderr.lines().filter(|l| l.starts_with("warn")).count(), 1, "{stderr}");
    assert!(stderr.contains("no lights") && stderr.contains("default sun"), "{stderr}");
    let (_, _, channels) = read_exr(&exr).unwrap();
    let lit = channel(&channels, "G").iter().filter(|g| **g > 0.05).count();
    assert!(lit > 100, "only {lit} lit pixels");
    // --light adds to the file's lights: plane-sphere's one plus two.
    let visibility = dir.join("s.exr");
    let stderr = succeeds_with_warnings(&[
        "render", "--scene", "plane-sphere", "--width", "16", "--out", s(&dir.join("p.png")),
        "--light", "sun:0,-1,-0.5:2", "--light", "spot:0,5,0:0,-1,0:80:10,30", "--aov", &format!("visibility={}", s(&visibility)),
    ]);
    assert!(!stderr.contains("default sun"), "{stderr}");
    let (_, _, channels) = read_exr(&visibility).unwrap();
    assert_eq!(channels.len(), 3, "one S_l channel per light");
    ok(&["compare", "--scene", bunny, "--light", "point:0,2,1:20", "--techniques", "none", "--width", "16", "--out", s(&dir.join("report")), "--set", "reference.light_samples=1"]);
    ok(&["bench", "--scene", bunny, "--light", "point:0,2,1:20", "--width", "16", "--height", "16", "--frames", "1", "--warmup", "0"]);
    let message = fails(&["render", "--scene", "plane-sphere", "--light", "point:0,1:5", "--out", s(&dir.join("x.png"))]);
    assert!(message.contains("--light point:0,1:5") && message.contains("X,Y,Z"), "{message}");
    let message = fails(&["render", "--scene", "plane-sphere", "--light", "sun:0,0,0:5", "--out", s(&dir.join("x.png"))]);
    assert!(message.contains("no length"), "{message}");
}

#[test]
fn messages_tell_the_truth() {
    let dir = temp_dir("messages");
    let png = dir.join("x.png");
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    };
    // A byte-order mark does not break an OBJ.
    let bom = write("bom.obj", b"\xef\xbb\xbfv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    ok(&["render", "--scene", s(&bom), "--width", "8", "--out", s(&png)]);
    // The NaN's own vertex and value.
    let nan = write("nan.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 1 nan 0\nf 1 2 3\nf 3 4 5\n");
    let message = fails(&["render", "--scene", s(&nan), "--out", s(&png)]);
    assert!(message.contains("vertex 5 (line 5)") && message.contains("(1, nan, 0)"), "{message}");
    // OS errors once; writing says "cannot write".
    let message = fails(&["render", "--scene", s(&dir.join("absent.obj")), "--out", s(&png)]);
    assert_eq!(message.matches("os error").count(), 1, "{message}");
    let message = fails(&["scene", "export", "plane-sphere", "--out", s(&dir.join("no/such/dir/x.glb"))]);
    assert!(message.contains("cannot write") && !message.contains("cannot read"), "{message}");
    assert_eq!(message.matches("os error").count(), 1, "{message}");
    // Outputs are checked before rendering; one file for two outputs is an error.
    let unwritable = dir.join("no/such/dir/x.png");
    let message = fails(&["render", "--scene", "plane-sphere", "--technique", "reference", "--out", s(&unwritable)]);
    assert!(message.contains("--out") && message.contains("cannot write") && !message.contains("reference ("), "{message}");
    let exr = dir.join("r.exr");
    let message = fails(&["render", "--scene", "plane-sphere", "--out", s(&exr), "--aov", &format!("radiance={}", s(&exr))]);
    assert!(message.contains("--out and --aov radiance both write"), "{message}");
    // Negative numbers reach the check that refuses them.
    let message = fails(&["render", "--scene", "plane-sphere", "--exposure", "-1", "--out", s(&png)]);
    assert!(message.contains("--exposure must be a finite number ≥ 0, got -1"), "{message}");
    let message = fails(&["render", "--scene", "plane-sphere", "--ambient", "-0.5", "--out", s(&png)]);
    assert!(message.contains("--ambient must be"), "{message}");
    // A map too big for any atlas is refused before a device is opened.
    let out = command(&["render", "--scene", "plane-sphere", "--technique", "shadow_map", "--set", "size=8192", "--out", s(&png)])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter")
        .output()
        .unwrap();
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && message.contains("size=8192 needs a 24576×16384 atlas") && message.contains("size ≤ 5461"), "{message}");
    // One error line for a broken PLY; a binary glTF that is not one is not called JSON.
    let ply = write("bad.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0\n");
    let message = fails(&["render", "--scene", s(&ply), "--out", s(&png)]);
    assert_eq!(message.trim_end().lines().count(), 1, "{message}");
    assert!(!message.contains(".."), "{message}");
    let glb = write("bad.glb", b"\x00\x01\x02 not a glb");
    let message = fails(&["render", "--scene", s(&glb), "--out", s(&png)]);
    assert!(message.contains("not a binary glTF") && !message.contains("JSON"), "{message}");
    // No Rust internals in messages.
    let aspect = write_gltf(&dir, "aspect", |j| {
        j["cameras"] = serde_json::json!([{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "aspectRatio": 0.0}}]);
        j["nodes"] = serde_json::json!([{"mesh": 0}, {"camera": 0}]);
        j["scenes"][0]["nodes"] = serde_json::json!([0, 1]);
    });
    let message = fails(&["render", "--scene", s(&aspect), "--out", s(&png)]);
    assert!(message.contains("aspect ratio 0") && !message.contains("Some("), "{message}");
    // A ground plane is not a closed mesh: the normal case, no warning for shadow_volume.
    let stderr = succeeds_with_warnings(&["render", "--scene", "plane-sphere", "--technique", "shadow_volume", "--width", "8", "--out", s(&png)]);
    assert!(!stderr.contains("2-manifold"), "{stderr}");
}

#[test]
fn files_outside_the_scene_folder_need_a_flag() {
    let dir = temp_dir("outside");
    let scene_dir = dir.join("scene");
    std::fs::create_dir_all(&scene_dir).unwrap();
    let gltf = write_gltf(&dir, "inner", |_| {});
    // The same document one folder down, its buffer one folder up.
    let mut json: serde_json::Value = serde_json::from_slice(&std::fs::read(&gltf).unwrap()).unwrap();
    json["buffers"][0]["uri"] = serde_json::json!("../inner.bin");
    let outside = scene_dir.join("outside.gltf");
    std::fs::write(&outside, json.to_string()).unwrap();
    let png = dir.join("x.png");
    let message = fails(&["render", "--scene", s(&outside), "--width", "8", "--out", s(&png)]);
    assert!(message.contains("climbs out") && message.contains("--allow-outside-paths"), "{message}");
    ok(&["render", "--scene", s(&outside), "--width", "8", "--out", s(&png), "--allow-outside-paths"]);
    fails(&["scene", "info", s(&outside)]);
    ok(&["scene", "info", s(&outside), "--allow-outside-paths"]);
}

#[test]
fn scene_info_prints_bounds_without_float_noise() {
    let text = String::from_utf8(ok(&["scene", "info", "plane-sphere"]).stdout).unwrap();
    let bounds = text.lines().find(|l| l.starts_with("bounds")).unwrap();
    assert_eq!(bounds, "bounds     min (-10, 0, -10) max (10, 2, 10)");
    let json: serde_json::Value = serde_json::from_slice(&ok(&["scene", "info", "columns", "--json"]).stdout).unwrap();
    for v in json["bounds"]["min"].as_array().unwrap().iter().chain(json["bounds"]["max"].as_array().unwrap()) {
        assert!(v.to_string().len() < 12, "{v}");
    }
}

#[test]
fn compare_takes_the_camera_and_ambient_flags() {
    let dir = temp_dir("compare-camera");
    let out = dir.join("report");
    ok(&["compare", "--scene", "plane-sphere", "--techniques", "none", "--camera", "0", "--ambient", "0.2", "--width", "16", "--out", s(&out)]);
    let message = fails(&["compare", "--scene", "plane-sphere", "--techniques", "none", "--camera", "3", "--out", s(&out)]);
    assert!(message.contains("--camera 3"), "{message}");
}

/// The summary rows of report.html: (technique name, the cells marked best).
fn best_cells(html: &str) -> Vec<(String, usize)> {
    html.split("<tr class=\"summary-row\" data-technique=\"")
        .skip(1)
        .map(|row| {
            let name = row.split('"').next().unwrap().to_string();
            let row = row.split("</tr>").next().unwrap();
            (name, row.matches("class=\"best\"").count())
        })
        .collect()
}

#[test]
fn the_report_ranks_techniques_not_baselines_and_lists_what_applies() {
    let dir = temp_dir("report-ranking");
    let out = dir.join("report");
    ok(&[
        "compare", "--scene", "plane-sphere", "--techniques", "none,shadow_map,shadow_volume", "--width", "48",
        "--set", "shadow_map.filter=pcf", "--set", "shadow_map.taps=9", "--out", s(&out),
    ]);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let cells = best_cells(&html);
    assert_eq!(cells.iter().find(|(n, _)| n == "none").unwrap().1, 0, "the baseline is never best: {cells:?}");
    assert!(cells.iter().filter(|(n, _)| n != "none").map(|(_, c)| c).sum::<usize>() > 0, "{cells:?}");
    let verdict = html.split("<p class=\"verdict\">").nth(1).unwrap().split("</p>").next().unwrap();
    assert!(!verdict.contains("<b>none</b>"), "{verdict}");
    // The point light: no warp or cascade parameters; the user's sets apart from the defaults.
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let shadow_map = json["techniques"].as_array().unwrap().iter().find(|t| t["name"] == "shadow_map").unwrap();
    let params: Vec<(&str, bool)> = shadow_map["params"].as_array().unwrap().iter().map(|p| (p["key"].as_str().unwrap(), p["set"].as_bool().unwrap())).collect();
    for key in ["warp", "cascades", "lambda", "constant_bias", "light_size", "radius"] {
        assert!(params.iter().all(|(k, _)| *k != key), "{key} does not apply: {params:?}");
    }
    assert!(params.contains(&("filter", true)) && params.contains(&("taps", true)) && params.contains(&("omni", false)), "{params:?}");
    assert!(html.contains("<span class=\"defaults\">defaults: "), "defaults are shown apart");
    assert_eq!(json["techniques"].as_array().unwrap().iter().filter(|t| t["baseline"] == true).count(), 1);
    // The error maps' grey band is in their legend.
    assert!(html.contains("no surface"));
}

#[test]
fn the_report_says_when_there_is_nothing_to_measure() {
    let dir = temp_dir("report-nothing");
    // A ground triangle facing up, lit only from below.
    let gltf = write_gltf(&dir, "dark", |_| {});
    let out = dir.join("report");
    let stderr = succeeds_with_warnings(&[
        "compare", "--scene", s(&gltf), "--light", "sun:0,1,0:3", "--techniques", "none,shadow_map", "--width", "16", "--out", s(&out),
    ]);
    assert!(stderr.contains("nothing to measure"), "{stderr}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("Nothing to measure") && !html.contains("class=\"best\""), "no winner is named");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert!(json["nothing_to_measure"].as_str().unwrap().contains("no light reaches"), "{}", json["nothing_to_measure"]);
}

/// The reference's `visible_area` AOV: one channel per light, in [0, 1], equal to S_l where
/// the light is fully visible or hidden, and different from it in the penumbra (S_l weighs the
/// light's samples by their irradiance).
#[test]
fn the_reference_writes_its_visible_area_beside_s_l() {
    let dir = temp_dir("visible-area");
    let (png, area, visibility) = (dir.join("r.png"), dir.join("area.exr"), dir.join("s.exr"));
    ok(&[
        "render", "--scene", "area-light", "--technique", "reference", "--set", "light_samples=64", "--width", "64", "--out", s(&png),
        "--aov", &format!("visible_area={}", s(&area)), "--aov", &format!("visibility={}", s(&visibility)),
    ]);
    let (_, _, area) = read_exr(&area).unwrap();
    let (_, _, visibility) = read_exr(&visibility).unwrap();
    let (a, v) = (channel(&area, "light0"), channel(&visibility, "light0"));
    assert!(a.iter().all(|x| (0.0..=1.0).contains(x)));
    let penumbra = (0..a.len()).filter(|&i| v[i] > 0.05 && v[i] < 0.95).count();
    let apart = (0..a.len()).filter(|&i| (a[i] - v[i]).abs() > 0.01).count();
    assert!(penumbra > 50 && apart > penumbra / 4, "{penumbra} penumbra pixels, {apart} where the area fraction differs from S_l");
    assert!((0..a.len()).all(|i| !(v[i] == 0.0 || v[i] == 1.0) || a[i] == v[i]), "umbra and full light agree");
}

#[test]
fn scene_export_with_shadows_splits_every_mesh_into_lit_and_shadowed_parts() {
    let dir = temp_dir("export-shadows");
    let glb = dir.join("plane-sphere-shadows.glb");
    ok(&["scene", "export", "plane-sphere", "--out", s(&glb), "--shadows"]);
    let split = penumbra_scene::load_named_or_path_with(s(&glb), &Default::default()).unwrap();
    let original = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
    let area = |scene: &penumbra_scene::Scene, name: &str| -> f32 {
        scene.meshes.iter().filter(|m| m.name == name).map(|m| penumbra_scene::shapes::surface_area(&m.ws_positions, &m.triangles)).sum()
    };
    for mesh in ["ground", "sphere", "box"] {
        let (lit, shadowed) = (area(&split, &format!("{mesh} lit")), area(&split, &format!("{mesh} shadowed")));
        let whole = area(&original, mesh);
        assert!(lit > 0.0 && shadowed > 0.0, "{mesh}: lit {lit}, shadowed {shadowed}");
        assert!(((lit + shadowed) / whole - 1.0).abs() < 1e-4, "{mesh}: the parts cover {} of {whole} m²", lit + shadowed);
    }
    assert!(split.materials.iter().any(|m| m.name.ends_with("(shadowed)")));
    let message = fails(&["scene", "export", "plane-sphere", "--out", s(&glb), "--shadows", "--shadow-light", "3"]);
    assert!(message.contains("light 3"), "{message}");
}

/// A PNG chunk: length, type, data and the CRC-32 of type and data (bit by bit).
fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let body = [kind.as_slice(), data].concat();
    let mut crc = u32::MAX;
    for &byte in &body {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    [&(data.len() as u32).to_be_bytes()[..], &body, &(!crc).to_be_bytes()].concat()
}

/// A PNG whose header declares `width` × `height` RGBA texels and whose data is an empty zlib
/// stream (8 bytes).
fn png_declaring(width: u32, height: u32) -> Vec<u8> {
    let ihdr = [&width.to_be_bytes()[..], &height.to_be_bytes(), &[8, 6, 0, 0, 0]].concat();
    let idat = png_chunk(b"IDAT", &[0x78, 0x9C, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    [&b"\x89PNG\r\n\x1a\n"[..], &png_chunk(b"IHDR", &ihdr), &idat, &png_chunk(b"IEND", &[])].concat()
}

/// The one-triangle glTF whose material's base color texture is `image`.
fn write_textured_gltf(dir: &Path, name: &str, image: serde_json::Value) -> PathBuf {
    write_gltf(dir, name, |j| {
        j["materials"] = serde_json::json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
        j["meshes"][0]["primitives"][0]["material"] = 0.into();
        j["textures"] = serde_json::json!([{"source": 0}]);
        j["images"] = serde_json::json!([image]);
    })
}

#[test]
fn hostile_images_are_one_error_line_and_exit_status_1() {
    let dir = temp_dir("hostile-images");
    std::fs::create_dir_all(dir.join("scene")).unwrap();
    std::fs::write(dir.join("huge.png"), png_declaring(100_000, 100_000)).unwrap();
    std::fs::write(dir.join("scene/m.mtl"), "newmtl x\nmap_Kd ../huge.png\n").unwrap();
    std::fs::write(dir.join("scene/t.obj"), "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl x\nf 1/1 2/2 3/3\n").unwrap();
    let cases = [
        (write_textured_gltf(&dir, "huge", serde_json::json!({"uri": "huge.png"})), "cap of 16384 on a side"),
        (write_textured_gltf(&dir, "neither", serde_json::json!({"name": "lost"})), "image 0 has neither a uri nor a bufferView"),
        (dir.join("scene/t.obj"), "its map_Kd '../huge.png' climbs out"),
    ];
    for (path, expected) in cases {
        let out = penumbra(&["scene", "info", s(&path)]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
        assert!(errors.len() == 1 && errors[0].contains(expected) && !stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn scene_info_lists_images_and_each_materials_alpha_and_texture() {
    let json: serde_json::Value = serde_json::from_slice(&ok(&["scene", "info", "foliage", "--json"]).stdout).unwrap();
    let images: Vec<(&str, u64)> = json["images"].as_array().unwrap().iter().map(|i| (i["name"].as_str().unwrap(), i["width"].as_u64().unwrap())).collect();
    assert!(images.contains(&("leaf", 64)) && images.contains(&("fence", 64)) && images.contains(&("grass", 64)), "{images:?}");
    let details = json["material_details"].as_array().unwrap();
    assert_eq!(details.len() as u64, json["materials"].as_u64().unwrap());
    let material = |name: &str| details.iter().find(|m| m["name"] == name).unwrap_or_else(|| panic!("{name}: {details:?}"));
    assert_eq!((material("leaves")["alpha_mode"].as_str(), material("leaves")["texture"]["image_name"].as_str()), (Some("MASK"), Some("leaf")));
    assert_eq!((material("blue pane")["alpha_mode"].as_str(), material("blue pane")["alpha"].as_f64()), (Some("BLEND"), Some(0.5)));
    assert!(material("bark")["texture"].is_null());
    let text = String::from_utf8(ok(&["scene", "info", "foliage"]).stdout).unwrap();
    assert!(text.lines().any(|l| l == "images     3"), "{text}");
    assert!(text.lines().any(|l| l.trim_start().starts_with("MASK   leaves  alpha 1 cutoff 0.5 texture 'leaf'")), "{text}");
    // A texture of a format penumbra does not decode: a warning, and the factor.
    let dir = temp_dir("webp");
    std::fs::write(dir.join("a.webp"), b"RIFF\x10\0\0\0WEBPVP8 ").unwrap();
    let webp = write_textured_gltf(&dir, "webp", serde_json::json!({"uri": "a.webp"}));
    let stderr = succeeds_with_warnings(&["scene", "info", s(&webp)]);
    assert!(stderr.contains("image 0 ('a.webp')") && stderr.contains("baseColorFactor (1, 1, 1, 1)"), "{stderr}");
}

/// `compare --ao`: each method against the reference's AO at its radius, in report.json's
/// `ambient_occlusion` and the page's own section and chart; bad lists fail before rendering.
#[test]
fn compare_measures_ambient_occlusion_methods_against_the_reference() {
    let dir = temp_dir("compare-ao");
    let out = dir.join("report");
    ok(&[
        "compare", "--scene", "columns", "--width", "48", "--techniques", "none", "--ambient", "1", "--ao", "gtao,gtao resolution=half,ssao,ray_traced samples=4",
        "--set", "ao.radius=0.5", "--set", "ao.ssao.radius=0.25", "--set", "ao.reference.samples=16", "--out", s(&out),
    ]);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let ao = &json["ambient_occlusion"];
    let methods = ao["methods"].as_array().unwrap();
    let labels: Vec<&str> = methods.iter().map(|m| m["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["gtao", "gtao resolution=half", "ssao", "ray_traced samples=4"]);
    // Two radii, two truths: ssao's 0.25 and everyone else's 0.5.
    let references = ao["references"].as_array().unwrap();
    assert_eq!(references.iter().map(|r| r["radius"].as_f64().unwrap()).collect::<Vec<_>>(), [0.5, 0.25]);
    assert_eq!(methods.iter().map(|m| m["reference"].as_u64().unwrap()).collect::<Vec<_>>(), [0, 0, 1, 0]);
    for m in methods {
        let metrics = &m["metrics"];
        assert!(metrics["pixels"].as_u64().unwrap() > 500 && (0.0..0.2).contains(&metrics["rmse"].as_f64().unwrap()), "{m}");
        assert!(m["ao_ms"].as_f64().unwrap() > 0.0 && m["timings"]["total_ms"].as_f64().unwrap() >= m["ao_ms"].as_f64().unwrap());
        for file in [m["images"]["ao"].as_str().unwrap(), m["images"]["difference"].as_str().unwrap()] {
            assert!(out.join(file).is_file(), "{file}");
        }
    }
    assert_eq!(json["ao_error_vs_time"]["points"].as_array().unwrap().len(), 4);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("id=\"ambient-occlusion\"") && html.contains("id=\"ao-error-vs-time\"") && html.matches("class=\"ao-row\"").count() == 4);
    // Without --ao the report has no such section.
    let plain = dir.join("plain");
    ok(&["compare", "--scene", "columns", "--width", "24", "--techniques", "none", "--out", s(&plain)]);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(plain.join("report.json")).unwrap()).unwrap();
    assert!(json["ambient_occlusion"].is_null() && json["ao_error_vs_time"].is_null());
    let compare_fails = |extra: &[&str], needle: &str| {
        let mut args = vec!["compare", "--scene", "columns", "--width", "24", "--techniques", "none", "--out", s(&plain)];
        args.extend_from_slice(extra);
        let message = fails(&args);
        assert!(message.contains(needle), "{extra:?}: {message}");
    };
    compare_fails(&["--ao", "reference"], "always rendered as the truth");
    compare_fails(&["--ao", "gtao,gtao"], "listed twice");
    compare_fails(&["--ao", "gtao", "--set", "ao.hbao.steps=4"], "not among the --ao methods");
    compare_fails(&["--ao", "gtao wobble=3"], "ao.wobble");
    compare_fails(&["--ao", "gtao", "--set", "ao.gtao.radius=0"], "radius");
}
