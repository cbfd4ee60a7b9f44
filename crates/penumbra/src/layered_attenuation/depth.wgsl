// Technique `layered_attenuation`, build step 2: the scene's reversed-Z depth from one light
// sample (build.rs, `SampleDepth`), the view that depth_pass/surface.wgsl draws through.

struct SampleView {
    clip_from_world: mat4x4<f32>,
};

@group(2) @binding(0) var<uniform> sample_view: SampleView;

fn depth_clip(ws_position: vec3<f32>) -> vec4<f32> {
    return sample_view.clip_from_world * vec4<f32>(ws_position, 1.0);
}
