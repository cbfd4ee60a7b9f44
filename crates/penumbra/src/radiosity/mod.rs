//! Technique `radiosity`: shadows from form factors, with the light the surfaces pass on
//! (Goral, Torrance, Greenberg & Battaile 84; Cohen, Chen, Wallace & Greenberg 88). The one
//! technique in penumbra whose radiance carries interreflected light; its truth is
//! `reference --set bounces=N`.
//!
//! When the technique is built:
//! 1. **Meshing** (mesh.rs): every surface split into patches (`patch_area`) and elements
//!    (`element_area`); vertices welded within each smooth surface.
//! 2. **Direct light** (solve.rs): every vertex's E_l and S_l by the reference's estimator.
//! 3. **Adaptive subdivision**: an element whose corners' S_l differ by more than `subdivide`
//!    (for any light) is split at its edges' midpoints (new vertices estimated in turn), up to
//!    `subdivision_levels` times and `max_elements` in all: shadow boundaries get small
//!    elements, evenly lit surfaces keep large ones. (Emitting patches' shadows are known only
//!    after the solve, so they are not refined.)
//! 4. **Progressive refinement** (solve.rs) with ray-cast (`form_factors=raycast`) or GPU
//!    hemicube (`hemicube`, hemicube.rs) form factors, until the unshot power is below
//!    `tolerance` of the first (Ctrl-C keeps the solution reached, displayed with its ambient
//!    term).
//!
//! Per frame the display triangles (elements, T-vertices closed) are drawn onto the frame's own
//! surfaces with their corners' values interpolated (display.wgsl): S_l per light (the direct
//! term's visibility ratio at each vertex: the light's contribution with visibility over the same
//! without), and the radiance emission + ρ (H + ambient), read back as the frame's radiance.

pub mod hemicube;
pub mod mesh;
pub mod solve;

use crate::params::{ParamDesc, ParamKind, Params, Rule, words};
use crate::frame::{SurfacePass, surface_pipeline};
use crate::technique::{DebugAov, DebugImage, FrameContext, FrameResources, MaterialHandling, ReplacedOutputs, Technique, TechniqueDesc};
use crate::Error;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use mesh::{Corner, RadiosityMesh, barycentric};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_scene::Scene;
use penumbra_scene::terminator::Terminator;
use penumbra_trace::{ReferenceScene, ReferenceSettings};
use solve::{Direct, FormFactors, RayCast, SolveSettings, Solution};
use std::time::Instant;

/// Where the form factors come from.
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub enum FormFactorMethod {
    /// Point-to-element with one shadow ray each, through penumbra-trace (Wallace et al. 89).
    Raycast,
    /// The scene rendered from each shooting patch onto a hemicube on the GPU (Cohen & Greenberg 85).
    Hemicube,
}

/// Elements the automatic `element_area` aims at: the scene's surface area over this.
const AUTO_ELEMENTS: f64 = 4096.0;
/// Elements per patch for the automatic `patch_area`.
const AUTO_ELEMENTS_PER_PATCH: f64 = 16.0;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "radiosity",
    description: "Radiosity (Cohen, Chen, Wallace & Greenberg 88): surfaces meshed into patches and elements, adaptively subdivided at shadow boundaries, form factors ray-cast (Wallace, Elmquist & Haines 89) or by GPU hemicube (Cohen & Greenberg 85), solved by progressive refinement; displays direct plus interreflected light",
    params: &[
        ParamDesc { key: "form_factors", kind: ParamKind::Choice(words::<FormFactorMethod>()), default: "raycast", doc: "raycast: point-to-element form factors with a shadow ray each; hemicube: the scene rendered from each shooting patch on the GPU" },
        ParamDesc { key: "hemicube", kind: ParamKind::Int { min: 8, max: 4096 }, default: "128", doc: "form_factors=hemicube: the hemicube's top face is N × N texels (N even)" },
        ParamDesc { key: "patch_area", kind: ParamKind::Float { min: 0.0, max: 1e12 }, default: "0", doc: "the largest shooting patch [m²]; 0: 16 elements' area" },
        ParamDesc { key: "element_area", kind: ParamKind::Float { min: 0.0, max: 1e12 }, default: "0", doc: "the largest receiving element before adaptive subdivision [m²]; 0: the scene's surface area / 4096" },
        ParamDesc { key: "max_elements", kind: ParamKind::Int { min: 1, max: 4_000_000 }, default: "65536", doc: "the most elements: the uniform meshing may not need more (an error says how many it needs), adaptive subdivision stops there" },
        ParamDesc { key: "subdivide", kind: ParamKind::Float { min: 0.0, max: 1.0 }, default: "0.25", doc: "split an element whose corners' S_l (any light's) differ by more than this: shadow boundaries; 0: no adaptive subdivision" },
        ParamDesc { key: "subdivision_levels", kind: ParamKind::Int { min: 0, max: 10 }, default: "3", doc: "adaptive splits below the uniform elements (each quarters an element)" },
        ParamDesc { key: "tolerance", kind: ParamKind::Float { min: 1e-9, max: 1.0 }, default: "0.001", doc: "stop shooting when the unshot power is this fraction of the first" },
        ParamDesc { key: "max_shots", kind: ParamKind::Int { min: 0, max: 100_000_000 }, default: "1000000", doc: "stop after this many shots (0: direct light only, the rest shown as the ambient term)" },
        ParamDesc { key: "ambient", kind: ParamKind::Bool, default: "true", doc: "display the ambient term for the light not yet shot (Cohen et al. 88)" },
        ParamDesc { key: "light_samples", kind: ParamKind::Int { min: 1, max: 65536 }, default: "64", doc: "area lights: stratified emitter samples per vertex for the direct term (the reference's light_samples)" },
    ],
    rules: &[Rule { keys: &["form_factors", "hemicube"], doc: "the hemicube's resolution is even", check: even_hemicube }],
    debug_aovs: &[DebugAov { name: "elements", doc: "`id` the element's index, `level` its adaptive splits, `edge` 1 on the elements' edges" }],
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "ray-cast form factors let light through the holes; form_factors=hemicube sees them opaque (warned)",
        translucent: "ray-cast form factors multiply by 1 − alpha; form_factors=hemicube sees panes opaque (warned)",
    },
    check_scene: crate::technique::any_scene,
    applies,
    baseline: false,
    quick: &["subdivision_levels=0", "tolerance=0.02", "light_samples=4"],
    shaders: || vec![("radiosity/display", display_source()), ("radiosity/hemicube", hemicube::source())],
    construct: |params, setup| Ok(Box::new(Radiosity::new(params, setup)?)),
};

fn even_hemicube(params: &Params) -> Result<(), String> {
    let n = params.int("hemicube");
    if n % 2 == 1 { Err(format!("hemicube={n} is odd: the side faces are half a face tall")) } else { Ok(()) }
}

/// A material's reflectance for interreflection, one value per mesh: the factor times the mean
/// over its texture's texels of their colour weighted by what of them reflects (all of an
/// opaque texel, α of a translucent one, a cut-out's solid texels), the mean of what the
/// reference's bounce paths reflect there (they pass a translucent surface with probability
/// 1 − α and a cut-out's holes always). Per mesh, not per element: a texture's detail is the
/// display's (the G-buffer's albedo), not the solution's.
fn reflectance(scene: &Scene, material: &penumbra_scene::Material) -> Vec3 {
    use penumbra_scene::{AlphaMode, texture::transmittance};
    let reflects = |alpha: f32| match material.alpha_mode {
        AlphaMode::Opaque => 1.0,
        mode => 1.0 - transmittance(mode, alpha, material.alpha_cutoff),
    };
    let Some(texture) = &material.base_color_texture else { return material.base_color * reflects(material.alpha) };
    let image = &scene.images[texture.image];
    let lut = penumbra_scene::texture::srgb_to_linear_table();
    let sum: glam::DVec3 = image
        .rgba8
        .chunks_exact(4)
        .map(|t| Vec3::new(lut[t[0] as usize], lut[t[1] as usize], lut[t[2] as usize]).as_dvec3() * reflects(material.alpha * t[3] as f32 / 255.0) as f64)
        .sum();
    material.base_color * (sum / (image.width as f64 * image.height as f64)).as_vec3()
}

fn applies(key: &str, params: &Params, scene: &Scene) -> bool {
    match key {
        "hemicube" => params.choice::<FormFactorMethod>("form_factors") == FormFactorMethod::Hemicube,
        "light_samples" => scene.lights.iter().any(|l| !l.is_punctual()),
        "subdivision_levels" => params.float("subdivide") > 0.0,
        _ => true,
    }
}

fn display_source() -> String {
    crate::shaders::screen_space_source(include_str!("display.wgsl"))
}

/// The sizes asked for, with the automatic ones resolved against `scene`.
fn sizes(params: &Params, scene: &Scene) -> (f64, f64) {
    let area: f64 = scene.meshes.iter().map(|m| penumbra_scene::shapes::surface_area(&m.ws_positions, &m.triangles) as f64).sum();
    let element = match params.float("element_area") {
        0.0 => area / AUTO_ELEMENTS,
        a => a,
    };
    let patch = match params.float("patch_area") {
        0.0 => element * AUTO_ELEMENTS_PER_PATCH,
        a => a,
    };
    (patch, element)
}

/// The meshed, subdivided and solved scene.
pub struct Solved {
    pub mesh: RadiosityMesh,
    pub solution: Solution,
    /// Wall-clock milliseconds by stage.
    pub timings: Vec<(String, f64)>,
}

/// Step 1 of the module's description: the scene meshed into patches and elements at the
/// parameters' sizes, refused before it is made when it needs more than `max_elements`.
pub fn mesh_scene(scene: &Scene, params: &Params) -> Result<RadiosityMesh, Error> {
    let (patch_area, element_area) = sizes(params, scene);
    let max_elements = params.int("max_elements") as u64;
    let needed = RadiosityMesh::uniform_count(scene, patch_area, element_area);
    if needed > max_elements {
        return Err(Error::Invalid(format!(
            "radiosity: the scene needs {needed} elements of at most {element_area:.3e} m², more than max_elements={max_elements}; raise max_elements to {needed} or element_area"
        )));
    }
    let mesh = RadiosityMesh::new(scene, patch_area, element_area);
    if mesh.dropped > 0 {
        log::warn!("radiosity: {} triangles without area were left out", mesh.dropped);
    }
    Ok(mesh)
}

/// Steps 1 to 4 of the module's description.
pub fn solve_scene(gpu: &penumbra_gpu::GpuContext, scene: &Scene, params: &Params, seed: u64, terminator: Terminator) -> Result<Solved, Error> {
    let mut timings = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |label: &str, timings: &mut Vec<(String, f64)>| {
        timings.push((format!("radiosity/{label}"), clock.elapsed().as_secs_f64() * 1e3));
        clock = Instant::now();
    };
    let mut mesh = mesh_scene(scene, params)?;
    let max_elements = params.int("max_elements") as u64;
    if scene.lights.is_empty() {
        log::warn!("radiosity: the scene has no light, so the solution is black (emissive surfaces show their emission but light nothing, as in the reference)");
    }
    let reference = ReferenceScene::new(scene)?;
    let settings = ReferenceSettings { light_samples: params.int("light_samples") as u32, seed };
    let mut direct = Direct::default();
    direct.extend(&reference, &mesh, &settings, terminator)?;
    lap("mesh_direct", &mut timings);

    let (threshold, levels) = (params.float("subdivide") as f32, if params.float("subdivide") > 0.0 { params.int("subdivision_levels") } else { 0 });
    for _ in 0..levels {
        // A shadow boundary is where S_l changes: the largest spread of any light's S_l over an
        // element's corners. (The light's fall-off, which Gouraud shading follows well, and the
        // sampling noise of the irradiance in the dark do not split.)
        let mut candidates: Vec<(usize, f32)> = (mesh.elements.iter().enumerate())
            .filter(|(_, e)| (e.level as i64) < levels)
            .filter_map(|(i, e)| {
                let spread = (direct.visibility.iter())
                    .map(|s| {
                        let s = e.vertices.map(|v| s[v as usize]);
                        s[0].max(s[1]).max(s[2]) - s[0].min(s[1]).min(s[2])
                    })
                    .fold(0.0f32, f32::max);
                (spread > threshold).then_some((i, spread))
            })
            .collect();
        let room = (max_elements as usize).saturating_sub(mesh.elements.len()) / 3;
        if candidates.is_empty() || room == 0 {
            break;
        }
        candidates.sort_by(|a, b| b.1.total_cmp(&a.1));
        for &(e, _) in candidates.iter().take(room) {
            mesh.split(e);
        }
        direct.extend(&reference, &mesh, &settings, terminator)?;
    }
    lap("subdivide", &mut timings);

    let albedo: Vec<Vec3> = scene.meshes.iter().map(|m| reflectance(scene, &scene.materials[m.material])).collect();
    let mut form_factors: Box<dyn FormFactors + '_> = match params.choice::<FormFactorMethod>("form_factors") {
        FormFactorMethod::Raycast => Box::new(RayCast::new(&reference, &mesh, &albedo, terminator)),
        FormFactorMethod::Hemicube => {
            let through: Vec<&str> =
                scene.materials.iter().filter(|m| !m.is_opaque(&scene.images) && m.coverage(&scene.images) != penumbra_scene::Coverage::Invisible).map(|m| m.name.as_str()).collect();
            if !through.is_empty() {
                log::warn!(
                    "radiosity: form_factors=hemicube sees cut-out and translucent surfaces ({}) as opaque between patches; form_factors=raycast lets light through them",
                    through.join(", ")
                );
            }
            Box::new(solve::HemicubeShooter::new(gpu, &mesh, params.int("hemicube") as u32, reference.offset())?)
        }
    };
    lap("form_factor_setup", &mut timings);
    let solve_settings = SolveSettings { tolerance: params.float("tolerance"), max_shots: params.int("max_shots") as usize };
    let bar = indicatif::ProgressBar::new(1000)
        .with_style(indicatif::ProgressStyle::with_template("{msg} {bar:40} {percent:>3}% {elapsed}").expect("valid template"))
        .with_message("radiosity: shooting");
    // Convergence is geometric, so the bar shows how far the unshot fraction is on its way to
    // the tolerance on a log scale.
    let goal = solve_settings.tolerance.ln();
    let progress = |shots: usize, left: f64| {
        bar.set_position(((left.max(solve_settings.tolerance).ln() / goal).clamp(0.0, 1.0) * 1000.0) as u64);
        bar.set_message(format!("radiosity: {shots} shots"));
    };
    let solution = solve::solve(&mesh, &albedo, &solve::emitters(scene), &direct, form_factors.as_mut(), &solve_settings, &progress)?;
    bar.finish_and_clear();
    drop(form_factors);
    lap("solve", &mut timings);
    if solution.cancelled {
        log::warn!("radiosity: stopped by Ctrl-C after {} shots with {:.2} % of the power unshot; showing that solution with its ambient term", solution.shots, solution.unshot * 100.0);
    } else if solution.unshot > solve_settings.tolerance && solve_settings.max_shots > 0 {
        log::warn!("radiosity: max_shots={} reached with {:.2} % of the power unshot (tolerance {})", solve_settings.max_shots, solution.unshot * 100.0, solve_settings.tolerance);
    }
    log::info!(
        "radiosity: {} patches, {} elements, {} vertices; {} shots, {:.3} % unshot",
        mesh.patches.len(),
        mesh.elements.len(),
        mesh.vertices.len(),
        solution.shots,
        solution.unshot * 100.0
    );
    Ok(Solved { mesh, solution, timings })
}

/// A display corner as display.wgsl's vs_display reads it (its value in another buffer).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct DisplayCorner {
    ws_position: [f32; 3],
    plane: [f32; 4],
    mesh: u32,
    element_barycentric: [f32; 3],
    /// 1 on one side of a double-sided surface: drawn only where the G-buffer's normal (turned
    /// to the camera) is on this side.
    two_sided: u32,
}

/// `Display` in display.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuDisplay {
    ambient: [f32; 3],
    _pad: f32,
    sky: [f32; 3],
    _pad2: f32,
}

impl GpuDisplay {
    /// The solver's ambient term `solver` with the scene's `sky`: added to it without an
    /// ambient-occlusion method, weighted by AO in the shader with one.
    fn new(solver: Vec3, sky: Vec3, occluded: bool) -> GpuDisplay {
        let (ambient, sky) = if occluded { (solver, sky) } else { (solver + sky, Vec3::ZERO) };
        GpuDisplay { ambient: ambient.to_array(), _pad: 0.0, sky: sky.to_array(), _pad2: 0.0 }
    }
}

struct Radiosity {
    radiance_pipeline: wgpu::RenderPipeline,
    visibility_pipeline: wgpu::RenderPipeline,
    elements_pipeline: wgpu::RenderPipeline,
    corners: wgpu::Buffer,
    corner_count: u32,
    /// Per corner: H (radiance pass), S_l per light, the element's id and level (debug view).
    radiance_values: wgpu::Buffer,
    visibility_values: Vec<wgpu::Buffer>,
    element_values: wgpu::Buffer,
    group: wgpu::BindGroup,
    display: wgpu::Buffer,
    /// The solver's ambient term and the scene's (`GpuDisplay::new`).
    ambient: (Vec3, Vec3),
    radiance: Option<Vec<Vec3>>,
    setup_ms: Vec<(String, f64)>,
}

impl Radiosity {
    fn new(params: &Params, setup: &FrameResources<'_>) -> Result<Radiosity, Error> {
        let (gpu, scene) = (setup.gpu, setup.scene);
        let device = &gpu.device;
        let solved = solve_scene(gpu, scene, params, setup.settings.seed, setup.settings.terminator)?;
        let (mesh, solution) = (&solved.mesh, &solved.solution);
        let start = Instant::now();

        let display = mesh.display_triangles();
        let mut corners = Vec::with_capacity(display.len() * 3);
        let (mut radiance, mut elements) = (Vec::with_capacity(display.len() * 3), Vec::with_capacity(display.len() * 3));
        let mut visibility = vec![Vec::with_capacity(display.len() * 3); scene.lights.len()];
        for (triangle, e) in &display {
            let element = &mesh.elements[*e as usize];
            let element_positions = mesh.positions(element.vertices);
            let disk = mesh.disk(element.vertices);
            let plane = [disk.ws_normal.x as f32, disk.ws_normal.y as f32, disk.ws_normal.z as f32, -disk.ws_normal.dot(element_positions[0]) as f32];
            // A centroid corner takes the mean of the element's corners.
            let value = |corner: Corner, of: &dyn Fn(u32) -> glam::Vec4| match corner {
                Corner::Vertex(v) => of(v),
                Corner::Centroid => element.vertices.iter().map(|&v| of(v)).sum::<glam::Vec4>() / 3.0,
            };
            for &corner in triangle {
                let ws_position = mesh.corner_position(*e, corner);
                corners.push(DisplayCorner {
                    ws_position: ws_position.as_vec3().to_array(),
                    plane,
                    mesh: element.owner.mesh,
                    element_barycentric: barycentric(element_positions, ws_position),
                    two_sided: element.two_sided as u32,
                });
                radiance.push(value(corner, &|v| solution.incident[v as usize].extend(0.0)));
                elements.push(glam::Vec4::new(*e as f32, element.level as f32, 0.0, 0.0));
                for (l, s) in visibility.iter_mut().enumerate() {
                    s.push(value(corner, &|v| glam::Vec4::new(solution.visibility[l][v as usize], 0.0, 0.0, 0.0)));
                }
            }
        }
        let vertex = wgpu::BufferUsages::VERTEX;
        let corner_buffer = penumbra_gpu::buffer_init(device, "radiosity: corners", &corners, vertex);
        let radiance_values = penumbra_gpu::buffer_init(device, "radiosity: H", &radiance, vertex);
        let element_values = penumbra_gpu::buffer_init(device, "radiosity: elements", &elements, vertex);
        let visibility_values = visibility.iter().map(|s| penumbra_gpu::buffer_init(device, "radiosity: S_l", s, vertex)).collect();

        let ambient = (if params.flag("ambient") { solution.ambient } else { Vec3::ZERO }, scene.ambient);
        // Written again each frame: whether the frame has an ambient-occlusion method.
        let usage = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let uniform = penumbra_gpu::buffer_init(device, "radiosity: display", &[GpuDisplay::new(ambient.0, ambient.1, false)], usage);
        let entries = [layout::uniform(0, SCREEN), layout::float_texture(1, SCREEN, wgpu::TextureViewDimension::D2)];
        let group_layout = layout::bind_group_layout(device, "radiosity group 2", &entries);
        let resources = [uniform.as_entire_binding(), wgpu::BindingResource::TextureView(&setup.targets.ambient_occlusion_view)];
        let group = layout::bind_group(device, "radiosity group 2", &group_layout, &resources);
        let module = penumbra_gpu::shader_module(device, "radiosity/display", &display_source());
        let corner_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4, 2 => Uint32, 3 => Float32x3, 5 => Uint32];
        let value_attributes = wgpu::vertex_attr_array![4 => Float32x4];
        let buffers = [
            Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<DisplayCorner>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &corner_attributes }),
            Some(wgpu::VertexBufferLayout { array_stride: 16, step_mode: wgpu::VertexStepMode::Vertex, attributes: &value_attributes }),
        ];
        let pipeline = |fragment: &str, format: wgpu::TextureFormat| {
            let pass = SurfacePass { label: "radiosity display", module: &module, vertex: "vs_display", fragment, buffers: &buffers, topology: wgpu::PrimitiveTopology::TriangleList, format, technique_layout: &group_layout };
            surface_pipeline(setup, &pass)
        };
        let mut setup_ms = solved.timings.clone();
        setup_ms.push(("radiosity/display_setup".to_string(), start.elapsed().as_secs_f64() * 1e3));
        Ok(Radiosity {
            radiance_pipeline: pipeline("fs_radiance", crate::frame::RADIANCE_FORMAT),
            visibility_pipeline: pipeline("fs_visibility", crate::frame::VISIBILITY_FORMAT),
            elements_pipeline: pipeline("fs_elements", crate::frame::RADIANCE_FORMAT),
            corner_count: corners.len() as u32,
            corners: corner_buffer,
            radiance_values,
            visibility_values,
            element_values,
            group,
            display: uniform,
            ambient,
            radiance: None,
            setup_ms,
        })
    }

    /// One pass drawing the display triangles with `values` into `target` cleared to `clear`.
    #[allow(clippy::too_many_arguments)]
    fn draw(&self, encoder: &mut wgpu::CommandEncoder, frame: &FrameResources<'_>, target: &wgpu::TextureView, clear: wgpu::Color, pipeline: &wgpu::RenderPipeline, values: &wgpu::Buffer, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let mut pass = penumbra_gpu::color_pass(encoder, "radiosity display", target, clear, stamps);
        if self.corner_count == 0 {
            return;
        }
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &frame.bindings.frame_group, &[]);
        pass.set_bind_group(2, &self.group, &[]);
        pass.set_vertex_buffer(0, self.corners.slice(..));
        pass.set_vertex_buffer(1, values.slice(..));
        pass.draw(0..self.corner_count, 0..1);
    }

    /// Draws with `values` into a new full-frame texture and reads its first `channels` back.
    fn draw_and_read(&self, ctx: &mut FrameContext<'_>, label: &str, pipeline: &wgpu::RenderPipeline, values: &wgpu::Buffer) -> Result<Vec<f32>, Error> {
        let frame = ctx.frame;
        let (gpu, targets) = (frame.gpu, frame.targets);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let texture = penumbra_gpu::texture_2d(&gpu.device, label, [targets.width, targets.height], 1, crate::frame::RADIANCE_FORMAT, usage);
        let view = texture.create_view(&Default::default());
        ctx.profiler.gpu_pass(gpu, label, |encoder, stamps| self.draw(encoder, &frame, &view, wgpu::Color::TRANSPARENT, pipeline, values, stamps))?;
        let pixels = ctx.profiler.cpu_section(gpu, &format!("{label}/readback"), || penumbra_gpu::read_f32_layer(gpu, &texture, 0, 4))?;
        Ok(pixels)
    }
}

impl Technique for Radiosity {
    fn begin_frame(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        let display = GpuDisplay::new(self.ambient.0, self.ambient.1, ctx.ambient_occlusion_truth().is_some());
        ctx.frame.gpu.queue.write_buffer(&self.display, 0, bytemuck::bytes_of(&display));
        let pixels = self.draw_and_read(ctx, "radiosity/radiance", &self.radiance_pipeline, &self.radiance_values)?;
        self.radiance = Some(pixels.chunks_exact(4).map(|p| Vec3::new(p[0], p[1], p[2])).collect());
        Ok(())
    }

    /// A translucent layer is lit by the frame's shade pass with the layer's S_l (direct light
    /// only): the solution's radiance is the opaque frame's.
    fn begin_translucent_layer(&mut self, _ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        Ok(())
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let frame = ctx.frame;
        let target = &frame.targets.visibility_layers[light_index];
        ctx.profiler.gpu_pass(frame.gpu, &format!("radiosity/visibility/light{light_index}"), |encoder, stamps| {
            self.draw(encoder, &frame, target, wgpu::Color::WHITE, &self.visibility_pipeline, &self.visibility_values[light_index], stamps);
        })?;
        Ok(())
    }

    fn extra_timed_passes(&self) -> u32 {
        2
    }

    fn replaced_outputs(&mut self) -> Option<ReplacedOutputs> {
        self.radiance.take().map(|radiance| ReplacedOutputs { radiance, surfaces: None })
    }

    fn render_debug_aovs(&mut self, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        let mut images = Vec::new();
        if names.contains(&"elements") {
            let pixels = self.draw_and_read(ctx, "radiosity/elements", &self.elements_pipeline, &self.element_values)?;
            let channel = |k: usize| pixels.chunks_exact(4).map(|p| if p[3] > 0.0 { p[k] } else { -1.0 }).collect();
            images.push(DebugImage { name: "elements", channels: vec![("id".to_string(), channel(0)), ("level".to_string(), channel(1)), ("edge".to_string(), channel(2))], size: None });
        }
        Ok(images)
    }

    fn setup_timings(&self) -> Vec<(String, f64)> {
        self.setup_ms.clone()
    }
}

#[cfg(test)]
mod reflectance_tests {
    use super::reflectance;
    use glam::Vec3;
    use penumbra_scene::{AlphaMode, Image, Material, Sampler, Scene, TextureRef};

    #[test]
    fn what_a_surface_reflects_is_its_colour_times_what_of_it_is_there() {
        let mut scene = Scene::default();
        // Black and white texels, the white one transparent.
        scene.images.push(Image::new("half", 2, 1, vec![0, 0, 0, 255, 255, 255, 255, 0]));
        let textured = |alpha_mode| Material { alpha_mode, base_color_texture: Some(TextureRef::new(0, Sampler::default())), ..Material::diffuse("m", Vec3::splat(0.8)) };
        assert!((reflectance(&scene, &textured(AlphaMode::Opaque)) - Vec3::splat(0.4)).abs().max_element() < 1e-6, "opaque: the mean colour");
        assert_eq!(reflectance(&scene, &textured(AlphaMode::Mask)), Vec3::ZERO, "a cut-out: only its solid (black) texel");
        let pane = Material { alpha_mode: AlphaMode::Blend, alpha: 0.4, ..Material::diffuse("pane", Vec3::splat(0.5)) };
        assert!((reflectance(&scene, &pane) - Vec3::splat(0.2)).abs().max_element() < 1e-6, "a pane reflects α of its colour");
    }
}
