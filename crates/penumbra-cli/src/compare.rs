//! `penumbra compare`: the reference and every chosen technique on one scene, measured against
//! each other, written as report.html + report.json + images (penumbra_study::compare, which
//! the Python `penumbra.compare` runs too).

use clap::Args;
use penumbra::FrameSettings;
use penumbra::frame::image_size;
use penumbra_study::compare::Plan;
use std::path::PathBuf;

#[derive(Args)]
pub struct CompareArgs {
    /// A built-in scene name or a scene file.
    #[arg(long)]
    pub scene: String,
    #[command(flatten)]
    pub scene_options: crate::scene_args::SceneOptions,
    #[command(flatten)]
    pub view: crate::scene_args::ViewOptions,
    /// Comma-separated technique names, or `all` (every technique but the reference).
    #[arg(long, default_value = "all")]
    pub techniques: String,
    /// A parameter of one technique, TECH.KEY=VALUE (e.g. reference.light_samples=64), or of the
    /// --ao methods: ao.KEY=VALUE (every listed method that has KEY, e.g. ao.radius=0.5),
    /// ao.METHOD.KEY=VALUE (one method's; ao.reference.samples=1024 for the truth); repeatable.
    #[arg(long = "set", value_name = "TECH.KEY=VALUE")]
    pub sets: Vec<String>,
    /// One more entry: a technique with parameters of its own (over its TECH.KEY=VALUE sets),
    /// e.g. --variant "shadow_map warp=lispsm filter=pcf"; repeatable. Compared after
    /// --techniques, which may then be empty (--techniques "").
    #[arg(long = "variant", value_name = "\"TECH KEY=VALUE ...\"")]
    pub variants: Vec<String>,
    /// One variant entry per value of one parameter, e.g. --sweep "shadow_map filter=pcf
    /// taps=4,9,16,25": the word with commas is swept, the others are fixed; repeatable.
    /// Compared after the --variant entries.
    #[arg(long = "sweep", value_name = "\"TECH KEY=V1,V2,... [KEY=VALUE ...]\"")]
    pub sweeps: Vec<String>,
    /// Ambient-occlusion methods to measure against the reference's AO at the same radius,
    /// comma-separated, each optionally with its own KEY=VALUE words, e.g. --ao
    /// "gtao,gtao resolution=half,hbao,ssao,ray_traced" (see `penumbra techniques --ao`): MAE,
    /// RMSE, bias, heat maps and frame times in the report's own section and chart.
    #[arg(long = "ao", value_name = "METHOD[ KEY=VALUE...],...", default_value = "")]
    pub ao: String,
    #[command(flatten)]
    pub image: crate::image_args::ImageArgs,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    args.image.check()?;
    let sets: Vec<(String, String)> = crate::parse_sets(&args.sets)?;
    // Every entry's parameters are parsed and checked, once, before any rendering starts.
    let plan = Plan::new(&args.techniques, &sets, &args.variants, &args.sweeps)?.with_ambient_occlusion(&args.ao, &sets)?;
    let scene = crate::scene_args::load_scene(&args.scene, &args.scene_options, &args.view)?;
    let (width, height) = image_size(&scene.cameras[args.view.camera], args.image.width, args.image.height);
    plan.check(&scene)?;
    std::fs::create_dir_all(&args.out).map_err(|e| anyhow::anyhow!("--out {}: cannot create the folder: {e}", args.out.display()))?;
    crate::outputs::check_writable("--out", &args.out.join("report.html"))?;

    let gpu = penumbra_gpu::GpuContext::new()?;
    let settings = FrameSettings { width, height, camera: args.view.camera, spp: args.image.spp, seed: args.image.seed, terminator: args.view.terminator.into() };
    let outcome = penumbra_study::compare::run(plan, &gpu, &scene, &settings, args.image.exposure, Some(&args.out))?;
    let comparison = outcome.comparison;
    penumbra_metrics::write_report(&args.out, &comparison)?;
    println!("wrote {}", args.out.join("report.html").display());
    for t in &comparison.techniques {
        let v = &t.metrics.visibility.all_lights;
        println!(
            "  {:<36} misclassified {:>7.3} %  RMSE {:.4}  FLIP {:.4}  {:>9.2} ms",
            t.label,
            100.0 * v.misclassified_fraction,
            v.rmse,
            t.metrics.image.flip_mean,
            t.timings.total_ms()
        );
    }
    for m in comparison.ambient_occlusion.iter().flat_map(|ao| &ao.methods) {
        println!("  ao {:<33} MAE {:.4}  RMSE {:.4}  bias {:+.4}  AO {:>9.2} ms  frame {:>9.2} ms", m.label, m.metrics.mae, m.metrics.rmse, m.metrics.bias, m.ao_ms, m.timings.total_ms());
    }
    Ok(())
}
