//! Technique `layered_attenuation`: layered attenuation maps (Agrawala, Ramamoorthi, Heirich &
//! Moll 2000, "Efficient image-based methods for rendering soft shadows", §4).
//!
//! Built once per scene and area light, when the technique is built (build.rs): a layered
//! depth image in the *centre view*, a perspective view from the light's centre along its
//! emitting normal (view.rs), whose texels hold the first `layers` surfaces along their rays,
//! each layer sample with a bit mask over the `samples` light samples
//! (penumbra_trace::emitter_points, the points of `multi_point samples=N` and of
//! `reference light_points=N`): bit i is set where sample i's depth image, rendered from the
//! sample with the centre's orientation, sees the layer sample. A two-sided rect or disk gets
//! a second centre view and map for its back, looking the other way. The map does not depend
//! on the camera: it is reused by every frame while the scene and light stay.
//!
//! Per frame and light, one full-screen lookup (lookup.wgsl): the receiver's layer in each
//! texel of its 2 × 2 neighbourhood, S_l = Σ w_i V_i / Σ w_i over its mask, w_i the irradiance
//! kernel of sample i at the receiver (the masks keep visibility per sample rather than a
//! count, because w_i depends on the receiver's normal, known only here), blended bilinearly.
//! Receivers that match no stored layer (more surfaces along the centre's ray than `layers`, or
//! a feature thinner than a texel) take the nearest texel's layer nearest in depth; receivers
//! outside the centre view are lit. Both are counted per frame (the `outside_layers` AOV).
//!
//! Punctual lights go through `shadow_map` with its defaults, as in `multi_point`.
//!
//! Materials: cut-outs cast through their holes (the layers pass through them, the samples'
//! depth images alpha-test them); translucent casters cast nothing, since a mask records
//! whether a sample sees a point, not how much of its light passes: one warning names their
//! materials (`warn_translucent`).
//!
//! Cost: the build, size² · (layers + 1) rays + `samples` depth renders + size² · layers ·
//! samples reprojections per light (reported by `penumbra bench` as its `build` lines); the
//! lookup, 4 · layers plane tests and `samples` kernels per pixel.

mod build;
mod view;

use crate::multi_point::GpuPoint;
use crate::params::{ParamDesc, ParamKind, Params};
use crate::technique::{DebugAov, DebugImage, FrameContext, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use crate::{Error, shadow_map};
use build::{Blockers, BuildStats, LayeredMap, SampleDepth};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgsl::GpuStruct;
use penumbra_gpu::wgpu;
use glam::Vec4;
use penumbra_scene::{AreaShape, Coverage, Light, LightKind, Scene};
use penumbra_trace::emitter_points::{PointPattern, emitter_area, emitter_points};
use std::time::Instant;
use view::LightView;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "layered_attenuation",
    description: "Layered attenuation maps (Agrawala, Ramamoorthi, Heirich & Moll 2000): per area light, once, a layered depth image from the light's centre whose layer samples know which of N light samples see them (from the samples' depth images); per frame, each receiver's layer, S_l the irradiance-weighted fraction; cut-outs cast through their holes, translucent casters not at all (a warning names them)",
    params: &[
        ParamDesc { key: "samples", kind: ParamKind::Int { min: 1, max: MAX_SAMPLES as i64 }, default: "64", doc: "light samples per area light (per side of a two-sided one): the points of multi_point and of reference light_points" },
        crate::multi_point::PATTERN,
        ParamDesc { key: "size", kind: ParamKind::Int { min: 16, max: 4096 }, default: "512", doc: "side in texels of the centre view's layered image and of each sample's depth image" },
        ParamDesc { key: "layers", kind: ParamKind::Int { min: 1, max: MAX_LAYERS as i64 }, default: "4", doc: "surfaces kept per texel along the centre's ray, nearest first (the farther ones are dropped and counted)" },
        ParamDesc { key: "depth_tolerance", kind: ParamKind::Float { min: 1e-4, max: 0.5 }, default: "0.01", doc: "relative depth within which surfaces merge into one layer, a receiver matches a layer and a sample's depth image sees a layer sample" },
    ],
    rules: &[],
    debug_aovs: AOVS,
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "cast through their holes: the layers pass them, the samples' depth images alpha-test them",
        translucent: "cast nothing under area lights (warned); punctual lights go through shadow_map",
    },
    check_scene,
    applies,
    baseline: false,
    quick: &["samples=8", "size=128"],
    shaders: || vec![("layered_attenuation/lookup", lookup_source()), ("layered_attenuation/depth", build::depth_source())],
    construct: |params, setup| Ok(Box::new(LayeredAttenuation::new(params, setup)?)),
};

/// The most samples per light: the masks are 8 words (per side of a two-sided light).
pub const MAX_SAMPLES: u32 = 256;
pub const MAX_LAYERS: u32 = 8;
/// The largest map of one light: WebGPU's default limit on a storage-buffer binding.
pub const MAX_MAP_BYTES: u64 = 128 << 20;

const AOVS: &[DebugAov] = &[
    DebugAov { name: "layers", doc: "per light (channels lightN), the layers stored at the centre-view texel of the pixel's shadow point (0 outside the view and for punctual lights)" },
    DebugAov { name: "outside_layers", doc: "per light (channels lightN): 1 where no stored layer matched the receiver, 2 where it lies outside the centre view, 0 elsewhere; the frame's counts are logged" },
];

/// What the lookup pipeline writes (lookup.wgsl's `OUTPUT`, codes `OUTPUT_*`).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Output {
    Visibility,
    Layers,
    OutsideLayers,
}

fn applies(_key: &str, _params: &Params, scene: &Scene) -> bool {
    scene.lights.iter().any(|l| !l.is_punctual())
}

fn lookup_source() -> String {
    let own = [crate::shaders::choice_constants::<Output>("OUTPUT").as_str(), crate::shaders::EMITTER_POINTS, GpuLayered::wgsl().as_str(), include_str!("lookup.wgsl")].join("\n");
    crate::shaders::screen_space_source(&own)
}

/// Bytes of one light's map: `layers` records of the depth and ⌈points / 32⌉ mask words per
/// texel, and the texel's count.
fn map_bytes(params: &Params, area: &penumbra_scene::AreaLight) -> u64 {
    let points = params.int("samples") as u64 * (1 + area.two_sided as u64);
    let size = params.int("size") as u64;
    sides(area) as u64 * size * size * 4 * (params.int("layers") as u64 * build::record_len(points.div_ceil(32) as u32) as u64 + 1)
}

fn has_punctual(scene: &Scene) -> bool {
    scene.lights.iter().any(Light::is_punctual)
}

/// Refuses emitters without area and maps over [`MAX_MAP_BYTES`], before any GPU work, and
/// applies shadow_map's own checks to the punctual lights it shadows.
fn check_scene(params: &Params, scene: &Scene) -> Result<(), String> {
    for light in &scene.lights {
        let LightKind::Area(area) = &light.kind else { continue };
        let a = emitter_area(scene, area);
        if a.is_nan() || a <= 0.0 {
            return Err(format!("area light '{}' has area {a} m²: it must be above 0 for its `samples` light samples", light.name));
        }
        let bytes = map_bytes(params, area);
        if bytes > MAX_MAP_BYTES {
            return Err(format!(
                "size={} layers={} samples={}: the map of light '{}' needs {} MiB, over the {} MiB a storage buffer holds; lower size, layers or samples",
                params.int("size"),
                params.int("layers"),
                params.int("samples"),
                light.name,
                bytes >> 20,
                MAX_MAP_BYTES >> 20
            ));
        }
    }
    if has_punctual(scene) {
        (shadow_map::DESC.check_scene)(&shadow_map::DESC.parse(&[]).map_err(|e| e.to_string())?, scene)?;
    }
    Ok(())
}

/// How much of what the light can reach its centre views miss (more than 80° off their axes),
/// said once when the map is built: the lookup treats those
/// receivers as lit, which is right only where nothing shadows them. Counted over the scene's
/// vertices in front of some light sample's emitting side, the light's own mesh left out:
/// (outside, reachable).
fn outside_the_view(scene: &Scene, light: &Light, views: &[LightView], points: &[penumbra_trace::EmitterPoint]) -> (usize, usize) {
    let (mut reachable, mut outside) = (0usize, 0usize);
    for (m, mesh) in scene.meshes.iter().enumerate() {
        if Some(m) == light.emitter_mesh() {
            continue;
        }
        for &p in &mesh.ws_positions {
            if !points.iter().any(|q| (p - q.ws_position).dot(q.ws_normal) > 0.0) {
                continue;
            }
            reachable += 1;
            let size = views[0].size as f32;
            let inside = views.iter().any(|v| v.project(p).is_some_and(|(t, _)| t.x >= 0.0 && t.y >= 0.0 && t.x <= size && t.y <= size));
            outside += !inside as usize;
        }
    }
    (outside, reachable)
}

/// The scene's translucent materials (on some mesh) by name, said once in a warning: the map
/// casts none of them under area lights, since a mask holds whether a light sample sees a
/// point, not how much of its light arrives; a receiver behind a pane is lit as if the pane
/// were not there. (Punctual lights go through shadow_map, which honours them.)
fn warn_translucent(scene: &Scene) {
    let used = |i: usize| scene.meshes.iter().any(|m| m.material == i);
    let names: Vec<String> = scene
        .materials
        .iter()
        .enumerate()
        .filter(|&(i, m)| used(i) && m.coverage(&scene.images) == Coverage::Translucent)
        .map(|(_, m)| format!("'{}'", m.name))
        .collect();
    if !names.is_empty() {
        log::warn!(
            "layered_attenuation: translucent material {} casts no shadow from area lights: its meshes are left out of the layers and the samples' depth images, which record whether a sample sees a point, not how much of its light passes",
            names.join(", ")
        );
    }
}

penumbra_gpu::gpu_struct! {
    /// `Layered`, lookup.wgsl's map: one centre view per emitting side (a second for the back
    /// of a two-sided planar light, looking the other way), their maps one after the other in
    /// the buffers.
    struct GpuLayered as "Layered" {
        /// Per side.
        view_from_world: [[f32; 16]; 2],
        ws_eye: [f32; 3],
        sides: u32,
        /// Per side: tan of half the view's field of view.
        tan_half: [f32; 2],
        /// Texels a side.
        size: u32,
        /// Most layers a texel holds.
        layers: u32,
        /// Mask words a layer sample (⌈N / 32⌉).
        words: u32,
        /// Light samples N.
        points: u32,
        depth_tolerance: f32,
        /// The light's index, for its `outside` counters.
        light: u32,
        /// The emitter's plane (front normal, offset): receivers with plane · (p, 1) < 0 use
        /// side 1.
        ws_side_plane: [f32; 4],
    }
}

impl GpuLayered {
    fn to_gpu(views: &[LightView], map: &LayeredMap, points: u32, depth_tolerance: f32, light: usize, ws_side_plane: Vec4) -> GpuLayered {
        let view = |i: usize| views[i.min(views.len() - 1)];
        GpuLayered {
            view_from_world: [view(0).view_from_world().to_cols_array(), view(1).view_from_world().to_cols_array()],
            ws_eye: view(0).ws_eye.to_array(),
            sides: views.len() as u32,
            tan_half: [view(0).tan_half, view(1).tan_half],
            size: map.size,
            layers: map.layers,
            words: map.words,
            points,
            depth_tolerance,
            light: light as u32,
            ws_side_plane: ws_side_plane.to_array(),
        }
    }
}

/// The sides of an area light that get their own centre view: both of a two-sided rect or disk
/// (each lights its own half-space), one otherwise.
fn sides(area: &penumbra_scene::AreaLight) -> usize {
    match area.shape {
        AreaShape::Rect { .. } | AreaShape::Disk { .. } if area.two_sided => 2,
        _ => 1,
    }
}

/// One area light's map on the GPU, and what building it cost.
struct LightMap {
    group: wgpu::BindGroup,
    stats: BuildStats,
    build_ms: f64,
}

struct LayeredAttenuation<'a> {
    /// Per scene light; `None` for a punctual one.
    maps: Vec<Option<LightMap>>,
    punctual: Option<Box<dyn Technique + 'a>>,
    /// By [`Output`].
    pipelines: Vec<wgpu::RenderPipeline>,
    /// Per light: receivers no layer matched, receivers outside the view (lookup.wgsl).
    outside: wgpu::Buffer,
}

impl<'a> LayeredAttenuation<'a> {
    fn new(params: &Params, setup: &FrameResources<'a>) -> Result<LayeredAttenuation<'a>, Error> {
        let gpu = setup.gpu;
        let device = &gpu.device;
        let group_layout = layout::bind_group_layout(
            device,
            "layered_attenuation lookup",
            &[layout::uniform(0, SCREEN), layout::storage(1, SCREEN), layout::storage(2, SCREEN), layout::storage(3, SCREEN), layout::storage_read_write(4, SCREEN)],
        );
        let module = penumbra_gpu::shader_module(device, "layered_attenuation lookup", &setup.bindings.light_source(&lookup_source()));
        let groups = [Some(&setup.bindings.frame_layout), Some(&setup.bindings.light_layout), Some(&group_layout)];
        let pipelines = <Output as strum::VariantArray>::VARIANTS
            .iter()
            .map(|&output| {
                penumbra_gpu::fullscreen_pipeline(
                    device,
                    &penumbra_gpu::Fullscreen {
                        label: "layered_attenuation lookup",
                        module: &module,
                        fragment: "fs_layered",
                        groups: &groups,
                        targets: &[Some(crate::frame::VISIBILITY_FORMAT.into())],
                        constants: &[("OUTPUT", crate::params::code(output) as f64), crate::frame::light_kinds(setup.scene)],
                    },
                )
            })
            .collect();
        let lights = setup.scene.lights.len().max(1);
        let outside = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("layered_attenuation outside counts"),
            size: 8 * lights as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bvh = match setup.scene.lights.iter().any(|l| !l.is_punctual()) {
            true => Some(penumbra_trace::Bvh::build(setup.scene)?),
            false => None,
        };
        if bvh.is_some() {
            warn_translucent(setup.scene);
        }
        let mut maps = Vec::with_capacity(setup.scene.lights.len());
        for (l, light) in setup.scene.lights.iter().enumerate() {
            let LightKind::Area(area) = &light.kind else {
                maps.push(None);
                continue;
            };
            let start = Instant::now();
            let points = emitter_points(setup.scene, area, l, params.int("samples") as u32, params.choice::<PointPattern>("pattern"), setup.settings.seed);
            let bounds = view::bounds_without(setup.scene, light.emitter_mesh());
            let ws_centre = light.ws_hard_shadow_point(setup.scene).truncate();
            let forward = view::forward(light, ws_centre, &bounds);
            let directions: Vec<glam::Vec3> = match sides(area) {
                2 => vec![forward, -forward],
                _ => vec![forward],
            };
            let views: Vec<LightView> = directions.iter().map(|&d| LightView::centre(ws_centre, d, &bounds, params.int("size") as u32)).collect();
            let (missed, reachable) = outside_the_view(setup.scene, light, &views, &points);
            if missed > 0 {
                log::warn!(
                    "layered_attenuation: light '{}': {missed} of the {reachable} scene vertices it lights lie outside its centre view \
                     (more than {}° off its axis) and are taken as lit there",
                    light.name,
                    view::MAX_HALF_ANGLE_DEGREES
                );
            }
            let tolerance = params.float("depth_tolerance") as f32;
            let depth = SampleDepth::new(gpu, setup.gpu_scene, light.emitter_mesh(), views[0].size);
            let blockers = Blockers::of(setup.scene, light.emitter_mesh());
            let bvh = bvh.as_ref().expect("built when the scene has an area light");
            // One map per side, the second's texels after the first's in the same buffers.
            let mut map: Option<LayeredMap> = None;
            for centre in &views {
                let samples: Vec<LightView> = points.iter().map(|p| centre.moved_to(p.ws_position, &bounds)).collect();
                let side = build::build(bvh, centre, &samples, &blockers, params.int("layers") as u32, tolerance, |v| depth.render(gpu, setup.gpu_scene, v))?;
                map = Some(match map {
                    None => side,
                    Some(first) => first.followed_by(side),
                });
            }
            let map = map.expect("at least one side");
            let bytes = 4 * (map.records.len() + map.counts.len()) as u64;
            if bytes > device.limits().max_storage_buffer_binding_size {
                return Err(Error::Invalid(format!("layered_attenuation: the map of light '{}' needs {} MiB, over this device's storage-buffer limit; lower size or layers", light.name, bytes >> 20)));
            }
            let storage = wgpu::BufferUsages::STORAGE;
            let ws_side_plane = directions[0].extend(-directions[0].dot(ws_centre));
            let uniform = GpuLayered::to_gpu(&views, &map, points.len() as u32, tolerance, l, ws_side_plane);
            let uniform = penumbra_gpu::uniform_buffer(device, "layered_attenuation map", &uniform);
            let gpu_points: Vec<GpuPoint> = points.iter().map(GpuPoint::to_gpu).collect();
            let points_buffer = penumbra_gpu::buffer_init(device, "layered_attenuation samples", &gpu_points, storage);
            let counts = penumbra_gpu::buffer_init(device, "layered_attenuation layer counts", &map.counts, storage);
            let records = penumbra_gpu::buffer_init(device, "layered_attenuation layers", &map.records, storage);
            let group = layout::bind_group(
                device,
                "layered_attenuation lookup",
                &group_layout,
                &[uniform.as_entire_binding(), points_buffer.as_entire_binding(), counts.as_entire_binding(), records.as_entire_binding(), outside.as_entire_binding()],
            );
            let build_ms = start.elapsed().as_secs_f64() * 1e3;
            let s = map.stats;
            log::info!(
                "layered_attenuation: light '{}': {}² map, {} samples, built in {build_ms:.0} ms (peel {:.0}, depth images {:.0}, masks {:.0}); {} of {} texels hold layers, {:.2} a texel on average, {} overflowed {} layers",
                light.name,
                map.size,
                points.len(),
                s.peel_ms,
                s.render_ms,
                s.gather_ms,
                s.texels_with_layers,
                map.counts.len(),
                s.layer_samples as f64 / s.texels_with_layers.max(1) as f64,
                s.overflowing_texels,
                map.layers
            );
            maps.push(Some(LightMap { group, stats: s, build_ms }));
        }
        let punctual = match has_punctual(setup.scene) {
            true => Some(gpu.scoped(|| (shadow_map::DESC.construct)(&shadow_map::DESC.parse(&[])?, setup))??),
            false => None,
        };
        Ok(LayeredAttenuation { maps, punctual, pipelines, outside })
    }

    /// One full-screen pass of `output` for area light `l` into `target`; the visibility pass
    /// first zeroes the light's outside counts.
    fn draw(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources<'_>, l: usize, output: Output, target: &wgpu::TextureView, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let map = self.maps[l].as_ref().expect("an area light's map");
        if output == Output::Visibility {
            encoder.clear_buffer(&self.outside, 8 * l as u64, Some(8));
        }
        let groups = [Some(&frame.bindings.frame_group), Some(&frame.bindings.light_groups[l]), Some(&map.group)];
        penumbra_gpu::draw_fullscreen(encoder, "layered_attenuation lookup", target, &self.pipelines[crate::params::code(output) as usize], &groups, stamps);
    }

    /// The last frame's outside counts per light: (no matching layer, outside the view).
    fn outside_counts(&self, ctx: &FrameContext<'_>) -> Result<Vec<[u32; 2]>, Error> {
        let gpu = ctx.frame.gpu;
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("layered_attenuation outside readback"),
            size: self.outside.size(),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.outside, 0, &staging, 0, self.outside.size());
        gpu.queue.submit([encoder.finish()]);
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&penumbra_gpu::map_read(gpu, &staging)?);
        Ok(words.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
    }
}

impl Technique for LayeredAttenuation<'_> {
    fn extra_timed_passes(&self) -> u32 {
        self.punctual.as_ref().map_or(0, |p| p.extra_timed_passes())
    }

    fn begin_frame(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        match &mut self.punctual {
            Some(punctual) => punctual.begin_frame(ctx),
            None => Ok(()),
        }
    }

    fn begin_translucent_layer(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        match &mut self.punctual {
            Some(punctual) => punctual.begin_translucent_layer(ctx),
            None => Ok(()),
        }
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        if self.maps[light_index].is_none() {
            let punctual = self.punctual.as_mut().expect("built when the scene has a punctual light");
            return punctual.visibility(ctx, light_index);
        }
        let (gpu, frame) = (ctx.frame.gpu, ctx.frame);
        let target = &frame.targets.visibility_layers[light_index];
        let this = &*self;
        ctx.profiler.gpu_pass(gpu, &format!("layered_attenuation/lookup/light{light_index}"), |encoder, stamps| {
            this.draw(encoder, &frame, light_index, Output::Visibility, target, stamps)
        })?;
        Ok(())
    }

    fn setup_timings(&self) -> Vec<(String, f64)> {
        let mut timings = Vec::new();
        for (l, map) in self.maps.iter().enumerate() {
            let Some(map) = map else { continue };
            let s = &map.stats;
            timings.push((format!("layered_attenuation/build/light{l}"), map.build_ms));
            timings.push((format!("layered_attenuation/build/light{l}/peel"), s.peel_ms));
            timings.push((format!("layered_attenuation/build/light{l}/depth_images"), s.render_ms));
            timings.push((format!("layered_attenuation/build/light{l}/masks"), s.gather_ms));
        }
        timings
    }

    fn render_debug_aovs(&mut self, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        let (gpu, w, h) = (ctx.frame.gpu, ctx.frame.targets.width, ctx.frame.targets.height);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let texture = penumbra_gpu::texture_2d(&gpu.device, "layered_attenuation debug", [w, h], 1, crate::frame::VISIBILITY_FORMAT, usage);
        let target = texture.create_view(&Default::default());
        let mut images = Vec::new();
        for &name in names {
            let (name, output) = match name {
                "layers" => ("layers", Output::Layers),
                _ => ("outside_layers", Output::OutsideLayers),
            };
            let mut channels = Vec::new();
            for l in 0..self.maps.len() {
                let values = match self.maps[l] {
                    Some(_) => {
                        let mut encoder = gpu.device.create_command_encoder(&Default::default());
                        self.draw(&mut encoder, &ctx.frame, l, output, &target, None);
                        gpu.queue.submit([encoder.finish()]);
                        penumbra_gpu::read_f32_layer(gpu, &texture, 0, 1)?
                    }
                    None => vec![0.0; (w * h) as usize],
                };
                channels.push((format!("light{l}"), values));
            }
            if output == Output::OutsideLayers {
                for (l, [no_layer, outside_view]) in self.outside_counts(ctx)?.into_iter().enumerate().filter(|(l, _)| self.maps.get(*l).is_some_and(Option::is_some)) {
                    let line = format!("layered_attenuation: light {l}: {no_layer} receivers matched no stored layer, {outside_view} lay outside the centre view in the last frame");
                    if no_layer > 0 { log::warn!("{line}") } else { log::info!("{line}") }
                }
            }
            images.push(DebugImage { name, channels, size: None });
        }
        Ok(images)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_uniform_has_its_wgsl_layout() {
        assert_eq!(penumbra_gpu::wgsl::check_layout::<GpuLayered>(), Ok(()));
    }

    /// The centre view of area-light's one-sided rect holds everything the light reaches; stood
    /// up and two-sided, its back face lights ground the front view cannot see, which is
    /// counted, and which the back view (a two-sided rect gets both) holds.
    #[test]
    fn what_the_centre_views_miss_is_counted() {
        let count = |scene: &Scene, both_sides: bool| {
            let LightKind::Area(area) = &scene.lights[0].kind else { panic!("an area light") };
            let points = emitter_points(scene, area, 0, 16, PointPattern::Stratified, 0);
            let light = &scene.lights[0];
            let bounds = view::bounds_without(scene, light.emitter_mesh());
            let ws_centre = light.ws_hard_shadow_point(scene).truncate();
            let forward = view::forward(light, ws_centre, &bounds);
            let directions = if both_sides { vec![forward, -forward] } else { vec![forward] };
            let views: Vec<LightView> = directions.iter().map(|&d| LightView::centre(ws_centre, d, &bounds, 64)).collect();
            outside_the_view(scene, light, &views, &points)
        };
        let mut scene = penumbra_scene::builtin::by_name("area-light").unwrap();
        let (outside, reachable) = count(&scene, false);
        assert!(outside == 0 && reachable > 100, "{outside} of {reachable}");
        let LightKind::Area(area) = &mut scene.lights[0].kind else { panic!("an area light") };
        let tilt = 70f32.to_radians();
        area.shape = penumbra_scene::AreaShape::Rect { center: glam::Vec3::new(0.1, 1.6, 0.2), u_half: glam::Vec3::X * 0.5, v_half: glam::Vec3::new(0.0, tilt.sin(), tilt.cos()) * 0.5 };
        area.two_sided = true;
        assert_eq!(sides(area), 2);
        let (front_only, _) = count(&scene, false);
        let (both, _) = count(&scene, true);
        assert!(front_only > 0 && both < front_only, "the back face's ground: {front_only} outside the front view, {both} outside both");
    }

    #[test]
    fn an_area_light_without_area_is_refused_before_any_gpu_work() {
        let mut scene = penumbra_scene::builtin::by_name("area-light").unwrap();
        let LightKind::Area(area) = &mut scene.lights[0].kind else { panic!("area-light has an area light") };
        let AreaShape::Rect { v_half, .. } = &mut area.shape else { panic!("a rect light") };
        *v_half = glam::Vec3::ZERO;
        let error = DESC.check(&DESC.parse(&[]).unwrap(), &scene).unwrap_err().to_string();
        assert!(error.contains("layered_attenuation") && error.contains("area 0") && error.contains("above 0"), "{error}");
    }

    #[test]
    fn a_map_over_the_storage_limit_names_its_parameters() {
        let scene = penumbra_scene::builtin::by_name("area-light").unwrap();
        let sets = |pairs: &[(&str, &str)]| pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect::<Vec<_>>();
        let big = DESC.parse(&sets(&[("size", "2048"), ("layers", "8"), ("samples", "256")])).unwrap();
        let error = DESC.check(&big, &scene).unwrap_err().to_string();
        assert!(error.contains("size=2048") && error.contains("layers=8") && error.contains("128 MiB"), "{error}");
        assert!(DESC.check(&DESC.parse(&[]).unwrap(), &scene).is_ok());
    }

    #[test]
    fn zero_layers_or_samples_are_refused_with_their_range() {
        for key in ["layers", "samples"] {
            let error = DESC.parse(&[(key.to_string(), "0".to_string())]).unwrap_err().to_string();
            assert!(error.contains(key) && error.contains("[1, "), "{error}");
        }
    }
}
