//! `penumbra`: render a scene with a shadow technique, list techniques and scenes, benchmark.
//! The command names, flags and AOV names are a contract other tools rely on: add, never rename.

mod bench;
mod compare;
mod image_args;
mod outputs;
mod render;
mod scene_args;
mod scene_cmd;
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "penumbra", version, about = "penumbra: every classic shadow algorithm, measured against ground truth")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene with one technique to PNG or EXR, with optional AOVs.
    Render(render::RenderArgs),
    /// List the techniques with their parameters, defaults and docs.
    Techniques {
        /// Print the table as JSON.
        #[arg(long)]
        json: bool,
        /// The ambient-occlusion methods (--ao METHOD) instead of the shadow techniques.
        #[arg(long)]
        ao: bool,
    },
    /// Built-in scenes and scene files: list, export, info.
    #[command(subcommand)]
    Scene(scene_cmd::SceneCommand),
    /// Render the reference and techniques of one scene and write an HTML + JSON comparison report.
    Compare(compare::CompareArgs),
    /// Time each pass of a technique over several frames.
    Bench(bench::BenchArgs),
    /// Open the interactive viewer: the frame `render` writes, live, with every technique's
    /// parameters, debug views and per-pass timings.
    View(view::ViewArgs),
}

fn main() -> ExitCode {
    // Before any thread starts: a private XDG_RUNTIME_DIR when the environment has no usable
    // one, so that Mesa does not print its own "error:" lines; removed when main returns.
    // SAFETY: nothing else runs yet.
    let _runtime_dir = unsafe { penumbra_gpu::ensure_runtime_dir() };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .format(|buf, record| {
            use std::io::Write;
            writeln!(buf, "{}: {}", record.level().as_str().to_lowercase(), record.args())
        })
        .init();
    let cli = Cli::parse();
    // The first Ctrl-C asks long work to stop cleanly (it ends with "error: cancelled"); a
    // second one ends the process at once.
    let handler = ctrlc::set_handler(|| {
        if penumbra::cancel::flag().load(std::sync::atomic::Ordering::Relaxed) {
            penumbra_gpu::remove_made_runtime_dir();
            std::process::exit(130);
        }
        penumbra::cancel::request();
    });
    if let Err(e) = handler {
        log::warn!("Ctrl-C will not stop renders cleanly: {e}");
    }
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Techniques { json, ao } => techniques(json, ao),
        Command::Scene(command) => scene_cmd::run(command),
        Command::Compare(args) => compare::run(args),
        Command::Bench(args) => bench::run(args),
        Command::View(args) => view::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn techniques(json: bool, ao: bool) -> anyhow::Result<()> {
    use penumbra::REGISTRY;
    if json {
        let table = if ao { penumbra_study::catalog::ao_methods_json() } else { penumbra_study::catalog::techniques_json() };
        println!("{}", serde_json::to_string_pretty(&table)?);
        return Ok(());
    }
    if ao {
        ao_methods();
        return Ok(());
    }
    for t in REGISTRY {
        println!("{:<20} {}", t.name, t.description);
        if t.params.is_empty() {
            println!("    (no parameters)");
        }
        for p in t.params {
            println!("    --set {}=<{}>  (default {})\n        {}", p.key, p.kind, p.default, p.doc);
        }
        for r in t.rules {
            println!("    rule on {}: {}", r.keys.join(", "), r.doc);
        }
        for a in t.debug_aovs {
            println!("    --aov {}=FILE.exr  (debug)\n        {}", a.name, a.doc);
        }
        println!("    cut-outs: {}\n    translucent casters: {}", t.materials.cutouts, t.materials.translucent);
    }
    println!();
    ao_methods();
    Ok(())
}

/// The ambient-occlusion methods, apart from the techniques: `--ao METHOD`, `--set ao.KEY=VALUE`.
fn ao_methods() {
    println!("Ambient occlusion methods (--ao METHOD; parameters --set ao.KEY=VALUE; the AOV ambient_occlusion):");
    for m in penumbra::ambient_occlusion::AO_REGISTRY {
        println!("{:<20} {}", m.name, m.description);
        if m.params.is_empty() {
            println!("    (no parameters)");
        }
        for p in m.params {
            println!("    --set ao.{}=<{}>  (default {})\n        {}", p.key, p.kind, p.default, p.doc);
        }
        for r in m.rules {
            println!("    rule on {}: {}", r.keys.iter().map(|k| format!("ao.{k}")).collect::<Vec<_>>().join(", "), r.doc);
        }
        println!("    cut-outs: {}\n    translucent casters: {}", m.materials.cutouts, m.materials.translucent);
    }
}

/// Parses repeated `--set KEY=VALUE` flags.
pub fn parse_sets(sets: &[String]) -> anyhow::Result<Vec<(String, String)>> {
    Ok(sets.iter().map(|s| penumbra::params::split_assignment(s)).collect::<Result<_, _>>()?)
}
