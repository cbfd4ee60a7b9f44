//! Times `reference points=traced` (`render_traced`, the function the technique calls) apart
//! from the scene load and the BVH build, and writes the radiance as a PFM image, for
//! `bench/peers/reference.sh`. The image is the one `penumbra render --technique reference
//! --set points=traced` writes for the same settings (same streams, same seed).
//!
//! cargo run --release -p penumbra-trace --example render_traced -- --scene NAME|PATH
//!     [--size N] [--spp N] [--light-samples N] [--seed S] [--repeat R] [--terminator offset|raw] [--out FILE.pfm]
//!
//! Prints one JSON line: the settings, the build time and every repeat's render time (ms).

use penumbra_scene::terminator::Terminator;
use penumbra_trace::{PixelCamera, ReferenceScene, ReferenceSettings, TracedSettings, render_traced};
use std::io::Write;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let number = |flag: &str, default: u32| -> Result<u32, Box<dyn std::error::Error>> {
        Ok(value(flag).map(|s| s.parse()).transpose()?.unwrap_or(default))
    };
    let scene = penumbra_scene::load_named_or_path(&value("--scene").unwrap_or_else(|| "area-light".into()))?;
    let size = number("--size", 256)?;
    let spp = number("--spp", 1)?;
    let light_samples = number("--light-samples", ReferenceSettings::default().light_samples)?;
    let seed = number("--seed", 0)? as u64;
    let repeat = number("--repeat", 1)?.max(1);
    let terminator = match value("--terminator").as_deref() {
        None | Some("offset") => Terminator::Offset,
        Some("raw") => Terminator::Raw,
        Some(other) => return Err(format!("--terminator {other}: offset or raw").into()),
    };
    let start = Instant::now();
    let reference = ReferenceScene::new(&scene)?;
    let build_ms = start.elapsed().as_secs_f64() * 1e3;
    let camera = scene.cameras.first().cloned().unwrap_or_else(|| penumbra_scene::builtin::auto_camera(&scene));
    let camera = PixelCamera::from_camera(&camera, size, size);
    let settings = TracedSettings { spp, reference: ReferenceSettings { light_samples, seed }, terminator, ambient_occlusion: None };
    let mut times = Vec::new();
    let mut image = None;
    for _ in 0..repeat {
        let start = Instant::now();
        image = Some(render_traced(&reference, &camera, &settings, &|_| {}, &AtomicBool::new(false))?);
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    if let (Some(path), Some(image)) = (value("--out"), image) {
        write_pfm(&path, &image)?;
    }
    let times: Vec<String> = times.iter().map(|t| format!("{t:.3}")).collect();
    println!(
        "{{\"spp\": {spp}, \"light_samples\": {light_samples}, \"seed\": {seed}, \"threads\": {}, \"build_ms\": {build_ms:.3}, \"render_ms\": [{}]}}",
        rayon::current_num_threads(),
        times.join(", ")
    );
    Ok(())
}

/// Portable float map, RGB, little-endian (scale −1), rows from the bottom as the format wants.
fn write_pfm(path: &str, image: &penumbra_trace::TracedImage) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(file, "PF\n{} {}\n-1.0\n", image.width, image.height)?;
    for row in image.radiance.chunks(image.width as usize).rev() {
        for l in row {
            for c in l.to_array() {
                file.write_all(&c.to_le_bytes())?;
            }
        }
    }
    file.flush()
}
