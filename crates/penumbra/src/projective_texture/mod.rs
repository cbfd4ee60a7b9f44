//! Technique `projective_texture`: projective texture shadows (Segal, Korobkin, van Widenfelt,
//! Foran & Haeberli 92, "Fast shadows and lighting effects using texture mapping").
//!
//! Per light, the occluders are rendered from the light into a `size`² shadow texture (an
//! orthographic view for a directional light, a perspective one for the others), and a
//! full-screen pass projects it onto the receivers through the light's projection and Segal's
//! bias matrix, filtered (nearest or bilinear, optionally box-blurred for a soft edge).
//!
//! Occluder/receiver split: every object casts onto every other object but not onto itself.
//! The texture is light-wide and holds the id of the mesh nearest the light per texel (a
//! depth-tested render); a receiver pixel is shadowed where the texel holds another mesh's id
//! (its own id is the G-buffer's mesh index). One render per light serves every receiver, where
//! per-object textures would cost one render and one texture per object; and keeping only the
//! nearest mesh means an object never shadows what lies between it and the light (no
//! anti-shadows from behind the receiver), which a coverage texture without depth cannot know.
//! Ids do not interpolate, so the filter weighs each texel's occlusion test, like PCF.
//! Receivers behind the light (q ≤ 0, back-projection) and outside the texture are lit.
//!
//! Materials: cut-outs are alpha-tested in the id pass (the CPU lookup's level-0 rule), so the
//! id texture holds what lies behind their holes. Translucent meshes are not in it: a second
//! pass multiplies the transmittance of each translucent surface nearer the light than the
//! texel's opaque one into a transmittance texture beside the ids (1 − alpha, the texture read
//! per fragment where it has one; needs FLOAT32_BLENDABLE, else a warning and opaque ids). A
//! receiver takes a texel's product only where it is that texel's nearest opaque surface itself,
//! so a receiver in front of a pane (nearer the light) is not darkened by it; a receiver the
//! light grazes, whose texels hold what lies behind it, is left unattenuated there, and so is a
//! translucent layer the frame peels (frame/translucent.rs), which is no texel's opaque surface:
//! it takes the opaque occluders' shadows, not the other translucent surfaces'.
//!
//! Limitations: no self-shadowing (a mesh's own concavities stay lit), silhouette texels of a
//! nearer object shadow the receiver pixels next to them (about a texel wide), and a point
//! light sees only [`light_frustum::MAX_HALF_ANGLE`] around the mean direction to the scene
//! (the usual use is a light above the scene). Area lights are a point light at their centre.
//! Cost per light: one render of the scene at `size`², one full-screen pass with
//! (2·blur + 1)² × 4 texel reads per pixel.

pub mod light_frustum;
mod pipelines;

use crate::Error;
use crate::alpha_casters::{self, Abilities, Cast};
use crate::params::{ParamDesc, ParamKind, Params, code, words};
use crate::technique::{FrameContext, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use penumbra_gpu::wgpu;
use penumbra_scene::{Bounds, Light, Scene};
use pipelines::{ID_DEPTH_FORMAT, ID_FORMAT, Layouts, Pipelines, TRANSMITTANCE_FORMAT};

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "projective_texture",
    description: "Projective texture shadows (Segal et al. 92): occluder ids from the light projected onto the other objects; no self-shadowing",
    params: &[
        ParamDesc { key: "size", kind: ParamKind::Int { min: 16, max: 8192 }, default: "1024", doc: "shadow texture side in texels" },
        ParamDesc {
            key: "filter",
            kind: ParamKind::Choice(words::<TextureFilter>()),
            default: "bilinear",
            doc: "nearest texel, or the bilinear weights of the four nearest texels' occlusion",
        },
        ParamDesc {
            key: "blur",
            kind: ParamKind::Int { min: 0, max: 8 },
            default: "0",
            doc: "box blur radius in texels over the projected shadow, for a soft edge ((2·blur+1)² filtered taps)",
        },
    ],
    rules: &[],
    debug_aovs: &[],
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "alpha-tested in the id pass",
        translucent: "a transmittance texture beside the ids, taken by each texel's opaque receiver; translucent receivers are not darkened by other panes",
    },
    check_scene: crate::technique::any_scene,
    applies: crate::technique::always_applies,
    baseline: false,
    quick: &["size=256"],
    shaders: || vec![("projective_texture/lookup", source()), ("projective_texture/ids", ids_source())],
    construct: |params, setup| Ok(Box::new(ProjectiveTexture::new(params, setup)?)),
};

/// How the lookup reads the id texture (`filter`).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum TextureFilter {
    /// The nearest texel.
    Nearest,
    /// The bilinear weights of the four nearest texels' occlusion tests.
    Bilinear,
}

fn source() -> String {
    crate::shaders::screen_space_source(&[crate::shaders::choice_constants::<TextureFilter>("FILTER").as_str(), include_str!("projective_texture.wgsl")].join("\n"))
}

fn ids_source() -> String {
    [crate::shaders::MATERIAL, include_str!("ids.wgsl")].join("\n")
}

/// One light's projection, `LightProjection` in projective_texture.wgsl (the id pass reads its
/// first matrix only).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuLightProjection {
    pub clip_from_world: [[f32; 4]; 4],
    pub texture_from_world: [[f32; 4]; 4],
    /// The texture's side in texels.
    pub texels: f32,
    pub _pad: [f32; 3],
}

impl GpuLightProjection {
    pub fn to_gpu(clip_from_world: Mat4, size: u32) -> GpuLightProjection {
        GpuLightProjection {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            texture_from_world: (light_frustum::texture_from_clip() * clip_from_world).to_cols_array_2d(),
            texels: size as f32,
            _pad: [0.0; 3],
        }
    }
}

/// The light's view of the scene, from the corners of every mesh's bounds but its own emitter.
fn light_clip_from_world(scene: &Scene, light: &Light) -> Option<Mat4> {
    let emitter = light.emitter_mesh();
    let mut corners = Vec::new();
    for mesh in scene.meshes.iter().enumerate().filter(|(m, _)| Some(*m) != emitter).map(|(_, mesh)| mesh) {
        let mut b = Bounds::EMPTY;
        mesh.ws_positions.iter().for_each(|&p| b.grow(p));
        corners.extend(
            (0..8).map(|i| Vec3::new([b.min.x, b.max.x][i & 1], [b.min.y, b.max.y][(i >> 1) & 1], [b.min.z, b.max.z][(i >> 2) & 1])),
        );
    }
    let ws_light = light.ws_hard_shadow_point(scene);
    if ws_light.w == 0.0 {
        Some(light_frustum::directional_clip_from_world(-ws_light.truncate(), &corners))
    } else {
        light_frustum::positional_clip_from_world(ws_light.truncate(), &corners)
    }
}

/// One light's resources: its projection and the bind groups of its two passes.
struct LightView {
    /// Group 2 of the light's id render (its clip_from_world).
    render_group: wgpu::BindGroup,
    /// Group 2 of the projection pass (the projection and the id texture).
    lookup_group: wgpu::BindGroup,
    /// Its area light's emitter mesh, which casts nothing.
    emitter: Option<usize>,
}

struct ProjectiveTexture<'a> {
    gpu_scene: &'a crate::gpu_scene::GpuScene,
    pipelines: Pipelines,
    /// What each mesh casts.
    casts: Vec<Cast>,
    /// The light's ids and their depth buffer, `size`² texels.
    light_ids: wgpu::TextureView,
    light_depth: wgpu::TextureView,
    /// The translucent surfaces' product, `size`² texels where the scene has some (else one
    /// texel the lookup never reads).
    transmittance: wgpu::TextureView,
    /// Per scene light.
    lights: Vec<LightView>,
}

impl<'a> ProjectiveTexture<'a> {
    fn new(params: &Params, setup: &FrameResources<'a>) -> Result<ProjectiveTexture<'a>, Error> {
        let (device, scene) = (&setup.gpu.device, setup.scene);
        let size = params.int("size") as u32;
        let max = device.limits().max_texture_dimension_2d;
        if size > max {
            return Err(Error::Invalid(format!("projective_texture: size={size} exceeds this device's {max}-texel textures")));
        }
        let abilities = Abilities { textured_translucency: true, blending: alpha_casters::can_multiply(setup.gpu) };
        let casts = alpha_casters::mesh_casts(scene, "projective_texture", abilities);
        let translucent = casts.iter().any(|c| c.is_translucent());
        let filter: TextureFilter = params.choice("filter");
        let constants = [("FILTER", code(filter) as f64), ("BLUR", params.int("blur") as f64), ("TRANSLUCENT", translucent as u32 as f64)];
        let layouts = Layouts::new(device);
        let pipelines = Pipelines::new(setup, &source(), &ids_source(), &layouts, &constants, &casts);
        let light_ids = penumbra_gpu::render_target(device, "projective_texture light ids", [size, size], ID_FORMAT);
        let light_depth = penumbra_gpu::render_target(device, "projective_texture light depth", [size, size], ID_DEPTH_FORMAT);
        let transmittance_size = if translucent { [size, size] } else { [1, 1] };
        let transmittance = penumbra_gpu::render_target(device, "projective_texture transmittance", transmittance_size, TRANSMITTANCE_FORMAT);
        let per_mesh: Vec<f32> = casts.iter().map(|c| if let Cast::Translucent(t) = c { *t } else { 0.0 }).collect();
        let per_mesh = penumbra_gpu::buffer_init(device, "projective_texture transmittances", &per_mesh, wgpu::BufferUsages::STORAGE);
        let lights = scene
            .lights
            .iter()
            .enumerate()
            .map(|(l, light)| {
                let clip_from_world = light_clip_from_world(scene, light)
                    .ok_or_else(|| Error::Invalid(format!("projective_texture: light {l} has no geometry in front of it")))?;
                let buffer = penumbra_gpu::uniform_buffer(device, "projective_texture light", &GpuLightProjection::to_gpu(clip_from_world, size));
                let lookup = [buffer.as_entire_binding(), wgpu::BindingResource::TextureView(&light_ids), wgpu::BindingResource::TextureView(&transmittance)];
                let render = [buffer.as_entire_binding(), setup.gpu_scene.materials.as_entire_binding(), per_mesh.as_entire_binding()];
                Ok(LightView {
                    render_group: penumbra_gpu::layout::bind_group(device, "projective_texture id view", &layouts.ids, &render),
                    lookup_group: penumbra_gpu::layout::bind_group(device, "projective_texture lookup", &layouts.lookup, &lookup),
                    emitter: light.emitter_mesh(),
                })
            })
            .collect::<Result<_, Error>>()?;
        Ok(ProjectiveTexture { gpu_scene: setup.gpu_scene, pipelines, casts, light_ids, light_depth, transmittance, lights })
    }

    /// Draws every mesh but `skip` that blocks light (`translucent` false) or lets some through,
    /// both faces, into the light's id texture with its id or into the transmittance texture.
    fn draw_casters(&self, encoder: &mut wgpu::CommandEncoder, group: &wgpu::BindGroup, skip: Option<usize>, translucent: bool, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let (target, clear) = if translucent { (&self.transmittance, wgpu::Color::WHITE) } else { (&self.light_ids, wgpu::Color::TRANSPARENT) };
        // reversed-Z: the id pass clears to the far plane, and keeps its depth where a
        // transmittance pass follows, which only tests it.
        let store = if self.casts.iter().any(|c| c.is_translucent()) { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard };
        let depth_ops = (!translucent).then_some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(if translucent { "projective_texture transmittance" } else { "projective_texture ids" }),
            color_attachments: &[Some(penumbra_gpu::color_attachment(target, wgpu::LoadOp::Clear(clear)))],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment { view: &self.light_depth, depth_ops, stencil_ops: None }),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(2, group, &[]);
        pass.set_vertex_buffer(0, self.gpu_scene.vertices.slice(..));
        pass.set_index_buffer(self.gpu_scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (m, draw) in self.gpu_scene.mesh_indices.iter().enumerate() {
            let Some((pipeline, textured)) = self.pipelines.caster(self.casts[m], translucent) else { continue };
            if Some(m) == skip || draw.indices.is_empty() {
                continue;
            }
            pass.set_pipeline(pipeline);
            if textured {
                pass.set_bind_group(3, &self.gpu_scene.textures.groups[draw.material as usize], &[]);
            }
            let id = m as u32 + 1;
            pass.draw_indexed(draw.indices.clone(), 0, id..id + 1);
        }
    }
}

impl Technique for ProjectiveTexture<'_> {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let target = &ctx.frame.targets.visibility_layers[light_index];
        let view = &self.lights[light_index];
        ctx.profiler.gpu_pass(ctx.frame.gpu, &format!("projective_texture/texture/light{light_index}"), |encoder, stamps| {
            self.draw_casters(encoder, &view.render_group, view.emitter, false, stamps)
        })?;
        if self.casts.iter().any(|c| c.is_translucent()) {
            ctx.profiler.gpu_pass(ctx.frame.gpu, &format!("projective_texture/transmittance/light{light_index}"), |encoder, stamps| {
                self.draw_casters(encoder, &view.render_group, view.emitter, true, stamps)
            })?;
        }
        let groups = [Some(&ctx.frame.bindings.frame_group), Some(&ctx.frame.bindings.light_groups[light_index]), Some(&view.lookup_group)];
        ctx.profiler.gpu_pass(ctx.frame.gpu, &format!("projective_texture/project/light{light_index}"), |encoder, stamps| {
            penumbra_gpu::draw_fullscreen(encoder, "projective_texture project", target, &self.pipelines.lookup, &groups, stamps)
        })?;
        Ok(())
    }
}
