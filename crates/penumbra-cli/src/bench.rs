//! `penumbra bench`: per-pass times over many frames, after warm-up.

use clap::Args;
use penumbra::frame::image_size;
use penumbra::{FrameSettings, Renderer};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: Option<BenchCommand>,
    #[command(flatten)]
    pub frame: FrameBenchArgs,
}

#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// The reference tracer: BVH build time and shadow rays per second (one thread and all).
    Rays(RaysArgs),
}

#[derive(Args)]
pub struct RaysArgs {
    /// A built-in scene name or a scene file.
    #[arg(long)]
    pub scene: String,
    /// Let the scene file name files outside its own folder (see `render --help`).
    #[arg(long)]
    pub allow_outside_paths: bool,
    /// Camera image size: one shadow ray per visible pixel.
    #[arg(long, default_value_t = 1024)]
    pub width: u32,
    /// Camera image height in pixels.
    #[arg(long, default_value_t = 1024)]
    pub height: u32,
    /// Index of the light the rays go to.
    #[arg(long, default_value_t = 0)]
    pub light: usize,
    /// Each timing repeats the ray set for at least this long (the best pass counts).
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
    /// Also write the results as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Time the CPU tracer only (no GPU device is opened).
    #[arg(long)]
    pub no_gpu: bool,
}

/// Frame timing: each labelled pass of one technique.
#[derive(Args)]
pub struct FrameBenchArgs {
    /// A built-in scene name or a scene file.
    #[arg(long, required = true)]
    pub scene: Option<String>,
    #[command(flatten)]
    pub scene_options: crate::scene_args::SceneOptions,
    #[command(flatten)]
    pub view: crate::scene_args::ViewOptions,
    /// Technique name (see `penumbra techniques`); `none` renders without shadows.
    #[arg(long, default_value = "none")]
    pub technique: String,
    /// A technique parameter, KEY=VALUE, or the --ao method's, ao.KEY=VALUE; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    #[command(flatten)]
    pub ao: crate::scene_args::AoOptions,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 1920)]
    pub width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 1080)]
    pub height: u32,
    /// Timed frames (after the warm-up frames).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Untimed frames first, so pipeline compilation and caches do not count.
    #[arg(long, default_value_t = 3)]
    pub warmup: u32,
    /// Also write the results as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Median and spread of one pass's time over the timed frames, in milliseconds.
#[derive(serde::Serialize)]
struct PassStats {
    label: String,
    median_ms: f64,
    min_ms: f64,
    p10_ms: f64,
    p90_ms: f64,
    max_ms: f64,
}

fn stats(label: &str, mut samples: Vec<f64>) -> PassStats {
    samples.sort_by(f64::total_cmp);
    let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
    PassStats { label: label.to_string(), median_ms: at(0.5), min_ms: at(0.0), p10_ms: at(0.1), p90_ms: at(0.9), max_ms: at(1.0) }
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.what {
        Some(BenchCommand::Rays(rays)) => run_rays(rays),
        None => run_frames(args.frame),
    }
}

fn run_rays(args: RaysArgs) -> anyhow::Result<()> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        anyhow::bail!("--seconds must be a positive number of seconds");
    }
    if let Some(path) = &args.json {
        crate::outputs::check_writable("--json", path)?;
    }
    let options = crate::scene_args::SceneOptions { allow_outside_paths: args.allow_outside_paths, ..Default::default() };
    let scene = crate::scene_args::load_scene(&args.scene, &options, &Default::default())?;
    let options = penumbra_trace::bench::RayBenchOptions {
        width: args.width,
        height: args.height,
        light: args.light,
        seed: 0,
        min_seconds: args.seconds,
    };
    let set = penumbra_trace::bench::shadow_ray_set(&scene, &options)?;
    let r = set.bench(args.seconds);
    println!(
        "{}: {} triangles, BVH build {:.1} ms (best of 3, {} threads), {:.1} bytes/triangle",
        args.scene, r.triangles, r.build_ms, r.threads, r.bvh_bytes_per_triangle
    );
    println!("{} shadow rays toward light {} ({} occluded)", r.rays, args.light, r.occluded);
    println!("  CPU 1 thread   {:>8.2} Mrays/s", r.single_thread_rays_per_s * 1e-6);
    println!("  CPU {} threads  {:>8.2} Mrays/s", r.threads, r.multi_thread_rays_per_s * 1e-6);
    let gpu = if args.no_gpu { None } else { Some(gpu_rays(&set, args.seconds)?) };
    if let Some(g) = &gpu {
        println!(
            "  GPU            {:>8.2} Mrays/s  ({}; BVH {:.1} bytes/triangle, stack {}; {} answers differ from the CPU's)",
            g.rays_per_s * 1e-6,
            g.device,
            g.bytes_per_triangle,
            g.stack_entries,
            g.mismatches
        );
        println!("  GPU / CPU {} threads: {:.2}", r.threads, g.rays_per_s / r.multi_thread_rays_per_s);
    }
    if let Some(path) = args.json {
        let mut report = serde_json::json!({
            "scene": args.scene,
            "triangles": r.triangles,
            "build_ms": r.build_ms,
            "bvh_bytes_per_triangle": r.bvh_bytes_per_triangle,
            "rays": r.rays,
            "occluded": r.occluded,
            "single_thread_rays_per_s": r.single_thread_rays_per_s,
            "multi_thread_rays_per_s": r.multi_thread_rays_per_s,
            "threads": r.threads,
        });
        if let Some(g) = gpu {
            report["gpu"] = serde_json::to_value(g)?;
        }
        std::fs::write(&path, serde_json::to_string_pretty(&report)?)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    }
    Ok(())
}

/// The GPU tracer (`ray_traced`'s traversal) on the same rays.
#[derive(serde::Serialize)]
struct GpuRays {
    device: String,
    rays_per_s: f64,
    upload_ms: f64,
    bytes_per_triangle: f64,
    stack_entries: u32,
    /// Rays whose GPU answer is not the CPU's.
    mismatches: usize,
}

fn gpu_rays(set: &penumbra_trace::bench::RaySet<'_>, seconds: f64) -> anyhow::Result<GpuRays> {
    let gpu = penumbra_gpu::GpuContext::new()?;
    let start = std::time::Instant::now();
    let batch = penumbra::ray_traced::RayBatch::new(&gpu, &set.reference.bvh.flatten())?;
    let uploaded = batch.upload(&set.rays)?;
    gpu.wait_idle()?;
    let upload_ms = start.elapsed().as_secs_f64() * 1e3;
    let answers = batch.occluded_uploaded(&uploaded)?;
    let cpu = set.reference.bvh.occluded_batch(&set.rays);
    let mismatches = answers.iter().zip(&cpu).filter(|(a, b)| a != b).count();
    let mut failure = None;
    let rays_per_s = penumbra_trace::bench::best_pass_rate(set.rays.len(), seconds, || {
        if let Err(e) = batch.trace(&uploaded) {
            failure.get_or_insert(e);
        }
    });
    if let Some(e) = failure {
        return Err(e.into());
    }
    Ok(GpuRays {
        device: gpu.describe(),
        rays_per_s,
        upload_ms,
        bytes_per_triangle: batch.bvh.bytes_per_triangle(),
        stack_entries: batch.bvh.stack_entries,
        mismatches,
    })
}

fn run_frames(args: FrameBenchArgs) -> anyhow::Result<()> {
    let scene_name = args.scene.clone().unwrap_or_default();
    let all_sets = crate::parse_sets(&args.sets)?;
    let ao = args.ao.request(&all_sets)?;
    let (sets, _) = penumbra::ambient_occlusion::split_sets(&all_sets);
    if let Some(path) = &args.json {
        crate::outputs::check_writable("--json", path)?;
    }
    let scene = crate::scene_args::load_scene(&scene_name, &args.scene_options, &args.view)?;
    let (width, height) = image_size(&scene.cameras[args.view.camera], Some(args.width), Some(args.height));
    let desc = penumbra::registry::find(&args.technique)?;
    let params = desc.parse(&sets)?;
    desc.check(&params, &scene)?;
    let gpu = penumbra_gpu::GpuContext::new()?;
    let settings = FrameSettings { width, height, camera: args.view.camera, spp: 1, seed: 0, terminator: args.view.terminator.into() };
    let renderer = Renderer::new(&gpu, &scene, &settings)?;
    let mut ao = ao.build(&renderer)?;
    let mut technique = desc.build(params, &renderer)?;

    let progress = indicatif::ProgressBar::new((args.warmup + args.frames) as u64)
        .with_style(indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} frames").expect("valid template"))
        .with_message(format!("bench {} (ao {}) on {scene_name}", args.technique, args.ao.method));
    let mut per_pass: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    let mut frame_ms = Vec::new();
    let mut source = None;
    for frame in 0..args.warmup + args.frames {
        let times = renderer.render_with(&mut technique, &mut ao)?.timings;
        progress.inc(1);
        if frame < args.warmup {
            continue;
        }
        frame_ms.push(times.iter().map(|t| t.milliseconds).sum());
        for t in times {
            source.get_or_insert(t.source);
            if !per_pass.contains_key(&t.label) {
                order.push(t.label.clone());
            }
            per_pass.entry(t.label).or_default().push(t.milliseconds);
        }
    }
    progress.finish_and_clear();

    let passes: Vec<PassStats> = order.iter().map(|label| stats(label, per_pass.remove(label).unwrap_or_default())).collect();
    let frame = stats("frame", frame_ms);
    let source = match source {
        Some(penumbra_gpu::TimingSource::Gpu) => "gpu-timestamps",
        _ => "wall-clock",
    };
    println!("{scene_name} / {} (ao {}) at {width}x{height}, {} frames after {} warm-up, {source}, {}", args.technique, args.ao.method, args.frames, args.warmup, gpu.describe());
    println!("{:<28} {:>10} {:>10} {:>10} {:>10} {:>10}", "pass", "median ms", "min", "p10", "p90", "max");
    for s in passes.iter().chain(std::iter::once(&frame)) {
        println!("{:<28} {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>10.3}", s.label, s.median_ms, s.min_ms, s.p10_ms, s.p90_ms, s.max_ms);
    }
    // Work done once when the technique was built (a precomputed map), not part of any frame.
    let build = technique.setup_timings();
    for (label, ms) in &build {
        println!("built once: {label:<40} {ms:>10.3} ms");
    }
    let (resident, gpu_bytes) = (peak_resident_bytes(), gpu.peak_memory_bytes());
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    match resident {
        Some(r) => println!("memory: peak resident {:.1} MiB (the whole process), GPU buffers and textures {:.1} MiB at most", mib(r), mib(gpu_bytes)),
        None => println!("memory: GPU buffers and textures {:.1} MiB at most", mib(gpu_bytes)),
    }
    if let Some(path) = args.json {
        let report = serde_json::json!({
            "scene": scene_name,
            "technique": args.technique,
            "params": technique.params.describe().into_iter().collect::<BTreeMap<_, _>>(),
            "ao": args.ao.method,
            "ao_params": ao.params.describe().into_iter().collect::<BTreeMap<_, _>>(),
            "width": width,
            "height": height,
            "frames": args.frames,
            "warmup": args.warmup,
            "timing_source": source,
            "device": gpu.describe(),
            "passes": passes,
            "frame": frame,
            "build": build.iter().map(|(label, ms)| serde_json::json!({ "label": label, "milliseconds": ms })).collect::<Vec<_>>(),
            "peak_resident_bytes": resident,
            "peak_gpu_bytes": gpu_bytes,
        });
        std::fs::write(&path, serde_json::to_string_pretty(&report)?)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    }
    Ok(())
}

/// The process's peak resident set (Linux's VmHWM), in bytes; `None` where /proc has no such
/// line. On a software GPU (lavapipe) it includes the GPU's buffers and textures.
pub fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.trim_start_matches("VmHWM:").trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kib * 1024)
}
