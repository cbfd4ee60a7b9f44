//! `penumbra render`.

use anyhow::{Context, bail};
use clap::Args;
use penumbra::frame::image_size;
use penumbra::{FrameImages, FrameSettings, Renderer};
use std::path::{Path, PathBuf};

/// The AOV kinds `--aov KIND=FILE` accepts; every one is a float EXR.
pub const AOV_KINDS: &[(&str, &str)] = &[
    ("visibility", "S_l per light, channels light0, light1, ... (1 where there is no surface)"),
    ("radiance", "linear RGB radiance"),
    ("depth", "camera distance, channel Z (+inf for background)"),
    ("normal", "world-space unit normal in R, G, B"),
    ("ambient_occlusion", "AO, the fraction of the ambient sky each point sees, channel ao (1 where no --ao method is chosen, and at the background)"),
];

#[derive(Args)]
pub struct RenderArgs {
    /// A built-in scene name (see `penumbra scene list`) or a .gltf/.glb/.obj/.ply file.
    #[arg(long)]
    pub scene: String,
    #[command(flatten)]
    pub scene_options: crate::scene_args::SceneOptions,
    /// Technique name (see `penumbra techniques`); `none` renders without shadows.
    #[arg(long, default_value = "none")]
    pub technique: String,
    /// A technique parameter, KEY=VALUE, or the --ao method's, ao.KEY=VALUE; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    #[command(flatten)]
    pub ao: crate::scene_args::AoOptions,
    #[command(flatten)]
    pub image: crate::image_args::ImageArgs,
    #[command(flatten)]
    pub view: crate::scene_args::ViewOptions,
    /// Output image: .png (tone-mapped sRGB) or .exr (linear float RGB radiance).
    #[arg(long)]
    pub out: PathBuf,
    /// An extra output, KIND=FILE.exr; KIND is visibility, radiance, depth, normal or
    /// ambient_occlusion, or one of the technique's debug AOVs (see `penumbra techniques`).
    /// Repeatable.
    #[arg(long = "aov", value_name = "KIND=FILE")]
    pub aovs: Vec<String>,
}

/// Validated output requests, checked before any GPU work.
struct Outputs {
    image: PathBuf,
    aovs: Vec<(String, PathBuf)>,
}

fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

fn parse_outputs(args: &RenderArgs) -> anyhow::Result<Outputs> {
    match extension(&args.out).as_deref() {
        Some("png") | Some("exr") => {}
        _ => bail!("--out {}: the image must be a .png or .exr file", args.out.display()),
    }
    let mut aovs = Vec::new();
    for aov in &args.aovs {
        let (kind, file) = aov.split_once('=').with_context(|| format!("--aov '{aov}' is not KIND=FILE"))?;
        let file = PathBuf::from(file);
        if extension(&file).as_deref() != Some("exr") {
            bail!("--aov {kind}={}: AOVs are float images and must be .exr files", file.display());
        }
        aovs.push((kind.to_string(), file));
    }
    // Every output must be writable, and its own file, before anything renders.
    let mut files = vec![("--out".to_string(), args.out.clone())];
    files.extend(aovs.iter().map(|(kind, file)| (format!("--aov {kind}"), file.clone())));
    crate::outputs::check_distinct(&files)?;
    for (flag, file) in &files {
        crate::outputs::check_writable(flag, file)?;
    }
    Ok(Outputs { image: args.out.clone(), aovs })
}

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    args.image.check()?;
    let outputs = parse_outputs(&args)?;
    let all_sets = crate::parse_sets(&args.sets)?;
    let ao = args.ao.request(&all_sets)?;
    let (sets, _) = penumbra::ambient_occlusion::split_sets(&all_sets);
    let scene = crate::scene_args::load_scene(&args.scene, &args.scene_options, &args.view)?;
    let (width, height) = image_size(&scene.cameras[args.view.camera], args.image.width, args.image.height);
    // Parameters (and the AOVs they allow) are checked before touching the GPU, so a typo fails
    // fast and without a device; they are parsed here once.
    let desc = penumbra::registry::find(&args.technique)?;
    let params = desc.parse(&sets)?;
    desc.check(&params, &scene)?;
    let debug_kinds = technique_aovs(&outputs, desc)?;

    let gpu = penumbra_gpu::GpuContext::new()?;
    let settings = FrameSettings { width, height, camera: args.view.camera, spp: args.image.spp, seed: args.image.seed, terminator: args.view.terminator.into() };
    let renderer = Renderer::new(&gpu, &scene, &settings)?;
    let mut ao = ao.build(&renderer)?;
    let mut technique = desc.build(params, &renderer)?;
    let frame = renderer.render_with(&mut technique, &mut ao)?;
    let total: f64 = frame.timings.iter().map(|t| t.milliseconds).sum();
    let images = renderer.read_images(frame)?;
    let debug_images = if debug_kinds.is_empty() { Vec::new() } else { renderer.debug_aovs(&mut technique, &debug_kinds)? };
    write_outputs(&images, &outputs, args.image.exposure)?;
    for image in debug_images {
        for (_, path) in outputs.aovs.iter().filter(|(kind, _)| kind == image.name) {
            let (w, h) = image.size.unwrap_or((width, height));
            penumbra::frame::images::write_exr(path, w, h, image.channels.clone())?;
        }
    }
    log::info!("{} {}x{} with {} (ao {}): {total:.2} ms on {}", scene.name, width, height, args.technique, args.ao.method, gpu.describe());
    Ok(())
}

/// The requested AOV kinds that are not the frame's: each must be one of the technique's own
/// debug AOVs (its row's `debug_aovs`).
fn technique_aovs<'k>(outputs: &'k Outputs, desc: &penumbra::TechniqueDesc) -> anyhow::Result<Vec<&'k str>> {
    let mut kinds = Vec::new();
    for (kind, _) in &outputs.aovs {
        if AOV_KINDS.iter().any(|(k, _)| k == kind) || kinds.contains(&kind.as_str()) {
            continue;
        }
        if desc.debug_aov(kind).is_none() {
            let known: Vec<_> = AOV_KINDS.iter().map(|(k, _)| *k).chain(desc.debug_aovs.iter().map(|a| a.name)).collect();
            bail!("unknown AOV kind '{kind}'; known kinds for {}: {}", desc.name, known.join(", "));
        }
        kinds.push(kind.as_str());
    }
    Ok(kinds)
}

fn write_outputs(images: &FrameImages, outputs: &Outputs, exposure: f32) -> anyhow::Result<()> {
    if extension(&outputs.image).as_deref() == Some("png") {
        images.write_png(&outputs.image, exposure)?;
    } else {
        images.write_radiance_exr(&outputs.image)?;
    }
    for (kind, path) in &outputs.aovs {
        match kind.as_str() {
            "visibility" => images.write_visibility_exr(path)?,
            "radiance" => images.write_radiance_exr(path)?,
            "depth" => images.write_depth_exr(path)?,
            "normal" => images.write_normal_exr(path)?,
            "ambient_occlusion" => images.write_ambient_occlusion_exr(path)?,
            // A technique's debug AOV, written by `run`.
            _ => {}
        }
    }
    Ok(())
}
