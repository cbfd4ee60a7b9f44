// Explicit shadow rays through traverse.wgsl's `occluded`, one invocation per ray: the GPU
// half of `penumbra bench rays` and of the tests that aim rays at edges (ray_traced::batch).

struct BatchRay {
    origin: vec3<f32>,
    // Hits count in (0, t_max]; may be +∞.
    t_max: f32,
    // Need not be unit.
    direction: vec3<f32>,
    _pad: f32,
};

@group(3) @binding(0) var<storage, read> rays: array<BatchRay>;
// 1 where the ray is occluded.
@group(3) @binding(1) var<storage, read_write> ray_occluded: array<u32>;

@compute @workgroup_size(RAY_WORKGROUP)
fn cs_rays(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = id.x + id.y * groups.x * RAY_WORKGROUP;
    if i >= arrayLength(&rays) {
        return;
    }
    let ray = rays[i];
    ray_occluded[i] = select(0u, 1u, occluded(ray.origin, ray.direction, ray.t_max, NO_MESH));
}
