//! Technique `area_subdivision` (Atherton, Weiler & Greenberg 78): exact shadows as polygons
//! in object space. Once per scene and light, when the technique is built, every triangle of
//! the scene is split into the parts the light reaches and the parts it does not
//! (subdivide.rs, f64, polygon booleans by i_overlay); per frame, the shadowed parts are drawn
//! from the camera onto their receivers (polygons.wgsl), so the frame costs about what `none`
//! does and the shadow's edge is the true edge at any zoom. Area lights are taken as a point
//! at their centre, as in shadow_volume: hard shadows.
//!
//! Cost: the subdivision is O(receivers × candidates): each receiver's candidates are the
//! triangles whose bounds overlap the region between it and the light (a BVH query), so a
//! small receiver far from everything costs a query; the frame is one pass per light drawing
//! the shadowed triangles.

mod subdivide;

pub use subdivide::{Coverage, Receiver, Setup, Source, subdivide};

use crate::frame::{SurfacePass, surface_pipeline};
use crate::technique::{DebugAov, DebugImage, FrameContext, FrameResources, Technique, TechniqueDesc};
use crate::{Error, cancel};
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_trace::{PrimRef, ReferenceScene};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "area_subdivision",
    description: "Exact object-space shadows as polygons (Atherton, Weiler & Greenberg 78): every triangle split into lit and shadowed polygons per light, once; area lights as a point at their centre",
    params: &[],
    rules: &[],
    debug_aovs: &[DebugAov {
        name: "shadow_polygons",
        doc: "per light: `lightL.outline` 1 on the outlines of the shadowed polygons, `lightL.shadowed` 1 on the shadowed polygons (before the frame's facing term)",
    }],
    frame_inputs: &[],
    check_scene: crate::technique::any_scene,
    applies: crate::technique::always_applies,
    baseline: false,
    shaders: || vec![("area_subdivision/polygons", source())],
    construct: |_, setup| Ok(Box::new(AreaSubdivision::new(setup)?)),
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

/// Every receiver of the scene under one light, in parallel, with a progress bar and Ctrl-C.
/// A receiver whose booleans fail is lit, counted and named. `closed`: [`closed_windings`].
pub fn subdivide_light(reference: &ReferenceScene<'_>, light: usize, closed: &[i8]) -> Result<(Vec<Receiver>, Stats), Error> {
    let scene = reference.scene;
    let l = &scene.lights[light];
    let point = l.ws_hard_shadow_point(scene);
    let source = if point.w == 0.0 { Source::Directional(point.truncate().as_dvec3().normalize()) } else { Source::Point(point.truncate().as_dvec3()) };
    let setup = Setup { bvh: &reference.bvh, offset: reference.offset(), source, skip_mesh: l.emitter_mesh().map(|m| m as u32), closed };
    let receivers: Vec<(PrimRef, [Vec3; 3])> = (scene.meshes.iter().enumerate())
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
                Receiver { prim, triangle: tri.map(|v| v.as_dvec3()), ws_normal: DVec3::ZERO, coverage: Coverage::Lit }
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
}

fn upload(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, receivers: &[Receiver], area_light: bool) -> LightPolygons {
    let mut gpu_receivers = Vec::new();
    let mut shadow = Vec::new();
    let mut outline = Vec::new();
    let vertex = |p: DVec3, receiver: u32| GpuPolygonVertex { ws_position: p.as_vec3().to_array(), receiver };
    for r in receivers {
        let (triangles, edges): (&[[DVec3; 3]], &[[DVec3; 2]]) = match &r.coverage {
            Coverage::Lit => continue,
            Coverage::Shadowed => (std::slice::from_ref(&r.triangle), &[]),
            Coverage::Split { shadowed, outline, .. } => (shadowed, outline),
        };
        let id = gpu_receivers.len() as u32;
        let n = r.ws_normal;
        gpu_receivers.push(GpuReceiver { plane: [n.x as f32, n.y as f32, n.z as f32, -n.dot(r.triangle[0]) as f32], mesh: r.prim.mesh, area_light: area_light as u32, _pad: [0; 2] });
        shadow.extend(triangles.iter().flatten().map(|&p| vertex(p, id)));
        outline.extend(edges.iter().flatten().map(|&p| vertex(p, id)));
    }
    let usage = wgpu::BufferUsages::VERTEX;
    let receivers_buffer = penumbra_gpu::buffer_init(device, "area_subdivision: receivers", &gpu_receivers, wgpu::BufferUsages::STORAGE);
    LightPolygons {
        group: layout::bind_group(device, "area_subdivision group 2", layout, &[receivers_buffer.as_entire_binding()]),
        shadow_vertices: shadow.len() as u32,
        shadow: penumbra_gpu::buffer_init(device, "area_subdivision: shadow polygons", &shadow, usage),
        outline_vertices: outline.len() as u32,
        outline: penumbra_gpu::buffer_init(device, "area_subdivision: outlines", &outline, usage),
    }
}

struct AreaSubdivision {
    lights: Vec<LightPolygons>,
    /// Shadow polygons into S_l; marks (1 on what is drawn) for the debug AOV, as triangles and lines.
    shadow: wgpu::RenderPipeline,
    mark_triangles: wgpu::RenderPipeline,
    mark_lines: wgpu::RenderPipeline,
    setup_ms: Vec<(String, f64)>,
}

impl AreaSubdivision {
    fn new(setup: &FrameResources<'_>) -> Result<AreaSubdivision, Error> {
        let device = &setup.gpu.device;
        let start = Instant::now();
        let reference = ReferenceScene::new(setup.scene)?;
        let mut setup_ms = vec![("area_subdivision/bvh_build".to_string(), start.elapsed().as_secs_f64() * 1e3)];
        let closed = closed_windings(setup.scene);
        let layout = layout::bind_group_layout(device, "area_subdivision group 2", &[layout::storage(0, SCREEN)]);
        let mut lights = Vec::new();
        for (l, light) in setup.scene.lights.iter().enumerate() {
            if light.emitter_mesh().is_some() {
                log::warn!("area_subdivision: area light '{}' is taken as a point at its centre (hard shadows)", light.name);
            }
            let start = Instant::now();
            let (receivers, stats) = subdivide_light(&reference, l, &closed)?;
            let ms = start.elapsed().as_secs_f64() * 1e3;
            log::info!(
                "area_subdivision: light {l}: {} receivers ({} lit, {} shadowed, {} split into {} polygons, {} failed), {} shadow triangles, {ms:.0} ms",
                stats.receivers,
                stats.lit,
                stats.shadowed,
                stats.split,
                stats.polygons,
                stats.failed,
                stats.shadow_triangles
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
        let pipeline = |label: &str, fragment: &str, topology: wgpu::PrimitiveTopology| {
            let format = crate::frame::VISIBILITY_FORMAT;
            surface_pipeline(setup, &SurfacePass { label, module: &module, vertex: "vs_polygon", fragment, buffers: &buffers, topology, format, technique_layout: &layout })
        };
        use wgpu::PrimitiveTopology::{LineList, TriangleList};
        Ok(AreaSubdivision {
            lights,
            shadow: pipeline("area_subdivision shadow", "fs_shadow", TriangleList),
            mark_triangles: pipeline("area_subdivision mark", "fs_mark", TriangleList),
            mark_lines: pipeline("area_subdivision outline", "fs_mark", LineList),
            setup_ms,
        })
    }

    /// One pass into `target` cleared to `clear`, drawing `buffer`'s `count` vertices.
    fn draw(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources<'_>, target: &wgpu::TextureView, clear: wgpu::Color, pipeline: &wgpu::RenderPipeline, light: &LightPolygons, lines: bool, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let mut pass = penumbra_gpu::color_pass(encoder, "area_subdivision", target, clear, stamps);
        let (buffer, count) = if lines { (&light.outline, light.outline_vertices) } else { (&light.shadow, light.shadow_vertices) };
        if count == 0 {
            return;
        }
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &frame.bindings.frame_group, &[]);
        pass.set_bind_group(2, &light.group, &[]);
        pass.set_vertex_buffer(0, buffer.slice(..));
        pass.draw(0..count, 0..1);
    }
}

impl Technique for AreaSubdivision {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let frame = ctx.frame;
        let target = &frame.targets.visibility_layers[light_index];
        let light = &self.lights[light_index];
        ctx.profiler.gpu_pass(frame.gpu, &format!("area_subdivision/polygons/light{light_index}"), |encoder, stamps| {
            self.draw(encoder, &frame, target, wgpu::Color::WHITE, &self.shadow, light, false, stamps);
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
            for (channel, pipeline, lines) in [("outline", &self.mark_lines, true), ("shadowed", &self.mark_triangles, false)] {
                let mut encoder = gpu.device.create_command_encoder(&Default::default());
                self.draw(&mut encoder, &frame, &view, wgpu::Color::BLACK, pipeline, light, lines, None);
                gpu.queue.submit([encoder.finish()]);
                channels.push((format!("light{l}.{channel}"), penumbra_gpu::read_f32_layer(gpu, &texture, 0, 1)?));
            }
        }
        Ok(vec![DebugImage { name: "shadow_polygons", channels, size: None }])
    }
}


/// The scene with every mesh split by light `light`'s shadow (`penumbra scene export
/// --shadows`): each mesh becomes `<name> lit` and `<name> shadowed` (empty parts left out; the
/// shadowed part in a copy of its material at a quarter of the albedo, so any glTF viewer shows
/// the exact shadow geometry), normals interpolated from the triangle each part lies on. An
/// area light's emitter mesh stays whole, so the light keeps its mesh. CPU only.
pub fn shadow_scene(scene: &penumbra_scene::Scene, light: usize) -> Result<penumbra_scene::Scene, Error> {
    use penumbra_scene::{LightKind, Material, Mesh};
    if light >= scene.lights.len() {
        return Err(Error::Invalid(format!("light {light} of a scene with {} lights", scene.lights.len())));
    }
    let reference = ReferenceScene::new(scene)?;
    let (receivers, stats) = subdivide_light(&reference, light, &closed_windings(scene))?;
    log::info!("area_subdivision: {} receivers split into {} polygons ({} failed)", stats.split, stats.polygons, stats.failed);
    // Per mesh, its lit and shadowed triangles (world positions with their normals).
    let mut parts: Vec<[Vec<[(DVec3, DVec3); 3]>; 2]> = vec![[Vec::new(), Vec::new()]; scene.meshes.len()];
    let mesh_extent: Vec<f32> = (scene.meshes.iter())
        .map(|m| {
            let (lo, hi) = m.ws_positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            (hi - lo).length_squared()
        })
        .collect();
    for r in &receivers {
        let mesh = &scene.meshes[r.prim.mesh as usize];
        let corners = mesh.triangles[r.prim.triangle as usize];
        let normals = corners.map(|i| mesh.ws_normals[i as usize].as_dvec3());
        let [a, b, c] = r.triangle;
        let cross = (b - a).cross(c - a);
        let normal_at = |p: DVec3| {
            // Barycentrics of p in (a, b, c) from sub-triangle areas.
            let area = cross.length_squared();
            if area == 0.0 {
                return normals[0];
            }
            let wb = (p - a).cross(c - a).dot(cross) / area;
            let wc = (b - a).cross(p - a).dot(cross) / area;
            (normals[0] * (1.0 - wb - wc) + normals[1] * wb + normals[2] * wc).normalize_or_zero()
        };
        let with_normals = |t: &[DVec3; 3]| t.map(|p| (p, normal_at(p)));
        let (lit, shadowed): (Vec<[DVec3; 3]>, Vec<[DVec3; 3]>) = match &r.coverage {
            Coverage::Lit => (vec![r.triangle], Vec::new()),
            Coverage::Shadowed => (Vec::new(), vec![r.triangle]),
            Coverage::Split { lit, shadowed, .. } => (lit.clone(), shadowed.clone()),
        };
        // Keep the receiver's winding, so the parts face where it faced.
        let wind = |t: [DVec3; 3]| if (t[1] - t[0]).cross(t[2] - t[0]).dot(cross) < 0.0 { [t[0], t[2], t[1]] } else { t };
        // The triangulation's slivers (collinear points it keeps) have next to no area: drop
        // them as validation would (its threshold against the whole mesh's size).
        let min_double_area = penumbra_scene::validate::DEGENERATE_AREA_FRACTION * mesh_extent[r.prim.mesh as usize];
        let has_area = |t: &[DVec3; 3]| {
            let [p, q, r] = t.map(|v| v.as_vec3());
            (q - p).cross(r - p).length() > min_double_area
        };
        let (lit, shadowed): (Vec<_>, Vec<_>) = (lit.into_iter().filter(has_area).collect(), shadowed.into_iter().filter(has_area).collect());
        let slot = &mut parts[r.prim.mesh as usize];
        slot[0].extend(lit.into_iter().map(wind).map(|t| with_normals(&t)));
        slot[1].extend(shadowed.into_iter().map(wind).map(|t| with_normals(&t)));
    }
    let emitters: Vec<usize> = scene.lights.iter().filter_map(|l| l.emitter_mesh()).collect();
    let mut out = penumbra_scene::Scene { meshes: Vec::new(), materials: scene.materials.clone(), ..scene.clone() };
    let mut shadowed_material = vec![None; scene.materials.len()];
    let mut new_index = vec![0; scene.meshes.len()];
    for (m, mesh) in scene.meshes.iter().enumerate() {
        if emitters.contains(&m) {
            new_index[m] = out.meshes.len();
            out.meshes.push(mesh.clone());
            continue;
        }
        for (part, triangles) in parts[m].iter().enumerate() {
            if triangles.is_empty() {
                continue;
            }
            let material = if part == 0 {
                mesh.material
            } else {
                *shadowed_material[mesh.material].get_or_insert_with(|| {
                    let base = &scene.materials[mesh.material];
                    out.materials.push(Material { name: format!("{} (shadowed)", base.name), base_color: base.base_color * 0.25, ..base.clone() });
                    out.materials.len() - 1
                })
            };
            let ws_positions = triangles.iter().flatten().map(|(p, _)| p.as_vec3()).collect();
            let ws_normals = triangles.iter().flatten().map(|(_, n)| n.as_vec3()).collect();
            let indices = (0..triangles.len() as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
            let name = format!("{} {}", mesh.name, if part == 0 { "lit" } else { "shadowed" });
            out.meshes.push(Mesh { name, ws_positions, ws_normals, uvs: None, lightmap_uvs: None, triangles: indices, material });
        }
    }
    for l in &mut out.lights {
        if let LightKind::Area(area) = &mut l.kind {
            area.mesh = new_index[area.mesh];
        }
    }
    Ok(penumbra_scene::validate::validate(out)?)
}
