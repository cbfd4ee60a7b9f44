//! Building one light's layered attenuation map, once per scene and light (Agrawala,
//! Ramamoorthi, Heirich & Moll 00, §4):
//!
//! 1. *Layers.* Each texel of the centre view holds the first `layers` surfaces along its ray
//!    (the CPU tracer's closest hits on what casts, [`Blockers`]: the emitter, translucent and
//!    invisible meshes left out, a cut-out's holes passed through), surfaces within
//!    `depth_tolerance` of each other merged, the rest dropped and counted. These are every surface a receiver
//!    could lie on, lit or not: a receiver no sample sees still finds its layer, with an
//!    empty mask, so "no layer matches" means a failure of the map, never an umbra.
//! 2. *Sample depth images.* The scene's depth from each light sample, rasterised with the
//!    centre's orientation and field of view (view.rs), read back one at a time: the same
//!    casters, cut-outs alpha-tested by the G-buffer's rule (`depth_pass`).
//! 3. *Masks.* Each layer sample is reprojected into each sample's depth image (the inverse
//!    of the paper's forward warp): bit i of its mask is set when sample i sees it, i.e. its
//!    depth is within `depth_tolerance` of the farthest of the 2 × 2 depths around where it
//!    lands. Warping forward instead leaves holes wherever a sample sees a surface more
//!    obliquely than the centre does (each reads as "sample i is blocked"); gathering has none,
//!    and the 2 × 2 maximum keeps a surface seen at a grazing angle from shadowing itself (at
//!    the cost of up to one sample texel of light past an occluder's edge).
//!
//! Cost: size² · (layers + 1) rays, `samples` depth renders and readbacks, and
//! size² · layers · samples reprojections (rayon).

use super::view::LightView;
use crate::Error;
use crate::depth_pass::{self, Draw, Surface};
use crate::gpu_scene::GpuScene;
use glam::{Mat4, Vec2, Vec3};
use penumbra_gpu::layout;
use penumbra_gpu::{GpuContext, wgpu};
use penumbra_scene::{Coverage, Scene};
use penumbra_trace::{Bvh, PrimRef, Ray};
use rayon::prelude::*;
use std::time::Instant;

/// What inserting a surface's depth into a texel's sorted layers did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Insert {
    /// Within the tolerance of layer `i`, which keeps its depth.
    Merged(usize),
    /// A new layer at position `i`.
    Opened(usize),
    /// A new layer at position `i`, the farthest layer dropped to make room.
    Evicted(usize),
    /// Behind every layer of a full texel: dropped.
    Dropped,
}

/// Inserts `depth` into `layers` (sorted nearest first, at most `capacity`): merged into a
/// layer within `tolerance` (relative to that layer's depth), else a new layer in order,
/// keeping the nearest `capacity`.
pub fn insert_layer(layers: &mut Vec<f32>, capacity: usize, depth: f32, tolerance: f32) -> Insert {
    if let Some(i) = layers.iter().position(|&l| (depth - l).abs() <= tolerance * l) {
        return Insert::Merged(i);
    }
    let at = layers.partition_point(|&l| l < depth);
    if layers.len() < capacity {
        layers.insert(at, depth);
        return Insert::Opened(at);
    }
    if at >= capacity {
        return Insert::Dropped;
    }
    layers.pop();
    layers.insert(at, depth);
    Insert::Evicted(at)
}

/// A light's layered map as the lookup reads it.
pub struct LayeredMap {
    pub size: u32,
    pub layers: u32,
    /// Mask words per layer sample: ⌈points / 32⌉.
    pub words: u32,
    /// Per texel (row-major, top row first), how many layers it holds.
    pub counts: Vec<u32>,
    /// Per texel and layer (`layers` records a texel, unused ones zero), [`record_len`] words:
    /// the distance from the centre along the texel's ray (f32 bits), then the mask (bit i of
    /// word i / 32: sample i sees it).
    pub records: Vec<u32>,
    pub stats: BuildStats,
}

impl LayeredMap {
    /// This map with `next` (the same size, layers and words: the other side of a two-sided
    /// light) after it in its buffers; the statistics add up.
    pub fn followed_by(mut self, next: LayeredMap) -> LayeredMap {
        assert_eq!((self.size, self.layers, self.words), (next.size, next.layers, next.words), "the sides' maps share their layout");
        self.counts.extend(next.counts);
        self.records.extend(next.records);
        let (a, b) = (&mut self.stats, next.stats);
        a.texels_with_layers += b.texels_with_layers;
        a.layer_samples += b.layer_samples;
        a.overflowing_texels += b.overflowing_texels;
        a.peel_ms += b.peel_ms;
        a.render_ms += b.render_ms;
        a.gather_ms += b.gather_ms;
        self
    }
}

/// Words per layer record: the depth and the mask.
pub fn record_len(words: u32) -> usize {
    1 + words as usize
}

/// What a build did and cost, for the log and the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BuildStats {
    /// Texels holding at least one layer, and layer samples in all.
    pub texels_with_layers: usize,
    pub layer_samples: usize,
    /// Texels whose ray met more surfaces than `layers` (the farther ones are dropped).
    pub overflowing_texels: usize,
    /// Wall-clock milliseconds of the three steps.
    pub peel_ms: f64,
    pub render_ms: f64,
    pub gather_ms: f64,
}

/// The most hits traced along one texel's ray: merged hits (coplanar faces) count too.
const MAX_HITS_PER_LAYER: usize = 4;

/// What the map's layers and sample depth images are made of, mesh by mesh: the meshes that
/// cast (opaque and cut-out ones, not the light's own emitter, nor translucent or invisible
/// ones, which layered_attenuation does not cast: mod.rs warns), where they are there.
pub struct Blockers<'a> {
    casts: Vec<bool>,
    /// Cut-outs' holes are read from the scene's materials (None: every mesh is opaque).
    cutouts: Option<(&'a Scene, Vec<bool>)>,
}

impl<'a> Blockers<'a> {
    pub fn of(scene: &'a Scene, excluded: Option<usize>) -> Blockers<'a> {
        let coverage: Vec<Coverage> = scene.meshes.iter().map(|m| scene.materials[m.material].coverage(&scene.images)).collect();
        let casts = coverage.iter().enumerate().map(|(i, c)| Some(i) != excluded && matches!(c, Coverage::Opaque | Coverage::Cutout)).collect();
        Blockers { casts, cutouts: Some((scene, coverage.iter().map(|c| *c == Coverage::Cutout).collect())) }
    }

    /// `meshes` opaque meshes, every one but `excluded`.
    #[cfg(test)]
    pub fn opaque(meshes: usize, excluded: Option<usize>) -> Blockers<'static> {
        Blockers { casts: (0..meshes).map(|i| Some(i) != excluded).collect(), cutouts: None }
    }

    /// Whether a ray stops where it crosses `prim` at barycentrics `b`: a mesh that casts,
    /// but not in a cut-out's hole.
    fn stops(&self, prim: PrimRef, b: Vec2) -> bool {
        let mesh = prim.mesh as usize;
        self.casts.get(mesh).copied().unwrap_or(false)
            && match &self.cutouts {
                Some((scene, cutouts)) if cutouts[mesh] => scene.transmittance_at(mesh, prim.triangle as usize, b.x, b.y) < 1.0,
                _ => true,
            }
    }
}

/// Step 1: the first `capacity` surfaces of `blockers` along each texel's ray of `view`.
/// Returns per texel its sorted depths, and how many texels overflowed.
pub fn peel(bvh: &Bvh, view: &LightView, blockers: &Blockers<'_>, capacity: usize, tolerance: f32) -> (Vec<Vec<f32>>, usize) {
    let size = view.size;
    let texels: Vec<(Vec<f32>, bool)> = (0..size * size)
        .into_par_iter()
        .with_min_len(64)
        .map(|t| {
            let dir = view.texel_ray(t % size, t / size);
            let mut layers = Vec::with_capacity(capacity);
            let mut t0 = 0.0f32;
            for _ in 0..MAX_HITS_PER_LAYER * capacity + 1 {
                let ray = Ray { ws_origin: view.ws_eye + t0 * dir, ws_direction: dir, t_max: 2.0 * view.far };
                let Some(hit) = bvh.intersect_where_at(&ray, |prim, _, b| blockers.stops(prim, b)) else { break };
                let depth = t0 + hit.t;
                if matches!(insert_layer(&mut layers, capacity, depth, tolerance), Insert::Evicted(_) | Insert::Dropped) {
                    return (layers, true);
                }
                // Past the surface just found: far below the merge tolerance, far above f32's step.
                t0 = depth * (1.0 + 1e-5) + 1e-6;
            }
            (layers, false)
        })
        .collect();
    let overflowing = texels.iter().filter(|(_, o)| *o).count();
    (texels.into_iter().map(|(l, _)| l).collect(), overflowing)
}

/// Whether `view` (a sample's), whose linear view depth per texel is `depth`, sees `ws_p`:
/// behind the sample's eye it does not (that side is behind the emitter); outside its image
/// nothing was recorded in front of the point, so it does.
pub fn sample_sees(view: &LightView, depth: &[f32], ws_p: Vec3, tolerance: f32) -> bool {
    let Some((texel, z)) = view.project(ws_p) else { return false };
    let s = view.size as f32;
    if !(texel.x >= 0.0 && texel.y >= 0.0 && texel.x <= s && texel.y <= s) {
        return true;
    }
    let last = view.size as i64 - 1;
    let (x0, y0) = ((texel.x - 0.5).floor() as i64, (texel.y - 0.5).floor() as i64);
    let mut farthest = 0.0f32;
    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let (x, y) = ((x0 + dx).clamp(0, last), (y0 + dy).clamp(0, last));
        farthest = farthest.max(depth[(y * view.size as i64 + x) as usize]);
    }
    z <= farthest * (1.0 + tolerance)
}

/// Steps 1–3 for one light: the layers of `centre`, and the mask over `samples` (each a
/// view from one light sample; `depth_image(view)` renders its reversed-Z depth of the same
/// `blockers`).
pub fn build(
    bvh: &Bvh,
    centre: &LightView,
    samples: &[LightView],
    blockers: &Blockers<'_>,
    capacity: u32,
    tolerance: f32,
    mut depth_image: impl FnMut(&LightView) -> Result<Vec<f32>, Error>,
) -> Result<LayeredMap, Error> {
    let start = Instant::now();
    let (texel_layers, overflowing_texels) = peel(bvh, centre, blockers, capacity as usize, tolerance);
    let peel_ms = start.elapsed().as_secs_f64() * 1e3;
    let size = centre.size;
    let words = (samples.len() as u32).div_ceil(32).max(1);
    let per_texel = capacity as usize * record_len(words);
    let mut records = vec![0u32; texel_layers.len() * per_texel];
    let mut positions = vec![Vec3::ZERO; texel_layers.len() * capacity as usize];
    for (t, layers) in texel_layers.iter().enumerate() {
        let dir = centre.texel_ray(t as u32 % size, t as u32 / size);
        for (k, &d) in layers.iter().enumerate() {
            records[t * per_texel + k * record_len(words)] = d.to_bits();
            positions[t * capacity as usize + k] = centre.ws_eye + d * dir;
        }
    }
    let counts: Vec<u32> = texel_layers.iter().map(|l| l.len() as u32).collect();
    let (mut render_ms, mut gather_ms) = (0.0, 0.0);
    for (i, view) in samples.iter().enumerate() {
        let start = Instant::now();
        let depth: Vec<f32> = depth_image(view)?.into_iter().map(|d| view.view_depth(d)).collect();
        let gathered = Instant::now();
        render_ms += (gathered - start).as_secs_f64() * 1e3;
        let (word, bit) = (1 + i / 32, 1u32 << (i % 32));
        records.par_chunks_mut(per_texel).zip(&counts).enumerate().with_min_len(64).for_each(|(t, (texel, &count))| {
            for k in 0..count as usize {
                if sample_sees(view, &depth, positions[t * capacity as usize + k], tolerance) {
                    texel[k * record_len(words) + word] |= bit;
                }
            }
        });
        gather_ms += gathered.elapsed().as_secs_f64() * 1e3;
    }
    let stats = BuildStats {
        texels_with_layers: counts.iter().filter(|&&c| c > 0).count(),
        layer_samples: counts.iter().map(|&c| c as usize).sum(),
        overflowing_texels,
        peel_ms,
        render_ms,
        gather_ms,
    };
    Ok(LayeredMap { size, layers: capacity, words, counts, records, stats })
}

pub fn depth_source() -> String {
    depth_pass::source(include_str!("depth.wgsl"))
}

/// Step 2 on the GPU: the scene's depth (every mesh that casts, both faces, cut-outs
/// alpha-tested) from one view at a time, into one reused target.
pub struct SampleDepth {
    depth_only: wgpu::RenderPipeline,
    /// Scenes with cut-outs only.
    cutout: Option<wgpu::RenderPipeline>,
    uniform: wgpu::Buffer,
    group: wgpu::BindGroup,
    target: wgpu::Texture,
    view: wgpu::TextureView,
    draws: Vec<Draw>,
}

impl SampleDepth {
    /// The casters of `gpu_scene` but `excluded`, opaque and cut-out (the draws of [`Blockers`]).
    pub fn new(gpu: &GpuContext, gpu_scene: &GpuScene, excluded: Option<usize>, size: u32) -> SampleDepth {
        let device = &gpu.device;
        let group_layout = layout::bind_group_layout(
            device,
            "layered_attenuation sample view",
            &[layout::uniform(0, wgpu::ShaderStages::VERTEX), layout::storage(1, wgpu::ShaderStages::FRAGMENT)],
        );
        let module = penumbra_gpu::shader_module(device, "layered_attenuation sample depth", &depth_source());
        let draws: Vec<Draw> = depth_pass::scene_draws(gpu_scene, excluded).into_iter().filter(|d| !matches!(d.surface, Surface::Translucent { .. })).collect();
        let pipeline = |cutout: bool| {
            // Cut-outs read their material's texture at group 3.
            let groups: &[Option<&wgpu::BindGroupLayout>] =
                if cutout { &[None, None, Some(&group_layout), Some(&gpu_scene.textures.layout)] } else { &[None, None, Some(&group_layout)] };
            let layout = layout::pipeline_layout(device, "layered_attenuation sample depth", groups);
            depth_pass::pipeline(
                device,
                &depth_pass::DepthPipeline {
                    label: "layered_attenuation sample depth",
                    layout: &layout,
                    module: &module,
                    vertex: if cutout { "vs_surface" } else { "vs_depth" },
                    vertices: if cutout { depth_pass::Vertices::SceneSurfaces } else { depth_pass::Vertices::ScenePositions },
                    constants: &[],
                    // Both faces: a closed room's walls and single-sided quads block whichever side faces the sample.
                    primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
                    depth: depth_pass::depth_test(Default::default(), true),
                    fragment: cutout.then_some(("fs_cutout", &[][..])),
                },
            )
        };
        let cutout = draws.iter().any(|d| matches!(d.surface, Surface::Cutout { .. })).then(|| pipeline(true));
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("layered_attenuation sample view"),
            size: std::mem::size_of::<Mat4>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = layout::bind_group(device, "layered_attenuation sample view", &group_layout, &[uniform.as_entire_binding(), gpu_scene.materials.as_entire_binding()]);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let target = penumbra_gpu::texture_2d(device, "layered_attenuation sample depth", [size, size], 1, depth_pass::DEPTH_FORMAT, usage);
        let view = target.create_view(&Default::default());
        SampleDepth { depth_only: pipeline(false), cutout, uniform, group, target, view, draws }
    }

    /// The reversed-Z depth image of `view` (row-major, top row first; 0 where nothing is).
    pub fn render(&self, gpu: &GpuContext, gpu_scene: &GpuScene, view: &LightView) -> Result<Vec<f32>, Error> {
        gpu.queue.write_buffer(&self.uniform, 0, bytemuck::cast_slice(&view.clip_from_world().to_cols_array()));
        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("layered_attenuation sample depth") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("layered_attenuation sample depth"),
                color_attachments: &[],
                depth_stencil_attachment: Some(depth_pass::cleared(&self.view, wgpu::StoreOp::Store)),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(2, &self.group, &[]);
            pass.set_vertex_buffer(0, gpu_scene.vertices.slice(..));
            pass.set_index_buffer(gpu_scene.indices.slice(..), wgpu::IndexFormat::Uint32);
            let cutout = self.cutout.as_ref().unwrap_or(&self.depth_only);
            depth_pass::record(&mut pass, &self.draws, &gpu_scene.textures, |surface| if surface == Surface::Opaque { &self.depth_only } else { cutout });
        }
        gpu.queue.submit([encoder.finish()]);
        Ok(penumbra_gpu::read_f32_layer(gpu, &self.target, 0, 1)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_depth_within_the_tolerance_merges_and_keeps_the_layer_depth() {
        let mut layers = vec![1.0, 2.0];
        assert_eq!(insert_layer(&mut layers, 4, 2.015, 0.01), Insert::Merged(1));
        assert_eq!(insert_layer(&mut layers, 4, 0.995, 0.01), Insert::Merged(0));
        assert_eq!(layers, [1.0, 2.0]);
        // 2 % off is a layer of its own.
        assert_eq!(insert_layer(&mut layers, 4, 2.04, 0.01), Insert::Opened(2));
    }

    #[test]
    fn layers_stay_sorted_nearest_first() {
        let mut layers = Vec::new();
        for d in [3.0, 1.0, 2.0, 0.5] {
            insert_layer(&mut layers, 8, d, 0.01);
        }
        assert_eq!(layers, [0.5, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn a_full_texel_keeps_its_nearest_layers_and_says_what_it_dropped() {
        let mut layers = vec![1.0, 2.0];
        assert_eq!(insert_layer(&mut layers, 2, 3.0, 0.01), Insert::Dropped);
        assert_eq!(insert_layer(&mut layers, 2, 1.5, 0.01), Insert::Evicted(1));
        assert_eq!(layers, [1.0, 1.5]);
        // Merging into a full texel drops nothing.
        assert_eq!(insert_layer(&mut layers, 2, 1.505, 0.01), Insert::Merged(1));
    }

    /// A unit square at height 1 under a view from (0, 2, 0) looking down, over a floor: the
    /// texels inside the square's image hold two layers, the others one.
    #[test]
    fn the_peel_finds_every_surface_along_a_texel_and_counts_overflow() {
        let floor = [[Vec3::new(-4.0, 0.0, -4.0), Vec3::new(4.0, 0.0, -4.0), Vec3::new(4.0, 0.0, 4.0)], [Vec3::new(-4.0, 0.0, -4.0), Vec3::new(4.0, 0.0, 4.0), Vec3::new(-4.0, 0.0, 4.0)]];
        let square = [[Vec3::new(-0.5, 1.0, -0.5), Vec3::new(0.5, 1.0, -0.5), Vec3::new(0.5, 1.0, 0.5)], [Vec3::new(-0.5, 1.0, -0.5), Vec3::new(0.5, 1.0, 0.5), Vec3::new(-0.5, 1.0, 0.5)]];
        let triangles: Vec<[Vec3; 3]> = floor.into_iter().chain(square).collect();
        let refs = (0..4).map(|t| penumbra_trace::PrimRef { mesh: (t / 2) as u32, triangle: t as u32 % 2 }).collect();
        let bvh = Bvh::from_triangles(triangles, refs).unwrap();
        let bounds = penumbra_scene::Bounds { min: Vec3::new(-1.0, 0.0, -1.0), max: Vec3::new(1.0, 1.0, 1.0) };
        let view = LightView::centre(Vec3::new(0.0, 2.0, 0.0), Vec3::NEG_Y, &bounds, 16);
        let (layers, overflowing) = peel(&bvh, &view, &Blockers::opaque(2, None), 2, 0.01);
        let centre = &layers[8 * 16 + 8];
        assert!(centre.len() == 2 && (centre[0] - 1.0).abs() < 0.01 && (centre[1] - 2.0).abs() < 0.01, "{centre:?}");
        assert_eq!((layers[0].len(), overflowing), (1, 0));
        // One layer a texel: the square's texels overflow.
        let (_, overflowing) = peel(&bvh, &view, &Blockers::opaque(2, None), 1, 0.01);
        assert!(overflowing > 0 && overflowing < 256, "{overflowing}");
        // Leaving the square's mesh out, nothing does.
        assert_eq!(peel(&bvh, &view, &Blockers::opaque(2, Some(1)), 1, 0.01).1, 0);
    }

    #[test]
    fn a_sample_sees_what_is_at_its_depth_and_not_what_lies_behind() {
        let bounds = penumbra_scene::Bounds { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let view = LightView::centre(Vec3::new(0.0, 3.0, 0.0), Vec3::NEG_Y, &bounds, 8);
        // Everything at view depth 3 (the plane y = 0), but a blocker at depth 2 in texel (3, 3).
        let mut depth = vec![3.0; 64];
        depth[3 * 8 + 3] = 2.0;
        assert!(sample_sees(&view, &depth, Vec3::ZERO, 0.01));
        let (texel, _) = view.project(Vec3::ZERO).unwrap();
        assert_eq!(texel, glam::Vec2::splat(4.0));
        // A point whose 2 × 2 neighbourhood is all blocker is not seen.
        depth[3 * 8 + 4] = 2.0;
        depth[4 * 8 + 3] = 2.0;
        depth[4 * 8 + 4] = 2.0;
        assert!(!sample_sees(&view, &depth, Vec3::ZERO, 0.01));
        assert!(sample_sees(&view, &depth, Vec3::new(0.0, 1.0, 0.0), 0.01));
        // Behind the eye: never; beside the image: always.
        assert!(!sample_sees(&view, &depth, Vec3::new(0.0, 4.0, 0.0), 0.01));
        assert!(sample_sees(&view, &depth, Vec3::new(50.0, 0.0, 0.0), 0.01));
    }
}
