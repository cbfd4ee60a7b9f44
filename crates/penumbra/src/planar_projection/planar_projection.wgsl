// Technique `planar_projection` (Blinn 88): occluders flattened onto each planar receiver by
// its shadow matrix, kept to the receiver's visible pixels by the stencil of the frame's camera
// depth-stencil. Needs common/frame.wgsl, common/lights.wgsl and common/material.wgsl.

// The projection pipeline's caster (pipelines.rs's Kind): a cut-out, alpha-tested; a
// translucent caster, whose factor the blend multiplies in; with TEXTURED, its transmittance
// read from its texture.
override CUTOUT: bool = false;
override TRANSLUCENT: bool = false;
override TEXTURED: bool = false;

@group(1) @binding(0) var<uniform> light: Light;

// One (light, receiver) pair, `GpuPlanarProjection` in plan.rs.
struct Projection {
    // frame.clip_from_world · S, S the receiver's shadow matrix for this light.
    clip_from_world: mat4x4<f32>,
    // The receiver's plane, oriented so the light is on its positive side.
    ws_plane: vec4<f32>,
    // The light as a homogeneous point (w = 0: directional).
    ws_light: vec4<f32>,
    // Occluder points at most this far in front of the plane cast nothing (the receiver's own
    // triangles, and what rests on it, within float noise and the planarity tolerance).
    plane_epsilon: f32,
};

@group(2) @binding(0) var<storage, read> projections: array<Projection>;
// The scene's materials (`GpuScene::materials`) and each mesh's uniform transmittance (0
// unless it is translucent without a texture).
@group(2) @binding(1) var<storage, read> materials: array<Material>;
@group(2) @binding(2) var<storage, read> transmittances: array<f32>;

// The receivers redrawn for the stencil marking: invariant and through the frame's camera
// transform, so that the equal-depth test reproduces the G-buffer pass's depth exactly.
@vertex
fn vs_camera(@location(0) ws_position: vec3<f32>) -> @invariant @builtin(position) vec4<f32> {
    return camera_clip(vec4<f32>(ws_position, 1.0));
}

struct ProjectedOut {
    @builtin(position) clip_position: vec4<f32>,
    // Both are affine in the occluder point, and the clip position is a linear map of it, so
    // perspective-correct interpolation gives their exact values at the occluder point that
    // lands on this pixel.
    @location(0) plane_distance: f32,
    @location(1) shadow_w: f32,
    @location(2) @interpolate(flat) projection: u32,
};

// An occluder with a material that decides its shadow: its texture coordinates (likewise exact
// at the occluder point), material and mesh beside.
struct ProjectedMaterialOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) plane_distance: f32,
    @location(1) shadow_w: f32,
    @location(2) @interpolate(flat) projection: u32,
    @location(3) uv: vec2<f32>,
    @location(4) @interpolate(flat) material: u32,
    @location(5) @interpolate(flat) mesh: u32,
};

fn project(ws_position: vec3<f32>, projection: u32) -> ProjectedOut {
    let p = projections[projection];
    let x = vec4<f32>(ws_position, 1.0);
    let plane_distance = dot(p.ws_plane, x);
    return ProjectedOut(p.clip_from_world * x, plane_distance, dot(p.ws_plane, p.ws_light) - plane_distance * p.ws_light.w, projection);
}

// first_instance selects the (light, receiver) pair.
@vertex
fn vs_project(@location(0) ws_position: vec3<f32>, @builtin(instance_index) projection: u32) -> ProjectedOut {
    return project(ws_position, projection);
}

@vertex
fn vs_project_material(@location(0) ws_position: vec3<f32>, @location(2) material: u32, @location(3) mesh: u32, @location(4) uv: vec2<f32>,
                       @builtin(instance_index) projection: u32) -> ProjectedMaterialOut {
    let p = project(ws_position, projection);
    return ProjectedMaterialOut(p.clip_position, p.plane_distance, p.shadow_w, p.projection, uv, material, mesh);
}

// Anti-shadows: occluder points on the far side of the plane (distance ≤ ε) or beyond the
// light (w ≤ 0, the light between them and the plane) cast nothing. The clipper already drops
// the w < 0 part of a projected triangle where it would land in front of the camera; the test
// keeps the rule from depending on where it lands.
fn anti_shadow(plane_distance: f32, shadow_w: f32, projection: u32) -> bool {
    return plane_distance <= projections[projection].plane_epsilon || shadow_w <= 0.0;
}

@fragment
fn fs_project(in: ProjectedOut) -> @location(0) f32 {
    if anti_shadow(in.plane_distance, in.shadow_w, in.projection) {
        discard;
    }
    return 0.0;
}

// What reaches the pixel's receiver past the occluder point: 0 for a cut-out's solid texels
// (its holes discarded, as the reference's rays pass them), its transmittance for a translucent
// occluder.
@fragment
fn fs_project_material(in: ProjectedMaterialOut) -> @location(0) f32 {
    if anti_shadow(in.plane_distance, in.shadow_w, in.projection) {
        discard;
    }
    if CUTOUT && !cutout_covers(materials[in.material], in.uv) {
        discard;
    }
    if TRANSLUCENT && TEXTURED {
        return translucent_transmittance(materials[in.material], in.uv);
    }
    if TRANSLUCENT {
        return transmittances[in.mesh];
    }
    return 0.0;
}

// For the passes that only write the stencil inside the S_l pass (their colour writes are off).
@fragment
fn fs_stencil_only() -> @location(0) f32 {
    return 1.0;
}
