// Group 0, binding 0: the frame uniform (`penumbra::frame::GpuFrame`), visible to every stage,
// and the one camera transform every pass that draws the scene from the camera goes through.

struct Frame {
    // The rasteriser's projection: reversed-Z (depth 1 at the near plane), with an infinite far
    // plane for perspective cameras (`View::clip_from_world`).
    clip_from_world: mat4x4<f32>,
    ws_camera: vec3<f32>,
    // 1 for a perspective camera, 0 for an orthographic one.
    perspective: u32,
    // Ambient radiance (0 unless asked for).
    ambient: vec3<f32>,
    light_count: u32,
    width: u32,
    height: u32,
};

@group(0) @binding(0) var<uniform> frame: Frame;

// A world-space point (w = 1) or a point at infinity (w = 0) in the camera's clip space. Every
// camera pass calls this from an `@invariant` position, so a surface drawn again (a stencil
// mark, a shadow volume's light cap) lands on exactly the depth of the G-buffer pass.
fn camera_clip(ws_point: vec4<f32>) -> vec4<f32> {
    return frame.clip_from_world * ws_point;
}
