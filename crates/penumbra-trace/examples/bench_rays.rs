//! Shadow-ray throughput of penumbra-trace's BVH against obvhs (a wide CWBVH built with PLOC,
//! `BvhBuildParams::medium_build`) on the same rays and the same watertight triangle test,
//! and optionally the `PNRAYS01` dumps that `bench/embree/run.sh` times with Embree.
//!
//! cargo run --release -p penumbra-trace --example bench_rays -- [--dump DIR] [--size N] [--scene NAME]

use glam::Vec3;
use glam_obvhs::Vec3A;
use obvhs::cwbvh::{CwBvh, builder::build_cwbvh_from_tris};
use obvhs::{BvhBuildParams, triangle::Triangle};
use penumbra_trace::bench::{RayBenchOptions, bench_shadow_rays, best_pass_rate, camera_shadow_rays, write_ray_dump};
use penumbra_trace::triangle::WatertightRay;
use penumbra_trace::{PixelCamera, Ray, ReferenceScene};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let dump_dir = value("--dump").map(PathBuf::from);
    let size: u32 = value("--size").map(|s| s.parse()).transpose()?.unwrap_or(1024);
    let options = RayBenchOptions { width: size, height: size, ..Default::default() };
    let scenes = [
        penumbra_scene::builtin::by_name("plane-sphere").ok_or("plane-sphere")?,
        penumbra_scene::builtin::by_name("mesh-on-plane").ok_or("mesh-on-plane")?,
        penumbra_scene::builtin::by_name("mesh-on-plane-loop3").ok_or("mesh-on-plane-loop3")?,
    ];
    let only = value("--scene");
    println!("threads: {}", rayon::current_num_threads());
    for scene in scenes.iter().filter(|s| only.as_ref().is_none_or(|o| *o == s.name)) {
        let ours = bench_shadow_rays(scene, &options)?;
        println!(
            "{:<22} {:>7} tris  {:>7} rays ({:>4.1}% occluded)  penumbra-trace: build {:>7.2} ms  {:>6.2} Mrays/s 1 thread  {:>6.2} Mrays/s all",
            ours.scene,
            ours.triangles,
            ours.rays,
            100.0 * ours.occluded as f64 / ours.rays.max(1) as f64,
            ours.build_ms,
            ours.single_thread_rays_per_s / 1e6,
            ours.multi_thread_rays_per_s / 1e6
        );
        let reference = ReferenceScene::new(scene)?;
        let camera = scene.cameras.first().cloned().unwrap_or_else(|| penumbra_scene::builtin::auto_camera(scene));
        let rays = camera_shadow_rays(&reference, &PixelCamera::from_camera(&camera, size, size), 0, options.seed);
        // The transmittance walk on the same rays: every surface a blocker (it stops at the first
        // hit, as `occluded` does), and every surface letting half through (it visits every hit).
        let bvh = &reference.bvh;
        let walk = |factor: f32| best_pass_rate(rays.len(), options.min_seconds, || rays.iter().map(|r| bvh.transmittance(r.ws_origin, r.ws_direction, r.t_max, |_| factor)).sum::<f32>());
        println!("{:<22} transmittance walk: {:>6.2} Mrays/s 1 thread with blockers, {:>6.2} with every surface at 0.5", "", walk(0.0) / 1e6, walk(0.5) / 1e6);
        let ours_occluded = reference.bvh.occluded_batch(&rays);
        let theirs = Obvhs::build(&reference.bvh.triangles());
        let agree = rays.par_iter().zip(&ours_occluded).filter(|(r, o)| theirs.occluded(r) == **o).count();
        println!(
            "{:<22} obvhs: build {:>7.2} ms  {:>6.2} Mrays/s 1 thread  {:>6.2} Mrays/s all  (agrees on {}/{} rays)",
            "",
            theirs.build_ms,
            throughput(&rays, options.min_seconds, false, |r| theirs.occluded(r)) / 1e6,
            throughput(&rays, options.min_seconds, true, |r| theirs.occluded(r)) / 1e6,
            agree,
            rays.len()
        );
        if let Some(dir) = &dump_dir {
            std::fs::create_dir_all(dir)?;
            let path = dir.join(format!("{}.rays", scene.name));
            let mut file = std::io::BufWriter::new(std::fs::File::create(&path)?);
            write_ray_dump(&mut file, &reference.bvh, &rays, &ours_occluded)?;
            println!("{:<22} wrote {}", "", path.display());
        }
    }
    Ok(())
}

fn throughput(rays: &[Ray], min_seconds: f64, parallel: bool, occluded: impl Fn(&Ray) -> bool + Sync) -> f64 {
    best_pass_rate(rays.len(), min_seconds, || {
        if parallel {
            rays.par_iter().with_min_len(1024).filter(|r| occluded(r)).count()
        } else {
            rays.iter().filter(|r| occluded(r)).count()
        }
    })
}

/// obvhs's CWBVH with triangles reordered to its primitive order, tested with our watertight
/// test so that only the hierarchy and its traversal differ.
struct Obvhs {
    bvh: CwBvh,
    triangles: Vec<[Vec3; 3]>,
    build_ms: f64,
}

impl Obvhs {
    fn build(triangles: &[[Vec3; 3]]) -> Obvhs {
        let a = |v: Vec3| Vec3A::new(v.x, v.y, v.z);
        let tris: Vec<Triangle> =
            triangles.iter().map(|t| Triangle { v0: a(t[0]), v1: a(t[1]), v2: a(t[2]) }).collect();
        let mut best = f64::INFINITY;
        let mut bvh = None;
        for _ in 0..3 {
            let start = Instant::now();
            let built = build_cwbvh_from_tris(&tris, BvhBuildParams::medium_build(), &mut Duration::default());
            best = best.min(start.elapsed().as_secs_f64() * 1e3);
            bvh = Some(built);
        }
        let bvh = bvh.expect("built three times");
        let triangles = bvh.primitive_indices.iter().map(|&i| triangles[i as usize]).collect();
        Obvhs { bvh, triangles, build_ms: best }
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let o = Vec3A::new(ray.ws_origin.x, ray.ws_origin.y, ray.ws_origin.z);
        let d = Vec3A::new(ray.ws_direction.x, ray.ws_direction.y, ray.ws_direction.z);
        let watertight = WatertightRay::new(ray.ws_origin, ray.ws_direction);
        let t_max = ray.t_max;
        !self.bvh.ray_traverse_miss(obvhs::ray::Ray::new(o, d, 0.0, t_max), |_, id| {
            let [v0, v1, v2] = self.triangles[id];
            watertight.intersect(v0, v1, v2, t_max).map_or(f32::INFINITY, |h| h.t)
        })
    }
}
