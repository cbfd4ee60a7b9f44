//! Technique `light_map`: shadows baked for static scenes. When the technique is built, every
//! surface of the scene gets light-map coordinates (atlas.rs: the file's own
//! `TEXCOORD_1`, or one chart per triangle at `texels_per_metre`, capped at `max_size`) and every texel S_l per light from the
//! reference's own estimator at `supersample` points (bake.rs), dilated into the charts'
//! padding; per frame the scene's triangles are drawn with those coordinates onto the frame's
//! surfaces and S_l is one bilinear lookup (lookup.wgsl), the cost of a texture fetch.
//!
//! Cost: the bake is texels × points × (one ray per punctual light, `light_samples` per area
//! light), once; the frame is one pass per light over the scene's triangles.

mod atlas;
mod bake;
pub mod cache;

pub use atlas::{Atlas, PADDING, atlas, check_fits, from_file};
pub use bake::{Baked, bake, coverage};

use crate::params::{ParamDesc, ParamKind, Params};
use crate::frame::{SurfacePass, surface_pipeline};
use crate::technique::{DebugAov, DebugImage, FrameContext, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use crate::Error;
use bytemuck::{Pod, Zeroable};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_trace::{ReferenceScene, ReferenceSettings};
use std::time::Instant;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "light_map",
    description: "Light maps: S_l baked per texel (over the file's TEXCOORD_1 or generated charts) by the reference's estimator, once per static scene; per frame one bilinear lookup",
    params: &[
        ParamDesc { key: "texels_per_metre", kind: ParamKind::Float { min: 0.1, max: 4096.0 }, default: "32", doc: "light-map texel density on every surface" },
        ParamDesc { key: "max_size", kind: ParamKind::Int { min: 64, max: crate::technique::MAX_TEXTURE_TEXELS as i64 }, default: "4096", doc: "the atlas's largest side in texels; a denser atlas is baked at the density that fits" },
        ParamDesc { key: "supersample", kind: ParamKind::Int { min: 1, max: 64 }, default: "4", doc: "surface points per texel (a √K × √K grid; rounded down to a square)" },
        ParamDesc { key: "light_samples", kind: ParamKind::Int { min: 1, max: 65536 }, default: "64", doc: "area lights: stratified emitter samples per point (the reference's light_samples)" },
        ParamDesc {
            key: "cache",
            kind: ParamKind::Text,
            default: "auto",
            doc: "where baked atlases are kept and found again, as EXR named by a hash of the scene, lights and bake parameters: auto (the user's cache folder, $XDG_CACHE_HOME/penumbra/light_map or ~/.cache/penumbra/light_map), off, or a folder",
        },
    ],
    rules: &[],
    debug_aovs: &[
        DebugAov {
            name: "light_map",
            doc: "the atlas itself, at its own size: `lightL` S_l per light, `charts` 1 on the texels along every chart's border (covered texels next to padding)",
        },
        DebugAov { name: "texel_density", doc: "light-map texels per screen pixel at each surface (1: one texel per pixel)" },
    ],
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "baked by the reference's estimator, which honours them (exact at the texels)",
        translucent: "baked by the reference's estimator, which multiplies 1 − alpha (exact at the texels)",
    },
    check_scene,
    applies,
    baseline: false,
    quick: &["texels_per_metre=8", "supersample=1", "light_samples=4"],
    shaders: || vec![("light_map/lookup", source())],
    construct: |params, setup| Ok(Box::new(LightMap::new(params, setup)?)),
};

/// Generated charts (one a triangle) must fit `max_size`: refused before anything is built.
/// Scenes whose every mesh brings TEXCOORD_1 are checked when their atlas is read.
fn check_scene(params: &Params, scene: &penumbra_scene::Scene) -> Result<(), String> {
    if !scene.meshes.is_empty() && scene.meshes.iter().all(|m| m.lightmap_uvs.is_some()) {
        return Ok(());
    }
    atlas::check_fits(scene.triangle_count(), params.int("max_size") as u32)
}

fn applies(key: &str, _: &Params, scene: &penumbra_scene::Scene) -> bool {
    key != "light_samples" || scene.lights.iter().any(|l| !l.is_punctual())
}


fn source() -> String {
    crate::shaders::screen_space_source(include_str!("lookup.wgsl"))
}

/// A triangle corner as lookup.wgsl's vs_map reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct MapVertex {
    ws_position: [f32; 3],
    uv: [f32; 2],
    plane: [f32; 4],
    mesh: u32,
}

/// `Lookup` in lookup.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuLookup {
    layer: u32,
    _pad: [u32; 3],
}

struct LightMap {
    pipeline: wgpu::RenderPipeline,
    density: wgpu::RenderPipeline,
    /// The `light_map` AOV: the atlas's size, S_l per light and the chart borders.
    atlas_image: (u32, u32, Vec<(String, Vec<f32>)>),
    vertices: wgpu::Buffer,
    vertex_count: u32,
    groups: Vec<wgpu::BindGroup>,
    setup_ms: Vec<(String, f64)>,
}

impl LightMap {
    fn new(params: &Params, setup: &FrameResources<'_>) -> Result<LightMap, Error> {
        let (gpu, scene) = (setup.gpu, setup.scene);
        let device = &gpu.device;
        let start = Instant::now();
        let (density, max_size) = (params.float("texels_per_metre") as f32, params.int("max_size") as u32);
        let atlas = match atlas::from_file(scene, density, max_size) {
            Some(atlas) => {
                log::info!("light_map: using the scene's own light-map coordinates (TEXCOORD_1)");
                atlas
            }
            None => atlas::atlas(scene, density, max_size).map_err(|e| Error::Invalid(format!("light_map: {e}")))?,
        };
        let charts_ms = start.elapsed().as_secs_f64() * 1e3;
        let start = Instant::now();
        let reference = ReferenceScene::new(scene)?;
        let supersample = params.int("supersample") as u32;
        let settings = ReferenceSettings { light_samples: params.int("light_samples") as u32, seed: setup.settings.seed };
        let key = cache::BakeKey {
            texels_per_metre: atlas.texels_per_metre,
            max_size: params.int("max_size") as u32,
            supersample,
            light_samples: settings.light_samples,
            seed: settings.seed,
            terminator: setup.settings.terminator,
        };
        let cache_path = match params.text("cache") {
            "off" => None,
            "auto" => cache::default_dir(),
            dir => Some(std::path::PathBuf::from(dir)),
        }
        .map(|dir| dir.join(cache::file_name(scene, &key)));
        let lights = scene.lights.len();
        let (baked, label) = match cache_path.as_deref().and_then(|p| cache::load(p, atlas.width, atlas.height, lights)) {
            Some(baked) => {
                log::info!("light_map: loaded the bake from {}", cache_path.as_deref().map_or(String::new(), |p| p.display().to_string()));
                (baked, "light_map/cache_load")
            }
            None => {
                let baked = bake::bake(&reference, &atlas, supersample, &settings, setup.settings.terminator, true)?;
                let ms = start.elapsed().as_secs_f64() * 1e3;
                log::info!(
                    "light_map: {} × {} atlas at {:.2} texels/m ({} texels covered), baked {} rays in {ms:.0} ms ({:.2} M rays/s), {:.1} MB",
                    atlas.width,
                    atlas.height,
                    atlas.texels_per_metre,
                    baked.covered,
                    baked.rays,
                    baked.rays as f64 / ms / 1e3,
                    (atlas.width as f64 * atlas.height as f64 * lights.max(1) as f64 * 4.0) / 1e6
                );
                if let Some(path) = &cache_path {
                    cache::store(path, &baked);
                }
                (baked, "light_map/bake")
            }
        };
        let bake_ms = start.elapsed().as_secs_f64() * 1e3;

        let layers = scene.lights.len().max(1) as u32;
        let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
        let texture = penumbra_gpu::texture_2d(device, "light_map: atlas", [atlas.width, atlas.height], layers, crate::frame::VISIBILITY_FORMAT, usage);
        for (l, s) in baked.visibility.iter().enumerate() {
            gpu.queue.write_texture(
                wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: 0, origin: wgpu::Origin3d { x: 0, y: 0, z: l as u32 }, aspect: wgpu::TextureAspect::All },
                bytemuck::cast_slice(s),
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * atlas.width), rows_per_image: Some(atlas.height) },
                wgpu::Extent3d { width: atlas.width, height: atlas.height, depth_or_array_layers: 1 },
            );
        }
        let view = texture.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });

        let mut corners = Vec::new();
        for (m, mesh) in scene.meshes.iter().enumerate() {
            if atlas.unbaked[m] {
                continue;
            }
            for (t, tri) in mesh.triangles.iter().enumerate() {
                let v = tri.map(|i| mesh.ws_positions[i as usize].as_dvec3());
                let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
                let plane = [n.x as f32, n.y as f32, n.z as f32, -n.dot(v[0]) as f32];
                for k in 0..3 {
                    let uv = atlas.uvs[m][t][k];
                    corners.push(MapVertex { ws_position: v[k].as_vec3().to_array(), uv: uv.to_array(), plane, mesh: m as u32 });
                }
            }
        }
        let vertices = penumbra_gpu::buffer_init(device, "light_map: corners", &corners, wgpu::BufferUsages::VERTEX);
        let group_layout = layout::bind_group_layout(
            device,
            "light_map group 2",
            &[layout::float_texture(0, SCREEN, wgpu::TextureViewDimension::D2Array), layout::uniform(1, SCREEN)],
        );
        let groups = (0..scene.lights.len())
            .map(|l| {
                let uniform = penumbra_gpu::uniform_buffer(device, "light_map: lookup", &GpuLookup { layer: l as u32, _pad: [0; 3] });
                layout::bind_group(device, "light_map group 2", &group_layout, &[wgpu::BindingResource::TextureView(&view), uniform.as_entire_binding()])
            })
            .collect();
        let module = penumbra_gpu::shader_module(device, "light_map/lookup", &source());
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x2, 2 => Float32x4, 3 => Uint32];
        let buffers = [Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<MapVertex>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &attributes })];
        let pipeline = |fragment: &str| {
            let format = crate::frame::VISIBILITY_FORMAT;
            let pass = SurfacePass { label: "light_map lookup", module: &module, vertex: "vs_map", fragment, buffers: &buffers, topology: wgpu::PrimitiveTopology::TriangleList, format, technique_layout: &group_layout };
            surface_pipeline(setup, &pass)
        };
        let covered = coverage(&atlas);
        let (w, h) = (atlas.width as usize, atlas.height as usize);
        let border = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let open = |dx: i64, dy: i64| {
                    let (u, v) = (x as i64 + dx, y as i64 + dy);
                    !(0..w as i64).contains(&u) || !(0..h as i64).contains(&v) || !covered[v as usize * w + u as usize]
                };
                (covered[i] && (open(1, 0) || open(-1, 0) || open(0, 1) || open(0, -1))) as u8 as f32
            })
            .collect();
        let mut atlas_channels: Vec<(String, Vec<f32>)> = baked.visibility.iter().enumerate().map(|(l, s)| (format!("light{l}"), s.clone())).collect();
        atlas_channels.push(("charts".to_string(), border));
        let setup_ms = vec![("light_map/charts".to_string(), charts_ms), (label.to_string(), bake_ms)];
        Ok(LightMap {
            pipeline: pipeline("fs_map"),
            density: pipeline("fs_density"),
            atlas_image: (atlas.width, atlas.height, atlas_channels),
            vertex_count: corners.len() as u32,
            vertices,
            groups,
            setup_ms,
        })
    }
}

impl LightMap {
    /// One pass drawing every triangle into `target` cleared to `clear`.
    fn draw(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources<'_>, target: &wgpu::TextureView, clear: wgpu::Color, pipeline: &wgpu::RenderPipeline, light: usize, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let mut pass = penumbra_gpu::color_pass(encoder, "light_map lookup", target, clear, stamps);
        if self.vertex_count == 0 || self.groups.is_empty() {
            return;
        }
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &frame.bindings.frame_group, &[]);
        pass.set_bind_group(2, &self.groups[light], &[]);
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.draw(0..self.vertex_count, 0..1);
    }
}

impl Technique for LightMap {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let frame = ctx.frame;
        let target = &frame.targets.visibility_layers[light_index];
        ctx.profiler.gpu_pass(frame.gpu, &format!("light_map/lookup/light{light_index}"), |encoder, stamps| {
            self.draw(encoder, &frame, target, wgpu::Color::WHITE, &self.pipeline, light_index, stamps);
        })?;
        Ok(())
    }

    fn render_debug_aovs(&mut self, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        let mut images = Vec::new();
        if names.contains(&"light_map") {
            let (w, h, channels) = &self.atlas_image;
            images.push(DebugImage { name: "light_map", channels: channels.clone(), size: Some((*w, *h)) });
        }
        if names.contains(&"texel_density") {
            let frame = ctx.frame;
            let (gpu, targets) = (frame.gpu, frame.targets);
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
            let texture = penumbra_gpu::texture_2d(&gpu.device, "light_map: density", [targets.width, targets.height], 1, crate::frame::VISIBILITY_FORMAT, usage);
            let view = texture.create_view(&Default::default());
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            self.draw(&mut encoder, &frame, &view, wgpu::Color::BLACK, &self.density, 0, None);
            gpu.queue.submit([encoder.finish()]);
            let density = penumbra_gpu::read_f32_layer(gpu, &texture, 0, 1)?;
            images.push(DebugImage { name: "texel_density", channels: vec![("density".to_string(), density)], size: None });
        }
        Ok(images)
    }

    fn setup_timings(&self) -> Vec<(String, f64)> {
        self.setup_ms.clone()
    }
}
