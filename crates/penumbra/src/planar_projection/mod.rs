//! Technique `planar_projection`: planar projection shadows (Blinn 88, "Me and my (fake)
//! shadow"), stencil-clipped as in Kilgard's "Improving shadows and reflections via the stencil
//! buffer" (NVIDIA 1999).
//!
//! Per light, one pass into S_l against the frame's camera depth-stencil: S_l cleared to 1 (the
//! frame's local term zeroes what faces away from the light); then, per batch of up to 255
//! receivers, each receiver's visible pixels are marked with its id in the stencil (an
//! equal-depth redraw of its triangles) and every occluder mesh is drawn through the
//! receiver's shadow matrix with the stencil test `== id`, writing S_l = 0 and zeroing the
//! stencil, so the shadow is clipped to the receiver polygon (not the infinite plane) and each
//! pixel is written once. Anti-shadows (occluder points behind the plane or beyond the light)
//! are discarded per fragment. Cost per light: Σ over receivers of the triangles of the
//! meshes in front of it, plus one full-screen stencil reset per extra batch.
//!
//! Limitations, by construction: only the planar receivers found (see [`receivers`]) get
//! shadows, so S_l = 1 on every curved surface the light faces (spheres, scanned meshes),
//! including where such an object shadows itself (a sphere's terminator, a bunny's ears); a
//! comparison with the reference counts those pixels as false-lit. (A mesh's own planar faces
//! do receive the shadow of the rest of it.) Area lights are treated as a point light at their
//! centre: hard shadows.
//!
//! Materials: a projected cut-out is alpha-tested per fragment (its texture at the occluder
//! point that lands on the pixel, the CPU lookup's level-0 rule), so its shadow has its holes;
//! a translucent occluder multiplies S_l by its transmittance (1 − alpha, its texture read per
//! fragment when it has one) and leaves the stencil for the next, so overlapping translucent
//! shadows multiply and an opaque one still writes 0 (needs FLOAT32_BLENDABLE; without it a
//! warning and an opaque shadow). A pane behind a receiver, as seen from the light, casts
//! nothing on it: that is an anti-shadow, discarded like any other.

mod pipelines;
pub mod plan;
pub mod receivers;
pub mod shadow_matrix;

use crate::Error;
use crate::alpha_casters::{self, Abilities, Cast};
use crate::frame::technique_pipeline_layout;
use crate::params::{ParamDesc, ParamKind, Params};
use crate::technique::{FrameContext, FrameInput, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use penumbra_gpu::layout::{self, ALL_STAGES};
use penumbra_gpu::wgpu;
use pipelines::{PipelineSetup, Pipelines};
use plan::ReceiverDraw;
use receivers::{ReceiverSettings, Selection};
use std::ops::Range;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "planar_projection",
    description: "Planar projection shadows (Blinn 88), stencil-clipped to each planar receiver; S_l = 1 on non-planar surfaces",
    params: &[
        ParamDesc {
            key: "receivers",
            kind: ParamKind::Text,
            default: "auto",
            doc: "auto: every planar surface of every mesh; or a comma list of mesh names (e.g. ground,wall) whose planar surfaces receive",
        },
        ParamDesc {
            key: "angle_tolerance",
            kind: ParamKind::Float { min: 0.0, max: 10.0 },
            default: "0.5",
            doc: "degrees between triangle normals that still count as one plane",
        },
        ParamDesc {
            key: "min_fraction",
            kind: ParamKind::Float { min: 0.0, max: 1.0 },
            default: "0.05",
            doc: "smallest receiver, as a fraction of its mesh's area (drops the facets of curved surfaces)",
        },
    ],
    rules: &[],
    debug_aovs: &[],
    frame_inputs: &[FrameInput::CameraDepthStencil],
    materials: MaterialHandling {
        cutouts: "alpha-tested per projected fragment",
        translucent: "projected fragments multiply S_l by 1 − alpha (read from the texture)",
    },
    check_scene: crate::technique::any_scene,
    applies: crate::technique::always_applies,
    baseline: false,
    quick: &[],
    shaders: || vec![("planar_projection", source())],
    construct: |params, setup| Ok(Box::new(PlanarProjection::new(params, setup)?)),
};

fn source() -> String {
    crate::shaders::screen_space_source(&[crate::shaders::MATERIAL, include_str!("planar_projection.wgsl")].join("\n"))
}

struct PlanarProjection<'a> {
    gpu_scene: &'a crate::gpu_scene::GpuScene,
    pipelines: Pipelines,
    /// Group 2: the projections.
    group: wgpu::BindGroup,
    receiver_indices: wgpu::Buffer,
    /// Per light, its receivers in stencil batches.
    lights: Vec<Vec<Vec<ReceiverDraw>>>,
}

/// Every receiver's triangles with absolute vertex numbers (into the scene's vertex buffer), and
/// each receiver's range in that list.
fn receiver_indices(scene: &penumbra_scene::Scene, first_vertex: &[u32], receivers: &[receivers::Receiver]) -> (Vec<u32>, Vec<Range<u32>>) {
    let mut indices: Vec<u32> = Vec::new();
    let ranges = receivers
        .iter()
        .map(|r| {
            let start = indices.len() as u32;
            let mesh = &scene.meshes[r.mesh];
            indices.extend(r.triangles.iter().flat_map(|&t| mesh.triangles[t as usize].map(|i| first_vertex[r.mesh] + i)));
            start..indices.len() as u32
        })
        .collect();
    (indices, ranges)
}

impl<'a> PlanarProjection<'a> {
    fn new(params: &Params, setup: &FrameResources<'a>) -> Result<PlanarProjection<'a>, Error> {
        let (device, scene) = (&setup.gpu.device, setup.scene);
        let settings = ReceiverSettings {
            angle_tolerance: (params.float("angle_tolerance") as f32).to_radians(),
            min_fraction: params.float("min_fraction") as f32,
        };
        let found = receivers::find_receivers(scene, &Selection::parse(params.text("receivers")), &settings).map_err(Error::Invalid)?;
        let (indices, ranges) = receiver_indices(scene, &setup.gpu_scene.mesh_first_vertex, &found);
        let abilities = Abilities { textured_translucency: true, blending: alpha_casters::can_multiply(setup.gpu) };
        let casts = alpha_casters::mesh_casts(scene, "planar_projection", abilities);
        let plan = plan::plan(scene, setup.gpu_scene, setup.view, &found, &ranges, &casts);
        log::info!("planar_projection: {} receivers, {} (light, receiver) projections", found.len(), plan.projections.len());

        // The projections, the scene's materials (a cut-out's cutoff) and each mesh's
        // transmittance (a uniformly translucent one's).
        let entries = [layout::storage(0, ALL_STAGES), layout::storage(1, ALL_STAGES), layout::storage(2, ALL_STAGES)];
        let layout = layout::bind_group_layout(device, "planar_projection group 2", &entries);
        let projections = penumbra_gpu::buffer_init(device, "planar_projection projections", &plan.projections, wgpu::BufferUsages::STORAGE);
        let transmittances: Vec<f32> = casts.iter().map(|c| if let Cast::Translucent(t) = c { *t } else { 0.0 }).collect();
        let transmittances = penumbra_gpu::buffer_init(device, "planar_projection transmittances", &transmittances, wgpu::BufferUsages::STORAGE);
        let resources = [projections.as_entire_binding(), setup.gpu_scene.materials.as_entire_binding(), transmittances.as_entire_binding()];
        let group = layout::bind_group(device, "planar_projection group 2", &layout, &resources);
        let pipeline_layout = technique_pipeline_layout(setup, "planar_projection", &layout);
        let b = setup.bindings;
        let groups = [Some(&b.frame_layout), Some(&b.light_layout), Some(&layout), Some(&setup.gpu_scene.textures.layout)];
        let textured_layout = layout::pipeline_layout(device, "planar_projection textured", &groups);
        let source = setup.bindings.light_source(&source());
        let depth_format = setup.camera_depth_stencil()?.format;
        let pipelines = Pipelines::new(device, &PipelineSetup { source: &source, layout: &pipeline_layout, textured_layout: &textured_layout, depth_format, casts: &casts });
        Ok(PlanarProjection {
            gpu_scene: setup.gpu_scene,
            pipelines,
            group,
            receiver_indices: penumbra_gpu::buffer_init(device, "planar_projection receivers", &indices, wgpu::BufferUsages::INDEX),
            lights: plan.lights,
        })
    }

    /// Receiver marking and projected occluders of one stencil batch.
    fn draw_batch(&self, pass: &mut wgpu::RenderPass<'_>, batch: &[ReceiverDraw]) {
        pass.set_index_buffer(self.receiver_indices.slice(..), wgpu::IndexFormat::Uint32);
        for draw in batch {
            pass.set_pipeline(&self.pipelines.mark[draw.double_sided as usize]);
            pass.set_stencil_reference(draw.stencil);
            pass.draw_indexed(draw.receiver_indices.clone(), 0, 0..1);
        }
        pass.set_index_buffer(self.gpu_scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        let (mut pipeline_now, mut material_now): (Option<&wgpu::RenderPipeline>, Option<u32>) = (None, None);
        for draw in batch {
            pass.set_stencil_reference(draw.stencil);
            for occluder in &draw.occluders {
                let Some((pipeline, textured)) = self.pipelines.project(occluder.cast) else { continue };
                if pipeline_now.is_none_or(|p| !std::ptr::eq(p, pipeline)) {
                    pass.set_pipeline(pipeline);
                    (pipeline_now, material_now) = (Some(pipeline), None);
                }
                if textured && material_now != Some(occluder.material) {
                    pass.set_bind_group(3, &self.gpu_scene.textures.groups[occluder.material as usize], &[]);
                    material_now = Some(occluder.material);
                }
                pass.draw_indexed(occluder.indices.clone(), 0, draw.projection..draw.projection + 1);
            }
        }
    }
}

impl Technique for PlanarProjection<'_> {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let label = format!("planar_projection/shadow/light{light_index}");
        let target = &ctx.frame.targets.visibility_layers[light_index];
        let depth_stencil = ctx.frame.camera_depth_stencil()?;
        let groups = [&ctx.frame.bindings.frame_group, &ctx.frame.bindings.light_groups[light_index], &self.group];
        ctx.profiler.gpu_pass(ctx.frame.gpu, &label, |encoder, stamps| {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("planar_projection shadow"),
                // Lit until an occluder's projection lands on a receiver.
                color_attachments: &[Some(penumbra_gpu::color_attachment(target, wgpu::LoadOp::Clear(wgpu::Color::WHITE)))],
                depth_stencil_attachment: Some(depth_stencil.attachment(wgpu::LoadOp::Clear(0))),
                timestamp_writes: stamps.as_ref().map(|t| t.render()),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            for (i, group) in groups.into_iter().enumerate() {
                pass.set_bind_group(i as u32, group, &[]);
            }
            pass.set_vertex_buffer(0, self.gpu_scene.vertices.slice(..));
            for (b, batch) in self.lights[light_index].iter().enumerate() {
                if b > 0 {
                    pass.set_pipeline(&self.pipelines.stencil_reset);
                    pass.draw(0..3, 0..1);
                }
                self.draw_batch(&mut pass, batch);
            }
        })?;
        Ok(())
    }
}
