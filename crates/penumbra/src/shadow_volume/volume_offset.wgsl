// Shadow volumes, the volume pass with `--terminator offset`: each volume fragment's depth
// moves back by as much as the pixel's shadow point (the point the vertex normals describe,
// frame.wgsl's `shadow_point`) lies in front of its surface, so the fixed-function test against
// the G-buffer's depth counts the volumes that hold the shadow point, in z-pass and z-fail
// alike: a caster's own flat terminator faces no longer darken the smooth surface in front of
// them. Needs common/frame_uniform.wgsl and common/frame.wgsl. Writing the depth replaces the
// rasteriser's depth bias, which this pass applies itself, relative to the depth.

// passes.rs's volume bias, as a fraction of the fragment's depth (0 for Depth24's fixed point).
override VOLUME_BIAS_RELATIVE: f32 = 0.0;

@fragment
fn fs_volume_offset(@builtin(position) frag: vec4<f32>) -> @builtin(frag_depth) f32 {
    let surface = load_surface(vec2<u32>(frag.xy));
    var shift = 0.0;
    if surface.valid {
        let p = camera_clip(vec4<f32>(surface.ws_position, 1.0));
        let q = camera_clip(vec4<f32>(shadow_point(surface), 1.0));
        // reversed-Z: the shadow point nearer the camera has the larger depth.
        shift = q.z / q.w - p.z / p.w;
    }
    return frag.z - shift - frag.z * VOLUME_BIAS_RELATIVE;
}
