// Shadow rays against penumbra-trace's BVH on the GPU: the same 4-wide nodes, the same packs
// of four triangles, the same robust slab test (Ize 2013) and the same watertight two-sided
// triangle test (Woop, Benthin & Wald 2013) as the CPU (penumbra_trace::bvh), one invocation
// per ray. `occluded` is the one entry point: an adapter with hardware ray queries would
// answer it with a ray query instead. Group 2 is the BVH (ray_traced::gpu_bvh); the constants
// (LEAF_*, NO_ROOT, STACK_SIZE, ROBUST_FAR, F32_MAX, NO_MESH) come from Rust.

struct Node {
    // Rows min x, min y, min z, max x, max y, max z of the four child boxes.
    bounds: array<vec4<f32>, 6>,
    children: vec4<u32>,
};

struct Pack {
    // Row 3 · vertex + axis: that coordinate of each lane's vertex.
    rows: array<vec4<f32>, 9>,
};

struct BvhInfo {
    root: u32,
    // 1 once any walk has run out of stack (then its answer is not to be trusted).
    overflowed: atomic<u32>,
};

@group(2) @binding(0) var<storage, read> nodes: array<Node>;
@group(2) @binding(1) var<storage, read> packs: array<Pack>;
// The scene mesh of each lane (NO_MESH where unused).
@group(2) @binding(2) var<storage, read> pack_meshes: array<vec4<u32>>;
@group(2) @binding(3) var<storage, read_write> bvh_info: BvhInfo;

// a · b − c · d with its sign exact (Kahan's algorithm: the rounding error of c · d is
// recovered exactly by a fused multiply-add). A ray through an edge shared by two triangles
// evaluates the edge function on the same two sheared vertices in both, with the products'
// roles swapped; exact signs make the two values opposite, so the ray hits one of them (the
// CPU gets the same property from plain f32 with an exact f64 recomputation of zeros).
fn difference_of_products(a: vec4<f32>, b: vec4<f32>, c: vec4<f32>, d: vec4<f32>) -> vec4<f32> {
    let cd = c * d;
    let error = fma(-c, d, cd);
    return fma(a, b, -cd) + error;
}

// A ray as the triangle and box tests use it (triangle::WatertightRay, traverse::BoxRay).
struct TraceRay {
    origin: vec3<f32>,
    // The axis permutation that makes the largest direction component z.
    kx: u32,
    ky: u32,
    kz: u32,
    // The shear constants.
    shear: vec3<f32>,
    inv_direction: vec3<f32>,
};

fn trace_ray(origin: vec3<f32>, direction: vec3<f32>) -> TraceRay {
    let a = abs(direction);
    var kz = 2u;
    if a.x > a.y {
        if a.x > a.z { kz = 0u; }
    } else if a.y > a.z {
        kz = 1u;
    }
    var kx = (kz + 1u) % 3u;
    var ky = (kx + 1u) % 3u;
    // Keeps the projected triangle's winding, as on the CPU.
    if direction[kz] < 0.0 {
        let t = kx;
        kx = ky;
        ky = t;
    }
    let sz = 1.0 / direction[kz];
    var inv = vec3<f32>(1.0) / direction;
    // A zero component: the largest finite value keeps (bound − origin) · inv finite.
    for (var axis = 0u; axis < 3u; axis++) {
        if !(abs(inv[axis]) <= F32_MAX) {
            inv[axis] = select(-F32_MAX, F32_MAX, inv[axis] > 0.0);
        }
    }
    return TraceRay(origin, kx, ky, kz, vec3<f32>(direction[kx] * sz, direction[ky] * sz, sz), inv);
}

// Mask of the first `lanes` triangles of pack `p` hit in (0, t_max] (packs::intersect_pack).
fn pack_hits(ray: TraceRay, p: u32, lanes: u32, t_max: f32) -> u32 {
    let o = ray.origin;
    var x: array<vec4<f32>, 3>;
    var y: array<vec4<f32>, 3>;
    var z: array<vec4<f32>, 3>;
    for (var v = 0u; v < 3u; v++) {
        let zv = packs[p].rows[3u * v + ray.kz] - vec4<f32>(o[ray.kz]);
        z[v] = zv;
        x[v] = (packs[p].rows[3u * v + ray.kx] - vec4<f32>(o[ray.kx])) - ray.shear.x * zv;
        y[v] = (packs[p].rows[3u * v + ray.ky] - vec4<f32>(o[ray.ky])) - ray.shear.y * zv;
    }
    let u = difference_of_products(x[2], y[1], y[2], x[1]);
    let v = difference_of_products(x[0], y[2], y[0], x[2]);
    let w = difference_of_products(x[1], y[0], y[1], x[0]);
    let zero = vec4<f32>(0.0);
    let negative = (u < zero) | (v < zero) | (w < zero);
    let positive = (u > zero) | (v > zero) | (w > zero);
    let det = u + v + w;
    let t_scaled = ray.shear.z * (u * z[0] + v * z[1] + w * z[2]);
    let flip = det < zero;
    let t_signed = select(t_scaled, -t_scaled, flip);
    let det_abs = select(det, -det, flip);
    let ok = !(negative & positive) & (det != zero) & (t_signed > zero) & (t_signed <= t_max * det_abs);
    var mask = 0u;
    for (var lane = 0u; lane < lanes; lane++) {
        if ok[lane] {
            mask |= 1u << lane;
        }
    }
    return mask;
}

// Whether any triangle not of mesh `skip_mesh` (NO_MESH: none skipped) lies on
// origin + t · direction for t in (0, t_max]: the shadow-ray query, any hit, early exit.
fn occluded(origin: vec3<f32>, direction: vec3<f32>, t_max: f32, skip_mesh: u32) -> bool {
    let root = bvh_info.root;
    // `t_max > 0` is false for NaN too.
    if root == NO_ROOT || !(t_max > 0.0) {
        return false;
    }
    let ray = trace_ray(origin, direction);
    var near_row: vec3<u32>;
    var far_row: vec3<u32>;
    for (var axis = 0u; axis < 3u; axis++) {
        let forward = ray.inv_direction[axis] >= 0.0;
        near_row[axis] = select(axis + 3u, axis, forward);
        far_row[axis] = select(axis, axis + 3u, forward);
    }
    var stack: array<u32, STACK_SIZE>;
    var sp = 0u;
    var current = root;
    loop {
        if (current & LEAF_BIT) != 0u {
            let first = current & LEAF_START_MASK;
            let count = ((current & ~LEAF_BIT) >> LEAF_COUNT_SHIFT) + 1u;
            for (var k = 0u; 4u * k < count; k++) {
                var mask = pack_hits(ray, first + k, min(count - 4u * k, 4u), t_max);
                if skip_mesh != NO_MESH {
                    let meshes = pack_meshes[first + k];
                    for (var lane = 0u; lane < 4u; lane++) {
                        if meshes[lane] == skip_mesh {
                            mask &= ~(1u << lane);
                        }
                    }
                }
                if mask != 0u {
                    return true;
                }
            }
        } else {
            // The four child boxes at once (traverse::BoxRay::slab4).
            var t_near = vec4<f32>(0.0);
            var t_far = vec4<f32>(t_max);
            for (var axis = 0u; axis < 3u; axis++) {
                let o = ray.origin[axis];
                let inv = ray.inv_direction[axis];
                let t0 = (nodes[current].bounds[near_row[axis]] - vec4<f32>(o)) * inv;
                let t1 = (nodes[current].bounds[far_row[axis]] - vec4<f32>(o)) * inv;
                t_near = max(t_near, t0);
                t_far = min(t_far, t1 * ROBUST_FAR);
            }
            let hit = t_near <= t_far;
            // Nearest hit child next, the others onto the stack.
            var nearest = 4u;
            for (var lane = 0u; lane < 4u; lane++) {
                if hit[lane] && (nearest == 4u || t_near[lane] < t_near[nearest]) {
                    nearest = lane;
                }
            }
            if nearest != 4u {
                let children = nodes[current].children;
                for (var lane = 0u; lane < 4u; lane++) {
                    if hit[lane] && lane != nearest {
                        if sp == STACK_SIZE {
                            // Cannot happen with the stack sized from the BVH (FlatBvh::stack_entries);
                            // a smaller one is flagged, and the flag turns into an error.
                            atomicStore(&bvh_info.overflowed, 1u);
                            return true;
                        }
                        stack[sp] = children[lane];
                        sp++;
                    }
                }
                current = children[nearest];
                continue;
            }
        }
        if sp == 0u {
            return false;
        }
        sp--;
        current = stack[sp];
    }
    return false;
}
