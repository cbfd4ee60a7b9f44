//! Faults (issue 26): a lost GPU device, and requests above what the device allows, end in an
//! error that names what failed (the pass, the technique being built), never in a panic or a
//! hang. wgpu cannot inject an out-of-memory error; it takes the same path as a validation
//! error (`GpuContext::scoped_as`), with its own message.

mod common;

use penumbra::{FrameSettings, REGISTRY, Renderer};
use penumbra_gpu::GpuContext;
use penumbra_scene::builtin::by_name;

fn scene(name: &str) -> penumbra_scene::Scene {
    penumbra_scene::validate::validate(by_name(name).unwrap()).unwrap()
}

fn settings(size: u32) -> FrameSettings {
    common::Frame::square(size, 0).settings()
}

#[test]
fn a_destroyed_device_fails_the_next_frame_and_build_naming_them() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let scene = scene("plane-sphere");
    let renderer = Renderer::new(&gpu, &scene, &settings(16)).unwrap();
    let desc = penumbra::registry::find("shadow_map").unwrap();
    let mut technique = desc.build(desc.parse(&[]).unwrap(), &renderer).unwrap();
    renderer.render(&mut technique).expect("a frame before the loss");

    // Lost between frames, so the next frame is what fails (a loss found after a pass was
    // submitted names the pass: `PassProfiler::gpu_pass`).
    gpu.device.destroy();
    let frame = renderer.render(&mut technique).err().expect("a frame on a destroyed device fails").to_string();
    assert!(frame.contains("the GPU device was lost in a frame of shadow_map (destroyed)"), "{frame}");
    let build = desc.build(desc.parse(&[]).unwrap(), &renderer).err().expect("building on a destroyed device fails").to_string();
    assert!(build.contains("the GPU device was lost in building shadow_map"), "{build}");
}

/// Every technique at its defaults on a device with small limits (1024² textures, 4 MiB
/// buffers, as a small GPU has): it renders, or its error names the technique.
#[test]
fn every_technique_on_a_small_device_renders_or_names_itself() {
    let gpu = GpuContext::with_limits(|limits| {
        limits.max_texture_dimension_2d = 1024;
        limits.max_buffer_size = 4 << 20;
        limits.max_storage_buffer_binding_size = 4 << 20;
    })
    .expect("a GPU adapter (lavapipe in CI)");
    assert_eq!(gpu.device.limits().max_texture_dimension_2d, 1024);
    let scene = scene("cornell");
    let renderer = Renderer::new(&gpu, &scene, &settings(16)).unwrap();
    let mut refused = Vec::new();
    for desc in REGISTRY {
        let built = desc.build(desc.parse(&[]).unwrap(), &renderer);
        let outcome = built.and_then(|mut technique| renderer.render(&mut technique).map(|_| ()));
        if let Err(e) = outcome {
            let e = e.to_string();
            assert!(e.contains(desc.name), "{}'s error does not name it: {e}", desc.name);
            refused.push(format!("{}: {e}", desc.name));
        }
    }
    // The defaults ask for more than such a device has somewhere (shadow_map's 2048² atlas).
    assert!(!refused.is_empty(), "nothing exceeded the small device's limits");
    eprintln!("{}", refused.join("\n"));
}
