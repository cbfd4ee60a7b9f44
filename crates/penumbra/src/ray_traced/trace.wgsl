// Technique ray_traced: S_l at every G-buffer point by shadow rays on the GPU, the estimator
// of penumbra_trace::lights (see there) ray for ray: the same origins and ends
// (penumbra_trace::offset), the same emitter samples from the same PCG32 streams (pcg.wgsl),
// S = Σ T k / Σ k over them, T each ray's transmittance (0 or 1 through opaque scenes). Needs pcg.wgsl, sampling.wgsl and traverse.wgsl; the TRACE_* kinds and
// ONE_BELOW (the largest f32 below 1, as 1 − ε/2) come from Rust.

// `TraceLight`, the light as the tracer samples it, is declared in mod.rs (`GpuTraceLight`,
// gpu_struct!) and composed in front of this file.

@group(1) @binding(0) var<uniform> light: Light;
@group(3) @binding(0) var<uniform> trace: TraceLight;
@group(3) @binding(1) var out_visibility: texture_storage_2d<r32float, write>;
// Mesh lights: three vertices per triangle, and the normalised cumulative areas.
@group(3) @binding(2) var<storage, read> emitter_triangles: array<vec4<f32>>;
@group(3) @binding(3) var<storage, read> emitter_cdf: array<f32>;

// ε(p) of RayOffset::epsilon with this scene's floor.
fn offset_epsilon(p: vec3<f32>) -> f32 {
    return offset_epsilon_with(p, trace.offset_floor);
}

// The transmittance of the segment from `origin` to just before `ray_end`
// (RayOffset::segment) through everything but mesh `skip_mesh` (NO_MESH: through everything);
// 1 where the segment is empty.
fn segment_transmittance(origin: vec3<f32>, ray_end: vec3<f32>, skip_mesh: u32) -> f32 {
    let direction = ray_end - origin;
    let t_max = 1.0 - offset_epsilon(ray_end) / sqrt(dot(direction, direction));
    if t_max > 0.0 {
        return shadow_transmittance(origin, direction, t_max, skip_mesh);
    }
    return 1.0;
}

// sampling::stratified_2d: sample `index` of trace.samples in [0, 1)².
fn stratified_2d(index: u32, rng: ptr<function, Pcg32>) -> vec2<f32> {
    return stratified_2d_grid(index, trace.grid, rng);
}

// One emitter sample as lights::EmitterSample: the point, its unit normal, whether its
// emitting side faces the receiver, and where the shadow ray ends.
struct EmitterSample {
    q: vec3<f32>,
    normal: vec3<f32>,
    emits_toward: bool,
    ray_end: vec3<f32>,
};

fn planar_sample(p: vec3<f32>, q: vec3<f32>, front: vec3<f32>) -> EmitterSample {
    let h = dot(p - q, front);
    return EmitterSample(q, front, h > 0.0 || (trace.two_sided != 0u && h < 0.0), q);
}

// lights::sphere_entry: where the segment from p toward q first meets the sphere.
fn sphere_entry(p: vec3<f32>, q: vec3<f32>) -> vec3<f32> {
    let w = normalize_or_zero(q - p);
    let oc = p - trace.center;
    let b = dot(w, oc);
    let discriminant = max(b * b - (dot(oc, oc) - trace.radius * trace.radius), 0.0);
    return p + w * (-b - sqrt(discriminant));
}

// A disk's frame: for a disk light the light's own, for a sphere the silhouette's.
struct Disk {
    center: vec3<f32>,
    normal: vec3<f32>,
    radius: f32,
    tangent: vec3<f32>,
    bitangent: vec3<f32>,
};

fn disk_sample(disk: Disk, index: u32, rng: ptr<function, Pcg32>) -> vec3<f32> {
    let d = disk.radius * concentric_disk(stratified_2d(index, rng));
    return disk.center + d.x * disk.tangent + d.y * disk.bitangent;
}

// The first index whose cumulative area exceeds u (Rust's partition_point(|c| c <= u)).
fn mesh_triangle(u: f32) -> u32 {
    var low = 0u;
    var high = trace.triangle_count;
    while low < high {
        let middle = (low + high) / 2u;
        if emitter_cdf[trace.first_triangle + middle] <= u {
            low = middle + 1u;
        } else {
            high = middle;
        }
    }
    return min(low, trace.triangle_count - 1u);
}

fn emitter_sample(p: vec3<f32>, disk: Disk, index: u32, rng: ptr<function, Pcg32>) -> EmitterSample {
    switch trace.kind {
        case TRACE_RECT: {
            let u = 2.0 * stratified_2d(index, rng) - vec2<f32>(1.0);
            return planar_sample(p, trace.center + u.x * trace.u_axis + u.y * trace.v_axis, trace.normal);
        }
        case TRACE_DISK: {
            return planar_sample(p, disk_sample(disk, index, rng), disk.normal);
        }
        case TRACE_SPHERE: {
            let q = disk_sample(disk, index, rng);
            // A sphere emits outward everywhere: every silhouette sample faces the receiver.
            return EmitterSample(q, disk.normal, true, sphere_entry(p, q));
        }
        default: {
            // Mesh: a triangle by area (stratified), then a uniform point on it.
            let u = min((f32(index) + pcg_next_f32(rng)) / f32(trace.samples), ONE_BELOW);
            let first = 3u * (trace.first_triangle + mesh_triangle(u));
            let b_x = pcg_next_f32(rng);
            let s = sqrt(b_x);
            let b_y = pcg_next_f32(rng);
            let b = vec2<f32>(s * (1.0 - b_y), s * b_y);
            let v0 = emitter_triangles[first].xyz;
            let e1 = emitter_triangles[first + 1u].xyz - v0;
            let e2 = emitter_triangles[first + 2u].xyz - v0;
            return planar_sample(p, v0 + b.x * e1 + b.y * e2, normalize_or_zero(cross(e1, e2)));
        }
    }
}

// S_l of an area light at (p, n) with shadow rays from `origin` (PreparedLight::estimate_area).
fn area_visibility(p: vec3<f32>, n: vec3<f32>, origin: vec3<f32>, pixel_index: u32) -> f32 {
    var disk = Disk(trace.center, trace.normal, trace.radius, trace.u_axis, trace.v_axis);
    if trace.kind == TRACE_SPHERE {
        // The silhouette disk (radiometry::sphere_silhouette_disk); inside the sphere, dark.
        let to_center = trace.center - p;
        let d2 = dot(to_center, to_center);
        let r2 = trace.radius * trace.radius;
        if d2 <= r2 {
            return 0.0;
        }
        let d = sqrt(d2);
        let axis = to_center / d;
        let tangent2 = d2 - r2;
        let basis = orthonormal_pair(-axis);
        disk = Disk(p + axis * (tangent2 / d), -axis, trace.radius * sqrt(tangent2) / d, basis[0], basis[1]);
    }
    if trace.kind == TRACE_MESH && !(trace.area > 0.0) {
        return 0.0;
    }
    var rng = pcg_for_key(trace.seed, pixel_index, trace.slot, 0u);
    var counted = 0u;
    var transmitted = 0.0;
    var shadowed = 0.0;
    var unshadowed = 0.0;
    for (var i = 0u; i < trace.samples; i++) {
        let s = emitter_sample(p, disk, i, &rng);
        let to_q = s.q - p;
        let r2 = dot(to_q, to_q);
        let cos_receiver = dot(n, to_q);
        if !s.emits_toward || cos_receiver <= 0.0 || r2 <= 0.0 {
            continue;
        }
        // cos θ · cos θ' / r² with both cosines still scaled by r: divide by r⁴.
        let k = cos_receiver * abs(dot(s.normal, to_q)) / (r2 * r2);
        counted++;
        unshadowed += k;
        let t = segment_transmittance(origin, s.ray_end, trace.own_mesh);
        transmitted += t;
        shadowed += t * k;
    }
    if counted == 0u {
        return 0.0;
    }
    if unshadowed > 0.0 {
        return min(shadowed / unshadowed, 1.0);
    }
    return transmitted / f32(counted);
}

@compute @workgroup_size(8, 8)
fn cs_trace(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= frame.width || id.y >= frame.height {
        return;
    }
    let start = screen_point(light, id.xy);
    var s = start.s;
    if !start.known {
        let surface = start.surface;
        let p = surface.ws_position;
        // The reference normalises the G-buffer normal for everything but the shadow point.
        let n = normalize_or_zero(surface.ws_normal);
        let origin = shadow_point(surface) + n * offset_epsilon(shadow_point(surface));
        switch trace.kind {
            case TRACE_DIRECTIONAL: {
                let to_light = -trace.normal;
                if dot(n, to_light) > 0.0 {
                    s = shadow_transmittance(origin, to_light, trace.infinity, NO_MESH);
                } else {
                    s = 0.0;
                }
            }
            case TRACE_POSITIONAL: {
                if dot(n, trace.center - p) > 0.0 {
                    s = segment_transmittance(origin, trace.center, NO_MESH);
                } else {
                    s = 0.0;
                }
            }
            default: {
                s = area_visibility(p, n, origin, id.y * frame.width + id.x);
            }
        }
    }
    textureStore(out_visibility, id.xy, vec4<f32>(s, 0.0, 0.0, 0.0));
}
