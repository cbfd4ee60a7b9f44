//! Technique `area_subdivision` (Atherton, Weiler & Greenberg 78): exact shadows as polygons
//! in object space. Once per scene and light, when the technique is built, every triangle of
//! the scene is split into the parts the light reaches and the parts it does not
//! (subdivide.rs, f64, polygon booleans by i_overlay); per frame, the shadowed parts are drawn
//! from the camera onto their receivers (polygons.wgsl), so the frame costs about what `none`
//! does and the shadow's edge is the true edge at any zoom. Area lights are taken as a point
//! at their centre, as in shadow_volume: hard shadows.
//!
//! Materials ([`Casters`]): a cut-out casts the polygons of its solid texels
//! (`crate::alpha_casters`, the polygons shadow_volume casts), so its shadow is as exact as an
//! opaque one's; a translucent caster's shadow polygons are drawn with its transmittance and
//! multiplied into S_l (blending), so overlapping translucent shadows multiply, the reference's
//! answer for uniform alpha. A translucent texture whose alpha varies casts its mean
//! transmittance, with a warning. Cut-out receivers need nothing: the G-buffer holds only their
//! solid texels, and the polygons are drawn where it does.
//!
//! Cost: the subdivision is O(receivers × candidates): each receiver's candidates are the
//! triangles whose bounds overlap the region between it and the light (a BVH query), so a
//! small receiver far from everything costs a query; the frame is one pass per light drawing
//! the shadowed triangles.

mod export;
mod subdivide;

pub use export::shadow_scene;
pub use subdivide::{Coverage, Receiver, Setup, Source, subdivide};

use crate::alpha_casters::{self, Abilities, Cast};
use crate::frame::{SurfacePass, surface_pipeline, surface_pipeline_blended};
use crate::technique::{DebugAov, DebugImage, FrameContext, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use crate::{Error, cancel};
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_trace::offset::RayOffset;
use penumbra_trace::{Bvh, PrimRef};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "area_subdivision",
    description: "Exact object-space shadows as polygons (Atherton, Weiler & Greenberg 78): every triangle split into lit and shadowed polygons per light, once; area lights as a point at their centre",
    params: &[crate::alpha_casters::CUTOUT_TRIANGLES],
    rules: &[],
    debug_aovs: &[DebugAov {
        name: "shadow_polygons",
        doc: "per light: `lightL.outline` 1 on the outlines of the shadowed polygons, `lightL.shadowed` 1 on the shadowed polygons (before the frame's facing term)",
    }],
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "shadow polygons of their solid texels (cutout_triangles caps them; past it opaque, warned)",
        translucent: "shadow polygons drawn with their transmittance and multiplied; a textured pane casts its mean (warned)",
    },
    check_scene: crate::technique::any_scene,
    applies: |_, _, scene| crate::alpha_casters::has_cutouts(scene),
    baseline: false,
    quick: &[],
    shaders: || vec![("area_subdivision/polygons", source())],
    construct: |params, setup| Ok(Box::new(AreaSubdivision::new(setup, params.int("cutout_triangles") as usize)?)),
};


fn source() -> String {
    crate::shaders::screen_space_source(include_str!("polygons.wgsl"))
}

/// `Receiver` in polygons.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuReceiver {
    plane: [f32; 4],
    mesh: u32,
    area_light: u32,
    _pad: [u32; 2],
}

/// A polygon vertex: world position and the receiver it lies on.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuPolygonVertex {
    ws_position: [f32; 3],
    receiver: u32,
}

/// A translucent shadow polygon's vertex: the same, and its caster's transmittance.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuTranslucentVertex {
    ws_position: [f32; 3],
    receiver: u32,
    transmittance: f32,
}

/// What the subdivision of one light found, for logs, reports and the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub receivers: usize,
    pub lit: usize,
    pub shadowed: usize,
    pub split: usize,
    /// Lit and shadowed polygons of the split receivers (i_overlay's shapes).
    pub polygons: usize,
    /// Triangles drawn per frame.
    pub shadow_triangles: usize,
    /// Translucent shadow triangles drawn per frame (multiplied into S_l).
    pub translucent_triangles: usize,
    /// Receivers whose polygons failed to build (drawn lit, named in a warning).
    pub failed: usize,
}

/// Per mesh, [`Setup::closed`]: the winding of a closed manifold (the sign of its volume), else 0.
pub fn closed_windings(scene: &penumbra_scene::Scene) -> Vec<i8> {
    scene
        .meshes
        .par_iter()
        .map(|mesh| {
            if !crate::shadow_volume::adjacency::CasterMesh::new(&mesh.ws_positions, &mesh.triangles).is_closed_manifold() {
                return 0;
            }
            let volume: f64 = (mesh.triangles.iter())
                .map(|t| {
                    let [a, b, c] = t.map(|i| mesh.ws_positions[i as usize].as_dvec3());
                    a.dot(b.cross(c))
                })
                .sum();
            if volume > 0.0 { 1 } else if volume < 0.0 { -1 } else { 0 }
        })
        .collect()
}

/// What casts shadows: every triangle whose material blocks light, cut-outs as the polygons of
/// their solid texels (each a PrimRef of the triangle it lies on), in a BVH of their own; each
/// mesh's transmittance and closed winding (`Setup`); and which meshes receive.
pub struct Casters {
    pub bvh: Bvh,
    /// The reference's ray offsets, from the bounds of the whole scene as its BVH has them.
    pub offset: RayOffset,
    pub transmittance: Vec<f32>,
    pub closed: Vec<i8>,
    /// Per mesh: some G-buffer shows it (every material but an invisible one: a translucent
    /// surface is the G-buffer of the frame's translucent layers, frame/translucent.rs).
    pub receives: Vec<bool>,
    /// Wall-clock milliseconds the cut-outs' polygons took, when the scene has cut-outs.
    pub cutout_ms: Option<f64>,
}

impl Casters {
    /// `blending`: translucent shadows can be multiplied into S_l (else they cast opaque, with
    /// a warning); `budget`: `cutout_triangles`.
    pub fn new(scene: &penumbra_scene::Scene, blending: bool, budget: usize) -> Result<Casters, Error> {
        let mut casts = alpha_casters::mesh_casts(scene, "area_subdivision", Abilities { textured_translucency: false, blending });
        let start = Instant::now();
        let solids = alpha_casters::cut_out(scene, "area_subdivision", &mut casts, budget);
        let cutout_ms = solids.iter().any(Option::is_some).then(|| start.elapsed().as_secs_f64() * 1e3);
        let (mut triangles, mut refs) = (Vec::new(), Vec::new());
        let mut ws_max_abs = 0.0f32;
        for (m, mesh) in scene.meshes.iter().enumerate() {
            let finite = |v: &[Vec3; 3]| v.iter().all(|p| p.is_finite());
            let corners = |positions: &[Vec3], t: &[u32; 3]| t.map(|i| positions[i as usize]);
            mesh.triangles.iter().map(|t| corners(&mesh.ws_positions, t)).filter(finite).flatten().for_each(|p| ws_max_abs = ws_max_abs.max(p.abs().max_element()));
            if casts[m] == Cast::Nothing {
                continue;
            }
            let (positions, tris, sources): (&[Vec3], &[[u32; 3]], Option<&[u32]>) = match &solids[m] {
                Some(solid) => (&solid.ws_positions, &solid.triangles, Some(&solid.source_triangles)),
                None => (&mesh.ws_positions, &mesh.triangles, None),
            };
            for (k, t) in tris.iter().enumerate() {
                let v = corners(positions, t);
                if finite(&v) {
                    triangles.push(v);
                    refs.push(PrimRef { mesh: m as u32, triangle: sources.map_or(k as u32, |s| s[k]) });
                }
            }
        }
        let transmittance: Vec<f32> = casts.iter().map(|c| if let Cast::Translucent(t) = c { *t } else { 0.0 }).collect();
        // A cut-out's polygons are an open sheet, and every face of a translucent mesh counts.
        let closed = closed_windings(scene).into_iter().zip(&casts).map(|(w, c)| if *c == Cast::Opaque { w } else { 0 }).collect();
        let receives = scene.meshes.iter().map(|m| scene.materials[m.material].coverage(&scene.images) != penumbra_scene::Coverage::Invisible).collect();
        Ok(Casters { bvh: Bvh::from_triangles(triangles, refs)?, offset: RayOffset::new(ws_max_abs), transmittance, closed, receives, cutout_ms })
    }
}

/// Every receiver of the scene under one light, in parallel, with a progress bar and Ctrl-C.
/// A receiver whose booleans fail is lit, counted and named.
pub fn subdivide_light(scene: &penumbra_scene::Scene, casters: &Casters, light: usize) -> Result<(Vec<Receiver>, Stats), Error> {
    let l = &scene.lights[light];
    let point = l.ws_hard_shadow_point(scene);
    let source = if point.w == 0.0 { Source::Directional(point.truncate().as_dvec3().normalize()) } else { Source::Point(point.truncate().as_dvec3()) };
    let skip_mesh = l.emitter_mesh().map(|m| m as u32);
    let setup = Setup { bvh: &casters.bvh, offset: &casters.offset, source, skip_mesh, closed: &casters.closed, transmittance: &casters.transmittance };
    let receivers: Vec<(PrimRef, [Vec3; 3])> = (scene.meshes.iter().enumerate())
        .filter(|(m, _)| casters.receives[*m])
        .flat_map(|(m, mesh)| {
            mesh.triangles.iter().enumerate().map(move |(t, tri)| (PrimRef { mesh: m as u32, triangle: t as u32 }, tri.map(|i| mesh.ws_positions[i as usize])))
        })
        .filter(|(_, v)| v.iter().all(|p| p.is_finite()))
        .collect();
    let what = format!("area_subdivision (light {light})");
    let (bar, progress) = crate::reference::progress_bar(receivers.len(), &what);
    let done = AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    let results: Vec<Option<Receiver>> = receivers
        .par_iter()
        .with_min_len(64)
        .map(|&(prim, tri)| {
            if cancel::flag().load(Ordering::Relaxed) {
                return None;
            }
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| subdivide(&setup, prim, tri)));
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            if finished % 1024 == 0 {
                progress(penumbra_trace::Progress { done: finished, total: receivers.len() });
            }
            Some(out.unwrap_or_else(|_| {
                failures.lock().expect("no panics while held").push(prim);
                Receiver { prim, triangle: tri.map(|v| v.as_dvec3()), ws_normal: DVec3::ZERO, coverage: Coverage::Lit, translucent: Vec::new() }
            }))
        })
        .collect();
    bar.finish_and_clear();
    if cancel::flag().load(Ordering::Relaxed) {
        return Err(penumbra_trace::TraceError::Cancelled.into());
    }
    let results: Vec<Receiver> = results.into_iter().flatten().collect();
    let failed = failures.into_inner().expect("no panics while held");
    if !failed.is_empty() {
        let mut names: Vec<&str> = failed.iter().map(|p| scene.meshes[p.mesh as usize].name.as_str()).collect();
        names.dedup();
        log::warn!("area_subdivision: the polygons of {} receiver triangles failed to build (drawn lit), on: {}", failed.len(), names.join(", "));
    }
    let mut stats = Stats { receivers: results.len(), failed: failed.len(), ..Default::default() };
    for r in &results {
        stats.translucent_triangles += r.translucent.len();
        match &r.coverage {
            Coverage::Lit => stats.lit += 1,
            Coverage::Shadowed => {
                stats.shadowed += 1;
                stats.shadow_triangles += 1;
            }
            Coverage::Split { shadowed, polygons, .. } => {
                stats.split += 1;
                stats.polygons += polygons;
                stats.shadow_triangles += shadowed.len();
            }
        }
    }
    Ok((results, stats))
}

/// One light's polygons on the device.
struct LightPolygons {
    group: wgpu::BindGroup,
    shadow: wgpu::Buffer,
    shadow_vertices: u32,
    outline: wgpu::Buffer,
    outline_vertices: u32,
    translucent: wgpu::Buffer,
    translucent_vertices: u32,
}

fn upload(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, receivers: &[Receiver], area_light: bool) -> LightPolygons {
    let mut gpu_receivers = Vec::new();
    let (mut shadow, mut outline, mut translucent) = (Vec::new(), Vec::new(), Vec::new());
    let vertex = |p: DVec3, receiver: u32| GpuPolygonVertex { ws_position: p.as_vec3().to_array(), receiver };
    for r in receivers {
        let (triangles, edges): (&[[DVec3; 3]], &[[DVec3; 2]]) = match &r.coverage {
            Coverage::Lit => (&[], &[]),
            Coverage::Shadowed => (std::slice::from_ref(&r.triangle), &[]),
            Coverage::Split { shadowed, outline, .. } => (shadowed, outline),
        };
        if triangles.is_empty() && r.translucent.is_empty() {
            continue;
        }
        let id = gpu_receivers.len() as u32;
        let n = r.ws_normal;
        gpu_receivers.push(GpuReceiver { plane: [n.x as f32, n.y as f32, n.z as f32, -n.dot(r.triangle[0]) as f32], mesh: r.prim.mesh, area_light: area_light as u32, _pad: [0; 2] });
        shadow.extend(triangles.iter().flatten().map(|&p| vertex(p, id)));
        outline.extend(edges.iter().flatten().map(|&p| vertex(p, id)));
        let translucent_vertex = |p: &DVec3, transmittance: f32| GpuTranslucentVertex { ws_position: p.as_vec3().to_array(), receiver: id, transmittance };
        translucent.extend(r.translucent.iter().flat_map(|(t, f)| t.iter().map(move |p| translucent_vertex(p, *f))));
    }
    let usage = wgpu::BufferUsages::VERTEX;
    let receivers_buffer = penumbra_gpu::buffer_init(device, "area_subdivision: receivers", &gpu_receivers, wgpu::BufferUsages::STORAGE);
    LightPolygons {
        group: layout::bind_group(device, "area_subdivision group 2", layout, &[receivers_buffer.as_entire_binding()]),
        shadow_vertices: shadow.len() as u32,
        shadow: penumbra_gpu::buffer_init(device, "area_subdivision: shadow polygons", &shadow, usage),
        outline_vertices: outline.len() as u32,
        outline: penumbra_gpu::buffer_init(device, "area_subdivision: outlines", &outline, usage),
        translucent_vertices: translucent.len() as u32,
        translucent: penumbra_gpu::buffer_init(device, "area_subdivision: translucent shadow polygons", &translucent, usage),
    }
}

/// What one pass draws of a light's polygons.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Layer {
    Shadow,
    Outline,
    Translucent,
}

impl LightPolygons {
    fn layer(&self, layer: Layer) -> (&wgpu::Buffer, u32) {
        match layer {
            Layer::Shadow => (&self.shadow, self.shadow_vertices),
            Layer::Outline => (&self.outline, self.outline_vertices),
            Layer::Translucent => (&self.translucent, self.translucent_vertices),
        }
    }
}

struct AreaSubdivision {
    lights: Vec<LightPolygons>,
    /// Shadow polygons into S_l; marks (1 on what is drawn) for the debug AOV, as triangles and lines.
    shadow: wgpu::RenderPipeline,
    mark_triangles: wgpu::RenderPipeline,
    mark_lines: wgpu::RenderPipeline,
    /// Translucent shadow polygons multiplied into S_l; only where a light has some.
    translucent: Option<wgpu::RenderPipeline>,
    setup_ms: Vec<(String, f64)>,
}

impl AreaSubdivision {
    fn new(setup: &FrameResources<'_>, cutout_budget: usize) -> Result<AreaSubdivision, Error> {
        let device = &setup.gpu.device;
        let start = Instant::now();
        let casters = Casters::new(setup.scene, alpha_casters::can_multiply(setup.gpu), cutout_budget)?;
        let cutout_ms = casters.cutout_ms.unwrap_or(0.0);
        let mut setup_ms = vec![("area_subdivision/bvh_build".to_string(), start.elapsed().as_secs_f64() * 1e3 - cutout_ms)];
        if casters.cutout_ms.is_some() {
            setup_ms.push(("area_subdivision/cutouts".to_string(), cutout_ms));
        }
        let layout = layout::bind_group_layout(device, "area_subdivision group 2", &[layout::storage(0, SCREEN)]);
        let mut lights = Vec::new();
        for (l, light) in setup.scene.lights.iter().enumerate() {
            if light.emitter_mesh().is_some() {
                log::warn!("area_subdivision: area light '{}' is taken as a point at its centre (hard shadows)", light.name);
            }
            let start = Instant::now();
            let (receivers, stats) = subdivide_light(setup.scene, &casters, l)?;
            let ms = start.elapsed().as_secs_f64() * 1e3;
            log::info!(
                "area_subdivision: light {l}: {} receivers ({} lit, {} shadowed, {} split into {} polygons, {} failed), {} shadow triangles, {} translucent, {ms:.0} ms",
                stats.receivers,
                stats.lit,
                stats.shadowed,
                stats.split,
                stats.polygons,
                stats.failed,
                stats.shadow_triangles,
                stats.translucent_triangles
            );
            setup_ms.push((format!("area_subdivision/subdivide/light{l}"), ms));
            lights.push(upload(device, &layout, &receivers, light.emitter_mesh().is_some()));
        }
        let module = penumbra_gpu::shader_module(device, "area_subdivision/polygons", &source());
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<GpuPolygonVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        let format = crate::frame::VISIBILITY_FORMAT;
        let pipeline = |label: &str, fragment: &str, topology: wgpu::PrimitiveTopology| {
            surface_pipeline(setup, &SurfacePass { label, module: &module, vertex: "vs_polygon", fragment, buffers: &buffers, topology, format, technique_layout: &layout })
        };
        let translucent_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32, 2 => Float32];
        let translucent_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<GpuTranslucentVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &translucent_attributes,
        })];
        let translucent = lights.iter().any(|l| l.translucent_vertices > 0).then(|| {
            let (label, topology) = ("area_subdivision translucent", wgpu::PrimitiveTopology::TriangleList);
            let pass = SurfacePass { label, module: &module, vertex: "vs_translucent", fragment: "fs_translucent", buffers: &translucent_buffers, topology, format, technique_layout: &layout };
            surface_pipeline_blended(setup, &pass, Some(alpha_casters::MULTIPLY))
        });
        use wgpu::PrimitiveTopology::{LineList, TriangleList};
        Ok(AreaSubdivision {
            lights,
            shadow: pipeline("area_subdivision shadow", "fs_shadow", TriangleList),
            mark_triangles: pipeline("area_subdivision mark", "fs_mark", TriangleList),
            mark_lines: pipeline("area_subdivision outline", "fs_mark", LineList),
            translucent,
            setup_ms,
        })
    }

    /// One pass into `target` cleared to `clear`, drawing each of `layers` of `light` with its pipeline.
    #[allow(clippy::too_many_arguments)]
    fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources<'_>,
        target: &wgpu::TextureView,
        clear: wgpu::Color,
        light: &LightPolygons,
        layers: &[(&wgpu::RenderPipeline, Layer)],
        stamps: Option<penumbra_gpu::PassTimestamps<'_>>,
    ) {
        let mut pass = penumbra_gpu::color_pass(encoder, "area_subdivision", target, clear, stamps);
        pass.set_bind_group(0, &frame.bindings.frame_group, &[]);
        pass.set_bind_group(2, &light.group, &[]);
        for &(pipeline, layer) in layers {
            let (buffer, count) = light.layer(layer);
            if count > 0 {
                pass.set_pipeline(pipeline);
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..count, 0..1);
            }
        }
    }
}

impl Technique for AreaSubdivision {
    /// S_l cleared to 1, the opaque shadow polygons at 0, then the translucent ones multiplied in.
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let frame = ctx.frame;
        let target = &frame.targets.visibility_layers[light_index];
        let light = &self.lights[light_index];
        let mut layers = vec![(&self.shadow, Layer::Shadow)];
        layers.extend(self.translucent.as_ref().map(|t| (t, Layer::Translucent)));
        ctx.profiler.gpu_pass(frame.gpu, &format!("area_subdivision/polygons/light{light_index}"), |encoder, stamps| {
            self.draw(encoder, &frame, target, wgpu::Color::WHITE, light, &layers, stamps);
        })?;
        Ok(())
    }

    fn setup_timings(&self) -> Vec<(String, f64)> {
        self.setup_ms.clone()
    }

    fn render_debug_aovs(&mut self, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        if !names.contains(&"shadow_polygons") {
            return Ok(Vec::new());
        }
        let frame = ctx.frame;
        let (gpu, targets) = (frame.gpu, frame.targets);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let texture = penumbra_gpu::texture_2d(&gpu.device, "area_subdivision: debug", [targets.width, targets.height], 1, crate::frame::VISIBILITY_FORMAT, usage);
        let view = texture.create_view(&Default::default());
        let mut channels = Vec::new();
        for (l, light) in self.lights.iter().enumerate() {
            for (channel, pipeline, layer) in [("outline", &self.mark_lines, Layer::Outline), ("shadowed", &self.mark_triangles, Layer::Shadow)] {
                let mut encoder = gpu.device.create_command_encoder(&Default::default());
                self.draw(&mut encoder, &frame, &view, wgpu::Color::BLACK, light, &[(pipeline, layer)], None);
                gpu.queue.submit([encoder.finish()]);
                channels.push((format!("light{l}.{channel}"), penumbra_gpu::read_f32_layer(gpu, &texture, 0, 1)?));
            }
        }
        Ok(vec![DebugImage { name: "shadow_polygons", channels, size: None }])
    }
}
