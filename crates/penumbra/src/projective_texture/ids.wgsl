// Technique `projective_texture`, the light's passes. The id pass: every opaque and cut-out mesh
// but the light's own emitter, drawn from the light with first_instance = mesh index + 1,
// nearest the light winning; each texel keeps the id and (bitcast) the depth of what it holds,
// a cut-out's holes discarded by the CPU lookup's rule. The transmittance pass: the
// translucent meshes nearer the light than that depth, each fragment's transmittance
// multiplied into the texel by the blend. Needs common/material.wgsl.

// The transmittance pass draws a translucent mesh with a texture: 1 − alpha read from it.
override TEXTURED: bool = false;

struct LightClip {
    // The light's view of the scene (`GpuLightProjection::clip_from_world`).
    clip_from_world: mat4x4<f32>,
};

@group(2) @binding(0) var<uniform> light_view: LightClip;
// The scene's materials (`GpuScene::materials`) and each mesh's uniform transmittance.
@group(2) @binding(1) var<storage, read> materials: array<Material>;
@group(2) @binding(2) var<storage, read> transmittances: array<f32>;

struct IdOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) @interpolate(flat) id: u32,
};

// A mesh whose material decides what it casts: its texture coordinates and material beside.
struct MaterialOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) @interpolate(flat) id: u32,
    @location(1) @interpolate(flat) material: u32,
    @location(2) uv: vec2<f32>,
};

@vertex
fn vs_ids(@location(0) ws_position: vec3<f32>, @builtin(instance_index) id: u32) -> IdOut {
    return IdOut(light_view.clip_from_world * vec4<f32>(ws_position, 1.0), id);
}

@vertex
fn vs_ids_material(@location(0) ws_position: vec3<f32>, @location(2) material: u32, @location(4) uv: vec2<f32>, @builtin(instance_index) id: u32) -> MaterialOut {
    return MaterialOut(light_view.clip_from_world * vec4<f32>(ws_position, 1.0), id, material, uv);
}

// (id, bitcast reversed-Z depth: larger is nearer the light).
fn texel_id(id: u32, clip_position: vec4<f32>) -> vec2<u32> {
    return vec2<u32>(id, bitcast<u32>(clip_position.z));
}

@fragment
fn fs_ids(in: IdOut) -> @location(0) vec2<u32> {
    return texel_id(in.id, in.clip_position);
}

// A cut-out's texel, where it is solid.
@fragment
fn fs_ids_cutout(in: MaterialOut) -> @location(0) vec2<u32> {
    if !cutout_covers(materials[in.material], in.uv) {
        discard;
    }
    return texel_id(in.id, in.clip_position);
}

// The fraction of light this translucent surface lets through (the ids are mesh index + 1).
@fragment
fn fs_transmittance(in: MaterialOut) -> @location(0) f32 {
    if TEXTURED {
        return translucent_transmittance(materials[in.material], in.uv);
    }
    return transmittances[in.id - 1u];
}
