//! `shadow_volume`'s properties beyond its agreement with the reference tracer: z-pass fails
//! where the eye or the near plane is inside a volume (which is why auto exists), CPU and GPU
//! silhouette extraction give the same stencil counts, and the debug AOVs. Its agreement with
//! the reference on every scene and counting mode (the camera in a volume, the near plane
//! cutting one, casters behind the camera, open casters, many lights, orthographic cameras,
//! area lights) is rows of tests/reference_bounds.txt.

mod common;

use common::scenes::{self, point, sun, with_lights};
use common::{Frame, render_on};
use glam::Vec3;
use penumbra::{FrameImages, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::builtin;

/// The frame of the bounds rows these tests complement.
const FRAME: Frame = Frame::square(128, 3);

/// Foreground pixels where |S − S_ref| > 0.5, as a fraction, worst light.
fn misclassified(technique: &FrameImages, reference: &FrameImages) -> f64 {
    let foreground = common::foreground(reference);
    let pixels = foreground.iter().filter(|f| **f).count();
    assert!(pixels > 1000, "only {pixels} foreground pixels");
    reference.visibility.iter().zip(&technique.visibility).map(|(r, t)| common::misclassified(t, r, &foreground)).fold(0.0, f64::max)
}

#[test]
fn with_the_camera_inside_a_volume_zpass_fails() {
    let gpu = GpuContext::new().unwrap();
    let scene = scenes::by_name("camera-in-shadow").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let reference = render_on(&renderer, "reference", &[]);
    // z-pass counts volume faces between the eye and the surface; the face the eye entered
    // through lies behind it, so every count is off by one: shadow and light swap.
    let m = misclassified(&render_on(&renderer, "shadow_volume", &[("mode", "zpass")]), &reference);
    eprintln!("camera in a volume: z-pass misclassifies {:.1} %", 100.0 * m);
    assert!(m > 0.5, "z-pass should fail with the eye inside a volume, misclassifies only {:.1} %", 100.0 * m);
}

#[test]
fn where_the_near_plane_cuts_a_volume_zpass_fails() {
    // So the rows of near-plane-cut are a real test of auto: z-pass, which it must not pick
    // there, fails.
    let gpu = GpuContext::new().unwrap();
    let scene = scenes::by_name("near-plane-cut").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let reference = render_on(&renderer, "reference", &[]);
    let zpass = misclassified(&render_on(&renderer, "shadow_volume", &[("mode", "zpass")]), &reference);
    eprintln!("near plane cutting a volume: z-pass misclassifies {:.2} %", 100.0 * zpass);
    assert!(zpass > 0.1, "the near plane should cut a volume here, so z-pass should fail");
}

/// The signed stencil count of every light (debug AOV `stencil`) and S_l.
fn stencil(renderer: &Renderer<'_>, params: &[(&str, &str)]) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let mut t = penumbra::build_technique("shadow_volume", &common::sets(params), renderer).unwrap();
    let frame = renderer.render(&mut t).unwrap();
    let images = renderer.debug_aovs(&mut t, &["stencil"]).unwrap();
    let counts = images[0].channels.iter().filter(|(name, _)| name.starts_with("light")).map(|(_, c)| c.clone()).collect();
    (counts, renderer.read_images(frame).unwrap().visibility)
}

#[test]
fn cpu_and_gpu_extraction_give_identical_stencil_images() {
    let gpu = GpuContext::new().unwrap();
    let scenes = [
        builtin::by_name("plane-sphere").unwrap(),
        builtin::by_name("mesh-on-plane").unwrap(),
        with_lights(builtin::by_name("spot-room").unwrap(), "spot-room-two", vec![point(Vec3::new(2.0, 3.5, -2.0)), sun(50.0, 20.0)]),
        scenes::by_name("camera-in-shadow").unwrap(),
        scenes::by_name("two-boxes").unwrap(),
    ];
    for scene in &scenes {
        let renderer = common::renderer(&gpu, scene, FRAME);
        for mode in ["zpass", "zfail", "auto"] {
            let (cpu, cpu_s) = stencil(&renderer, &[("mode", mode), ("extract", "cpu")]);
            let (gpu_counts, gpu_s) = stencil(&renderer, &[("mode", mode), ("extract", "gpu")]);
            assert_eq!(cpu.len(), scene.lights.len());
            let touched = cpu.iter().flatten().filter(|c| **c != 0.0).count();
            assert!(touched > 100, "{} mode={mode}: only {touched} pixels hold a count", scene.name);
            assert!(cpu == gpu_counts, "{} mode={mode}: CPU and GPU stencil counts differ", scene.name);
            assert_eq!(cpu_s, gpu_s, "{} mode={mode}", scene.name);
        }
        // A stream of a quarter of the worst case (15 vertices of 16 bytes a triangle, about):
        // the GPU extracts and counts in chunks, as it does where the worst case exceeds a
        // storage buffer, and must count the same.
        let triangles: usize = scene.meshes.iter().map(|m| m.triangles.len()).sum();
        let kib = (triangles * 15 * 16 / 4 / 1024).max(1).to_string();
        let (cpu, cpu_s) = stencil(&renderer, &[("mode", "auto"), ("extract", "cpu")]);
        let (chunked, chunked_s) = stencil(&renderer, &[("mode", "auto"), ("extract", "gpu"), ("stream_kib", &kib)]);
        assert!(cpu == chunked, "{}: the chunked GPU extraction's stencil counts differ from the CPU's", scene.name);
        assert_eq!(cpu_s, chunked_s, "{}: chunked", scene.name);
    }
}

#[test]
fn the_chunked_extraction_draws_every_chunk_in_the_volumes_view() {
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("plane-sphere").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let fill = |params: &[(&str, &str)]| {
        let mut t = penumbra::build_technique("shadow_volume", &common::sets(params), &renderer).unwrap();
        renderer.render(&mut t).unwrap();
        let images = renderer.debug_aovs(&mut t, &["volumes"]).unwrap();
        images[0].channels.iter().find(|(n, _)| n == "A").unwrap().1.clone()
    };
    // 4 KiB: 256 vertices a chunk, dozens of chunks.
    assert_eq!(fill(&[("stream_kib", "4")]), fill(&[]), "the volumes' fill counts every chunk's triangles once");
}

#[test]
fn debug_aovs_show_the_count_and_the_volumes_fill() {
    let gpu = GpuContext::new().unwrap();
    let scene = builtin::by_name("plane-sphere").unwrap();
    let renderer = common::renderer(&gpu, &scene, FRAME);
    let mut t = penumbra::build_technique("shadow_volume", &[], &renderer).unwrap();
    assert_eq!(t.desc.debug_aovs.iter().map(|a| a.name).collect::<Vec<_>>(), ["stencil", "volumes"]);
    let frame = renderer.render(&mut t).unwrap();
    let s = renderer.read_images(frame).unwrap().visibility.remove(0);
    let images = renderer.debug_aovs(&mut t, &["stencil", "volumes"]).unwrap();
    let channel = |image: usize, name: &str| images[image].channels.iter().find(|(n, _)| n == name).unwrap().1.clone();
    // The count is 0 exactly where the frame is lit (or on background) and positive in shadow.
    let count = channel(0, "light0");
    for (c, s) in count.iter().zip(&s) {
        assert!(*c >= 0.0, "a negative count without z-pass failing");
        assert!(*s == 0.0 || *c == 0.0);
    }
    let fill = channel(1, "A");
    let touched = fill.iter().filter(|f| **f > 0.0).count();
    assert!(touched > count.iter().filter(|c| **c > 0.0).count(), "the volumes cover more than the shadow");
    assert!(channel(1, "G").iter().any(|g| *g > 0.5), "some wireframe is drawn");
}
