// Technique `shadow_map`, caster pass: every mesh but the light's own emitter, depth only, from
// one face of the light. Needs caster_face.wgsl.

@vertex
fn vs_caster(@location(0) ws_position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return caster_clip(ws_position);
}
