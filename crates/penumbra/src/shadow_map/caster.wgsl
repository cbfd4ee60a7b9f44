// Technique `shadow_map`, caster pass: every mesh but the light's own emitter, depth only, from
// one face of the light (reversed-Z; the viewport places the face in the atlas).

struct Caster {
    clip_from_world: mat4x4<f32>,
    // Read by moments.wgsl only: xyz light position, w 1 / far (0 for directional faces);
    // directional depth in [0, 1] along the light, dot(depth_plane, (p, 1)).
    ws_light: vec4<f32>,
    depth_plane: vec4<f32>,
};

@group(2) @binding(0) var<uniform> caster: Caster;

@vertex
fn vs_caster(@location(0) ws_position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return caster.clip_from_world * vec4<f32>(ws_position, 1.0);
}
