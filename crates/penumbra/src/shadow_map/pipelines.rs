//! The render pipelines of `shadow_map`: the caster passes (depth from the light, opaque meshes
//! without a fragment shader, cut-outs alpha-tested, through `depth_pass`) and the screen-space
//! lookup's bind group.

use crate::depth_pass::{self, DepthPipeline, Surface, Vertices};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;

/// Reversed-Z float depth: precision relative to the depth itself (see light_space.rs).
pub const SHADOW_FORMAT: wgpu::TextureFormat = depth_pass::DEPTH_FORMAT;

pub struct Layouts {
    /// Caster pass group 2: the face's `Caster` uniform and the scene's materials.
    pub caster: wgpu::BindGroupLayout,
    /// Lookup group 2: `ShadowLight`, the depth atlas, the comparison sampler, the moments, the
    /// gather sampler, the transmittance map (transmittance.rs) with its nearest depth, and
    /// technique penumbra_map's penumbra atlas.
    pub lookup: wgpu::BindGroupLayout,
    /// Opaque casters read group 2 alone; cut-outs and translucent casters their material's
    /// texture at group 3 too.
    pub opaque: wgpu::PipelineLayout,
    pub surfaces: wgpu::PipelineLayout,
}

impl Layouts {
    /// `textures`: the scene's material texture layout (`GpuScene::textures`).
    pub fn new(device: &wgpu::Device, textures: &wgpu::BindGroupLayout) -> Layouts {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let caster = layout::bind_group_layout(device, "shadow_map caster", &[layout::uniform(0, wgpu::ShaderStages::VERTEX | fragment), layout::storage(1, fragment)]);
        let lookup = layout::bind_group_layout(
            device,
            "shadow_map lookup",
            &[
                layout::uniform(0, SCREEN),
                layout::depth_texture(1, fragment),
                layout::comparison_sampler(2, fragment),
                layout::float_texture(3, SCREEN, wgpu::TextureViewDimension::D2),
                layout::non_filtering_sampler(4, fragment),
                layout::float_texture(5, fragment, wgpu::TextureViewDimension::D2),
                layout::depth_texture(6, fragment),
                layout::depth_texture(7, fragment),
            ],
        );
        let opaque = layout::pipeline_layout(device, "shadow_map caster", &[None, None, Some(&caster)]);
        let surfaces = layout::pipeline_layout(device, "shadow_map surface caster", &[None, None, Some(&caster), Some(textures)]);
        Layouts { caster, lookup, opaque, surfaces }
    }
}

/// A caster pipeline's colour output (the moments of VSM and ESM): the fragment entry points
/// of opaque casters (after `vs_moments`) and of cut-outs (after `vs_surface`), their override
/// constants, the target format.
pub struct CasterFragment<'a> {
    pub opaque: &'a str,
    pub cutout: &'a str,
    pub constants: &'a [(&'a str, f64)],
    pub format: wgpu::TextureFormat,
}

/// How one caster pipeline draws.
#[derive(Clone, Copy, PartialEq)]
pub struct CasterKind {
    /// Onto a paraboloid face, from the light's tessellated casters (tessellate.rs).
    pub paraboloid: bool,
    /// A material surface through `vs_surface` (cut-outs; transmittance.rs's translucent
    /// casters), which binds its material's texture.
    pub surface: bool,
    /// Only the triangles that face the light, which wind this way in the face's framebuffer.
    pub light_facing: Option<wgpu::FrontFace>,
}

impl CasterKind {
    pub const fn new(paraboloid: bool, surface: bool) -> CasterKind {
        CasterKind { paraboloid, surface, light_facing: None }
    }

    /// Where the vertices come from: the scene's buffer, or a paraboloid's tessellation, with
    /// texture coordinates for surfaces.
    fn vertices(self) -> Vertices {
        match (self.paraboloid, self.surface) {
            (false, false) => Vertices::ScenePositions,
            (false, true) => Vertices::SceneSurfaces,
            (true, false) => Vertices::Positions,
            (true, true) => Vertices::PositionsAndUvs,
        }
    }
}

/// One caster pipeline of `kind`, vertex entry point `vertex`, fragment `fragment` (`None`:
/// depth only). Both faces are drawn unless only the light-facing ones are asked for (a closed
/// room's walls and single-sided quads cast whichever side faces the light); depth is clamped
/// instead of clipped when `unclipped_depth`, except on paraboloids, whose vertex shader culls
/// what lies behind the face by depth clipping.
#[allow(clippy::too_many_arguments)]
pub fn caster_pipeline(
    device: &wgpu::Device,
    layouts: &Layouts,
    module: &wgpu::ShaderModule,
    kind: CasterKind,
    vertex: &str,
    fragment: Option<(&str, &[Option<wgpu::ColorTargetState>])>,
    constants: &[(&str, f64)],
    depth: wgpu::DepthStencilState,
    unclipped_depth: bool,
) -> wgpu::RenderPipeline {
    let mut all_constants = vec![("PARABOLOID", kind.paraboloid as u32 as f64)];
    all_constants.extend_from_slice(constants);
    depth_pass::pipeline(
        device,
        &DepthPipeline {
            label: if kind.paraboloid { "shadow_map paraboloid caster" } else { "shadow_map caster" },
            layout: if kind.surface { &layouts.surfaces } else { &layouts.opaque },
            module,
            vertex,
            vertices: kind.vertices(),
            constants: &all_constants,
            primitive: wgpu::PrimitiveState {
                front_face: kind.light_facing.unwrap_or(wgpu::FrontFace::Ccw),
                cull_mode: kind.light_facing.map(|_| wgpu::Face::Back),
                unclipped_depth: unclipped_depth && !kind.paraboloid,
                ..Default::default()
            },
            depth,
            fragment,
        },
    )
}

/// The caster pipelines of one instance: opaque casters through each face's matrix (spot,
/// cube, directional) and onto paraboloids (`omni=paraboloid`) when a light has paraboloid
/// faces, closed meshes' light-facing triangles, and the same for cut-outs when the scene has
/// some.
pub struct Casters {
    /// [through the matrix, onto paraboloids]: opaque, and cut-out.
    opaque: [Option<wgpu::RenderPipeline>; 2],
    cutout: [Option<wgpu::RenderPipeline>; 2],
    /// Through each face's matrix, only the triangles facing the light (closed meshes,
    /// `clusters::light_facing_meshes`), whose framebuffer winding is counter-clockwise (0) or
    /// clockwise (1).
    light_facing: [wgpu::RenderPipeline; 2],
}

impl Casters {
    /// With a `fragment` (moments.wgsl) opaque casters run `vs_moments` and its fragment entry
    /// point, else the depth-only `vs_depth`; cut-outs run `vs_surface` and `fs_cutout` or the
    /// fragment's own cut-out entry point.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        module: &wgpu::ShaderModule,
        layouts: &Layouts,
        bias: wgpu::DepthBiasState,
        unclipped_depth: bool,
        paraboloid: bool,
        cutouts: bool,
        fragment: Option<CasterFragment<'_>>,
    ) -> Casters {
        let targets: [Option<wgpu::ColorTargetState>; 1] = [fragment.as_ref().map(|f| f.format.into())];
        let constants = fragment.as_ref().map_or(&[][..], |f| f.constants);
        let build = |kind: CasterKind| {
            let (vertex, fs) = match (&fragment, kind.surface) {
                (None, false) => ("vs_depth", None),
                (None, true) => ("vs_surface", Some(("fs_cutout", &[][..]))),
                (Some(f), false) => ("vs_moments", Some((f.opaque, &targets[..]))),
                (Some(f), true) => ("vs_surface", Some((f.cutout, &targets[..]))),
            };
            caster_pipeline(device, layouts, module, kind, vertex, fs, constants, depth_pass::depth_test(bias, true), unclipped_depth)
        };
        let both = |surface: bool| [Some(build(CasterKind::new(false, surface))), paraboloid.then(|| build(CasterKind::new(true, surface)))];
        Casters {
            opaque: both(false),
            cutout: if cutouts { both(true) } else { [None, None] },
            light_facing: [wgpu::FrontFace::Ccw, wgpu::FrontFace::Cw].map(|winding| build(CasterKind { light_facing: Some(winding), ..CasterKind::new(false, false) })),
        }
    }

    /// The pipeline for closed meshes' triangles that face the light, which wind `winding` in
    /// the face's framebuffer.
    pub fn light_facing(&self, winding: wgpu::FrontFace) -> &wgpu::RenderPipeline {
        &self.light_facing[(winding == wgpu::FrontFace::Cw) as usize]
    }

    /// The pipeline for `surface` (opaque or cut-out) on a light's faces.
    pub fn get(&self, surface: Surface, paraboloid: bool) -> &wgpu::RenderPipeline {
        let set = if matches!(surface, Surface::Cutout { .. }) { &self.cutout } else { &self.opaque };
        set[paraboloid as usize].as_ref().expect("built for the scene's casters and lights")
    }
}
