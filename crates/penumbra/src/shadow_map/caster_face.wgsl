// Technique `shadow_map`, the caster passes' face (depth_pass/surface.wgsl, moments.wgsl,
// transmittance.wgsl): its uniform and where a caster vertex lands in it, `depth_clip`. Needs
// paraboloid.wgsl.

// The face is a paraboloid (paraboloid.wgsl): `clip_from_world` is then its light_from_world
// and the vertices are the caster tessellation's.
override PARABOLOID: bool = false;

// `GpuCaster` in gpu.rs.
struct Caster {
    clip_from_world: mat4x4<f32>,
    // Read by moments.wgsl and paraboloids.
    ws_light: vec3<f32>,
    // 1 / far for perspective faces, 0 for directional ones.
    inverse_far: f32,
    // Directional depth in [0, 1] along the light, dot(depth_plane, (p, 1)), read by
    // moments.wgsl.
    depth_plane: vec4<f32>,
    // One-sided flat area lights: the emitter's plane, (n, −n · centre), behind which nothing
    // casts; zero otherwise. Read by paraboloids (cube maps leave those triangles out of
    // their index buffer instead).
    ws_emitter_plane: vec4<f32>,
    // The paraboloid's (x, y) scale.
    paraboloid_scale: f32,
};

@group(2) @binding(0) var<uniform> caster: Caster;

// A caster vertex in the face's clip space (reversed-Z; the viewport places the face in the
// atlas).
fn depth_clip(ws_position: vec3<f32>) -> vec4<f32> {
    let q = caster.clip_from_world * vec4<f32>(ws_position, 1.0);
    if PARABOLOID {
        return paraboloid_clip(q.xyz, caster.paraboloid_scale, caster.inverse_far, dot(caster.ws_emitter_plane, vec4<f32>(ws_position, 1.0)) < 0.0);
    }
    return q;
}
