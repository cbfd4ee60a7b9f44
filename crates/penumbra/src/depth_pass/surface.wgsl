// Reversed-Z depth passes over the scene's surfaces (penumbra::depth_pass): the depth-only vertex
// stage and the cut-out test. Composed after common/material.wgsl and the including module's
// `fn depth_clip(ws_position: vec3<f32>) -> vec4<f32>`, the pass's own transform; group 2
// binding 0 is that module's view, binding 1 the scene's materials.

@group(2) @binding(1) var<storage, read> materials: array<Material>;

// Both entry points' positions are @invariant: a pass that tests against a depth another drew
// (shadow_map's nearest translucent layer, `GreaterEqual`) finds the same triangles at the same
// depth.
@vertex
fn vs_depth(@location(0) ws_position: vec3<f32>) -> @invariant @builtin(position) vec4<f32> {
    return depth_clip(ws_position);
}

struct SurfaceOut {
    @invariant @builtin(position) clip_position: vec4<f32>,
    @location(0) ws_position: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) @interpolate(flat) material: u32,
};

// The draw's instance is its material (depth_pass::record): one index for every vertex of the
// draw, whichever buffer they come from (the scene's, or a tessellation without materials).
@vertex
fn vs_surface(@location(0) ws_position: vec3<f32>, @location(4) uv: vec2<f32>, @builtin(instance_index) material: u32) -> SurfaceOut {
    return SurfaceOut(depth_clip(ws_position), ws_position, uv, material);
}

// A cut-out's holes are not drawn: the G-buffer's test, so the lights and the camera see the
// same holes.
@fragment
fn fs_cutout(in: SurfaceOut) {
    if !cutout_covers(materials[in.material], in.uv) {
        discard;
    }
}
