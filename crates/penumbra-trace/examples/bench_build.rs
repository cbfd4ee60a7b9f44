//! BVH build time alone: the fastest and the median of `--repeat` builds of a scene's BVH
//! (default mesh-on-plane-loop3, 235k triangles), on all cores and on one.
//!
//! cargo run --release -p penumbra-trace --example bench_build -- [--scene NAME] [--repeat N]

use penumbra_trace::Bvh;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let scene = penumbra_scene::load_named_or_path(&value("--scene").unwrap_or_else(|| "mesh-on-plane-loop3".into()))?;
    let repeat: usize = value("--repeat").map(|s| s.parse()).transpose()?.unwrap_or(20);
    let time = |threads: usize| -> Result<(f64, f64), Box<dyn std::error::Error>> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        let mut ms: Vec<f64> = (0..repeat.max(1))
            .map(|_| {
                pool.install(|| {
                    let start = Instant::now();
                    let bvh = Bvh::build(&scene);
                    let elapsed = start.elapsed().as_secs_f64() * 1e3;
                    std::hint::black_box(bvh).map(|_| elapsed)
                })
            })
            .collect::<Result<_, _>>()?;
        ms.sort_by(f64::total_cmp);
        Ok((ms[0], ms[ms.len() / 2]))
    };
    let all = rayon::current_num_threads();
    let (best, median) = time(all)?;
    let (best1, median1) = time(1)?;
    let stats = Bvh::build(&scene)?.stats();
    println!(
        "{}: {} triangles, {} nodes, {} leaves, depth {}; build ms: {all} threads best {best:.2} median {median:.2}; 1 thread best {best1:.2} median {median1:.2}",
        scene.name, stats.triangles, stats.nodes, stats.leaves, stats.max_depth
    );
    Ok(())
}
