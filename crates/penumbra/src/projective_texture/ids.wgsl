// Technique `projective_texture`, the light's id pass: every mesh but the light's own emitter,
// drawn from the light with first_instance = mesh index + 1, nearest the light winning; each
// texel keeps the id and (bitcast) the depth of what it holds.

struct LightClip {
    // The light's view of the scene (`GpuLightProjection::clip_from_world`).
    clip_from_world: mat4x4<f32>,
};

@group(2) @binding(0) var<uniform> light_view: LightClip;

struct IdOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) @interpolate(flat) id: u32,
};

@vertex
fn vs_ids(@location(0) ws_position: vec3<f32>, @builtin(instance_index) id: u32) -> IdOut {
    return IdOut(light_view.clip_from_world * vec4<f32>(ws_position, 1.0), id);
}

// (id, bitcast reversed-Z depth: larger is nearer the light).
@fragment
fn fs_ids(in: IdOut) -> @location(0) vec2<u32> {
    return vec2<u32>(in.id, bitcast<u32>(in.clip_position.z));
}
