// Shadow rays against penumbra-trace's BVH on the GPU: the same 4-wide nodes, the same packs
// of four triangles, the same robust slab test (Ize 2013) and the same watertight two-sided
// triangle test (Woop, Benthin & Wald 2013) as the CPU (penumbra_trace::bvh), one invocation
// per ray. `shadow_transmittance` is the one entry point (`occluded` its opaque answer): an
// adapter with hardware ray queries would answer it with a ray query and an any-hit shader
// instead. Group 2 is the BVH (ray_traced::gpu_bvh) and the surfaces rays cross
// (ray_traced::surfaces); the constants (LEAF_*, NO_ROOT, STACK_SIZE, ROBUST_FAR, F32_MAX,
// NO_MESH, OPAQUE_SURFACE, SURFACE_*, MATERIAL_WORDS) come from Rust.

// The scene has surfaces that let light through (cut-outs, translucent ones): a hit on them
// multiplies the ray's transmittance and the walk goes on. Without, the first hit ends it.
override TRANSLUCENT: bool = false;

struct BvhInfo {
    root: u32,
    // 1 once any walk has run out of stack (then its answer is not to be trusted).
    overflowed: atomic<u32>,
};

// Node i is nodes[4i ..< 4i + 4] (ray_traced::quantize::QuantizedNode): its grid origin and
// step exponents with the mask of used lanes, its six quantised plane rows (min x, min y,
// min z, max x, max y, max z; a byte per lane), and its child references. Pack p's triangles
// are pack_vertex_k[3p ..< 3p + 3] for their vertex k (row `axis`: that coordinate of each
// lane's vertex k), the scene mesh of each lane pack_meshes[p] (NO_MESH where unused). Three
// tables of 48 bytes a pack rather than one of 144, so that one storage binding (lavapipe's
// 128 MiB) holds 11M triangles, not 3.7M.
@group(2) @binding(0) var<storage, read> nodes: array<vec4<u32>>;
@group(2) @binding(1) var<storage, read> pack_vertex_0: array<vec4<f32>>;
@group(2) @binding(2) var<storage, read> pack_meshes: array<vec4<u32>>;
@group(2) @binding(3) var<storage, read_write> bvh_info: BvhInfo;
@group(2) @binding(4) var<storage, read> pack_vertex_1: array<vec4<f32>>;
@group(2) @binding(5) var<storage, read> pack_vertex_2: array<vec4<f32>>;
// ray_traced::surfaces::SurfaceTable: words 0..4 are where its sections start (per mesh its
// material or OPAQUE_SURFACE; per material MATERIAL_WORDS words; per pack 24 words of lane
// texture coordinates; texels' alpha, four bytes a word).
@group(2) @binding(6) var<storage, read> surface_words: array<u32>;

// `vertex` is a constant at every call (shear_vertex's), so the switch folds away.
fn pack_row(pack: u32, vertex: u32, axis: u32) -> vec4<f32> {
    let i = 3u * pack + axis;
    switch vertex {
        case 0u: {
            return pack_vertex_0[i];
        }
        case 1u: {
            return pack_vertex_1[i];
        }
        default: {
            return pack_vertex_2[i];
        }
    }
}

// The four lanes' planes of one row: origin + q · 2^e, exact but for one rounding.
fn plane_row(row: u32, origin: f32, step: f32) -> vec4<f32> {
    let q = (vec4<u32>(row) >> vec4<u32>(0u, 8u, 16u, 24u)) & vec4<u32>(0xffu);
    return vec4<f32>(origin) + vec4<f32>(q) * step;
}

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
// Everything a lane would otherwise pick by a per-lane index is picked once here: SIMD
// implementations (llvmpipe) turn a dynamic vector index into a chain of selects.
struct TraceRay {
    origin: vec3<f32>,
    // The axis permutation that makes the largest direction component z.
    kx: u32,
    ky: u32,
    kz: u32,
    // The origin's coordinates in that order.
    permuted_origin: vec3<f32>,
    // The shear constants.
    shear: vec3<f32>,
    inv_direction: vec3<f32>,
    // Per axis, whether the ray enters a box at its minimum (else at its maximum).
    forward: vec3<bool>,
};

fn pick(v: vec3<f32>, k: u32) -> f32 {
    return select(select(v.x, v.y, k == 1u), v.z, k == 2u);
}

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
    if pick(direction, kz) < 0.0 {
        let t = kx;
        kx = ky;
        ky = t;
    }
    let sz = 1.0 / pick(direction, kz);
    // A zero component: the largest finite value keeps (bound − origin) · inv finite.
    let raw = vec3<f32>(1.0) / direction;
    let inv = select(select(vec3<f32>(-F32_MAX), vec3<f32>(F32_MAX), raw > vec3<f32>(0.0)), raw, abs(raw) <= vec3<f32>(F32_MAX));
    let forward = inv >= vec3<f32>(0.0);
    let permuted = vec3<f32>(pick(origin, kx), pick(origin, ky), pick(origin, kz));
    let shear = vec3<f32>(pick(direction, kx) * sz, pick(direction, ky) * sz, sz);
    return TraceRay(origin, kx, ky, kz, permuted, shear, inv, forward);
}

// One vertex of a pack's four triangles, translated to the ray origin and sheared so the ray
// runs along +z.
struct Sheared {
    x: vec4<f32>,
    y: vec4<f32>,
    z: vec4<f32>,
};

fn shear_vertex(ray: TraceRay, p: u32, vertex: u32) -> Sheared {
    let o = ray.permuted_origin;
    let z = pack_row(p, vertex, ray.kz) - vec4<f32>(o.z);
    let x = (pack_row(p, vertex, ray.kx) - vec4<f32>(o.x)) - ray.shear.x * z;
    let y = (pack_row(p, vertex, ray.ky) - vec4<f32>(o.y)) - ray.shear.y * z;
    return Sheared(x, y, z);
}

// Pack hits: the mask of lanes hit in (0, t_max], and what their barycentrics come from
// (packs::PackHits).
struct PackHits {
    mask: u32,
    // Lanes hit exactly on an edge or vertex that their triangle does not own (owns_ties):
    // another triangle there counts the crossing. Found only with TRANSLUCENT.
    unowned: u32,
    v: vec4<f32>,
    w: vec4<f32>,
    det: vec4<f32>,
};

// Per lane, whether the zero edge p → q (reversed where `forward` is false) is owned: it runs
// up in the sheared frame, or along it toward −x (penumbra_trace::triangle::owns_ties).
fn owns_edge(p: Sheared, q: Sheared, forward: vec4<bool>) -> vec4<bool> {
    let from_x = select(q.x, p.x, forward);
    let from_y = select(q.y, p.y, forward);
    let to_x = select(p.x, q.x, forward);
    let to_y = select(p.y, q.y, forward);
    return (to_y > from_y) | ((to_y == from_y) & (to_x < from_x));
}

fn bits(lanes: vec4<bool>) -> u32 {
    let b = select(vec4<u32>(0u), vec4<u32>(1u, 2u, 4u, 8u), lanes);
    return b.x | b.y | b.z | b.w;
}

// The first `lanes` triangles of pack `p` against the ray (packs::intersect_pack).
fn pack_hits(ray: TraceRay, p: u32, lanes: u32, t_max: f32) -> PackHits {
    let a = shear_vertex(ray, p, 0u);
    let b = shear_vertex(ray, p, 1u);
    let c = shear_vertex(ray, p, 2u);
    let u = difference_of_products(c.x, b.y, c.y, b.x);
    let v = difference_of_products(a.x, c.y, a.y, c.x);
    let w = difference_of_products(b.x, a.y, b.y, a.x);
    let zero = vec4<f32>(0.0);
    let negative = (u < zero) | (v < zero) | (w < zero);
    let positive = (u > zero) | (v > zero) | (w > zero);
    let det = u + v + w;
    let t_scaled = ray.shear.z * (u * a.z + v * b.z + w * c.z);
    let flip = det < zero;
    let t_signed = select(t_scaled, -t_scaled, flip);
    let det_abs = select(det, -det, flip);
    let ok = !(negative & positive) & (det != zero) & (t_signed > zero) & (t_signed <= t_max * det_abs);
    let mask = bits(ok) & ((1u << lanes) - 1u);
    var unowned = 0u;
    if TRANSLUCENT {
        // A ray through an edge or vertex hits every triangle there; exactly one owns it, so a
        // translucent surface attenuates the ray once (the CPU's top-left rule, same bits).
        let zu = u == zero;
        let zv = v == zero;
        let zw = w == zero;
        if (bits(zu | zv | zw) & mask) != 0u {
            let owned = (!zu | owns_edge(b, c, positive)) & (!zv | owns_edge(c, a, positive)) & (!zw | owns_edge(a, b, positive));
            unowned = bits(!owned) & mask;
        }
    }
    return PackHits(mask, unowned, v, w, det);
}

fn lane_of(v: vec4<f32>, lane: u32) -> f32 {
    return select(select(select(v.x, v.y, lane == 1u), v.z, lane == 2u), v.w, lane == 3u);
}

fn lane_of_u32(v: vec4<u32>, lane: u32) -> u32 {
    return select(select(select(v.x, v.y, lane == 1u), v.z, lane == 2u), v.w, lane == 3u);
}

// texture.rs's wrap_index: `i` into 0..n (SURFACE wraps: 0 repeat, 1 clamp, 2 mirrored).
fn wrap_index(i: i32, n: i32, wrap: u32) -> u32 {
    if wrap == 1u {
        return u32(clamp(i, 0, n - 1));
    }
    if wrap == 2u {
        let t = ((i % (2 * n)) + 2 * n) % (2 * n);
        return u32(select(t, 2 * n - 1 - t, t >= n));
    }
    return u32(((i % n) + n) % n);
}

// The alpha of texel (x, y) of the image whose texels start at word `first`.
fn texel_alpha(first: u32, width: u32, x: u32, y: u32) -> f32 {
    let index = y * width + x;
    let word = surface_words[surface_words[3] + first + index / 4u];
    return f32((word >> (8u * (index % 4u))) & 0xffu) / 255.0;
}

// TextureRef::sample_alpha: level 0, the magnification filter, at the untransformed `uv`.
fn sample_alpha(m: u32, uv: vec2<f32>) -> f32 {
    let first = surface_words[m + 4u];
    let size = vec2<u32>(surface_words[m + 5u], surface_words[m + 6u]);
    let wrap = vec2<u32>(surface_words[m + 7u], surface_words[m + 8u]);
    let x_axis = bitcast<vec2<f32>>(vec2<u32>(surface_words[m + 10u], surface_words[m + 11u]));
    let y_axis = bitcast<vec2<f32>>(vec2<u32>(surface_words[m + 12u], surface_words[m + 13u]));
    let translation = bitcast<vec2<f32>>(vec2<u32>(surface_words[m + 14u], surface_words[m + 15u]));
    let st = (x_axis * uv.x + y_axis * uv.y) + translation;
    let n = vec2<i32>(size);
    var x = st.x * f32(size.x);
    var y = st.y * f32(size.y);
    if surface_words[m + 9u] == 0u {
        return texel_alpha(first, size.x, wrap_index(i32(floor(x)), n.x, wrap.x), wrap_index(i32(floor(y)), n.y, wrap.y));
    }
    x = x - 0.5;
    y = y - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let xs = vec2<u32>(wrap_index(i32(x0), n.x, wrap.x), wrap_index(i32(x0) + 1, n.x, wrap.x));
    let ys = vec2<u32>(wrap_index(i32(y0), n.y, wrap.y), wrap_index(i32(y0) + 1, n.y, wrap.y));
    var sum = 0.0;
    sum = sum + (1.0 - fx) * (1.0 - fy) * texel_alpha(first, size.x, xs.x, ys.x);
    sum = sum + fx * (1.0 - fy) * texel_alpha(first, size.x, xs.y, ys.x);
    sum = sum + (1.0 - fx) * fy * texel_alpha(first, size.x, xs.x, ys.y);
    sum = sum + fx * fy * texel_alpha(first, size.x, xs.y, ys.y);
    return sum;
}

// Scene::transmittance_at for lane `lane` of pack `p` at its hit (hits.v, hits.w over hits.det).
fn lane_transmittance(p: u32, lane: u32, hits: PackHits) -> f32 {
    let material = surface_words[surface_words[0] + lane_of_u32(pack_meshes[p], lane)];
    if material == OPAQUE_SURFACE {
        return 0.0;
    }
    let m = surface_words[1] + MATERIAL_WORDS * material;
    let kind = surface_words[m];
    let value = bitcast<f32>(surface_words[m + 1u]);
    if kind == SURFACE_UNIFORM {
        return value;
    }
    let inv_det = 1.0 / lane_of(hits.det, lane);
    let b1 = lane_of(hits.v, lane) * inv_det;
    let b2 = lane_of(hits.w, lane) * inv_det;
    let row = surface_words[2] + 24u * p + lane;
    let uv0 = bitcast<vec2<f32>>(vec2<u32>(surface_words[row], surface_words[row + 4u]));
    let uv1 = bitcast<vec2<f32>>(vec2<u32>(surface_words[row + 8u], surface_words[row + 12u]));
    let uv2 = bitcast<vec2<f32>>(vec2<u32>(surface_words[row + 16u], surface_words[row + 20u]));
    let uv = uv0 * (1.0 - b1 - b2) + uv1 * b1 + uv2 * b2;
    let alpha = value * sample_alpha(m, uv);
    if kind == SURFACE_MASK {
        return select(1.0, 0.0, alpha >= bitcast<f32>(surface_words[m + 2u]));
    }
    return clamp(1.0 - alpha, 0.0, 1.0);
}

// The product of the transmittances of the lanes of `mask` in lane order.
fn pack_transmittance(p: u32, mask: u32, hits: PackHits) -> f32 {
    var product = 1.0;
    var rest = mask;
    while rest != 0u {
        let lane = firstTrailingBit(rest);
        rest &= rest - 1u;
        let factor = lane_transmittance(p, lane, hits);
        // A factor that is not positive blocks, owned or not: blockers stay watertight.
        if !(factor > 0.0) {
            return 0.0;
        }
        if ((hits.unowned >> lane) & 1u) == 0u {
            product *= factor;
        }
    }
    return product;
}

// Whether any triangle not of mesh `skip_mesh` (NO_MESH: none skipped) lies on
// origin + t · direction for t in (0, t_max], every surface blocking: the opaque shadow ray,
// as `penumbra bench rays` and the robustness tests trace it (TRANSLUCENT unset).
fn occluded(origin: vec3<f32>, direction: vec3<f32>, t_max: f32, skip_mesh: u32) -> bool {
    return shadow_transmittance(origin, direction, t_max, skip_mesh) == 0.0;
}

// The product of the transmittances of the triangles not of mesh `skip_mesh` on
// origin + t · direction for t in (0, t_max], in the CPU's walk order (nearest child first,
// the others pushed in lane order; a leaf's packs and lanes in order): 0 at the first opaque
// hit, and every hit is opaque unless TRANSLUCENT.
fn shadow_transmittance(origin: vec3<f32>, direction: vec3<f32>, t_max: f32, skip_mesh: u32) -> f32 {
    let root = bvh_info.root;
    // `t_max > 0` is false for NaN too.
    if root == NO_ROOT || !(t_max > 0.0) {
        return 1.0;
    }
    let ray = trace_ray(origin, direction);
    let o = ray.origin;
    let inv = ray.inv_direction;
    var stack: array<u32, STACK_SIZE>;
    var sp = 0u;
    var current = root;
    var transmitted = 1.0;
    loop {
        if (current & LEAF_BIT) != 0u {
            let first = current & LEAF_START_MASK;
            let count = ((current & ~LEAF_BIT) >> LEAF_COUNT_SHIFT) + 1u;
            for (var k = 0u; 4u * k < count; k++) {
                let hits = pack_hits(ray, first + k, min(count - 4u * k, 4u), t_max);
                var mask = hits.mask;
                if skip_mesh != NO_MESH && mask != 0u {
                    let own = pack_meshes[first + k] == vec4<u32>(skip_mesh);
                    mask &= ~(select(0u, 1u, own.x) | select(0u, 2u, own.y) | select(0u, 4u, own.z) | select(0u, 8u, own.w));
                }
                if mask != 0u {
                    if !TRANSLUCENT {
                        return 0.0;
                    }
                    transmitted *= pack_transmittance(first + k, mask, hits);
                    if transmitted == 0.0 {
                        return 0.0;
                    }
                }
            }
        } else {
            // The four child boxes at once (traverse::BoxRay::slab4), decoded from the grid.
            let head = nodes[4u * current];
            let rows_a = nodes[4u * current + 1u];
            let rows_b = nodes[4u * current + 2u];
            let origin_grid = bitcast<vec3<f32>>(head.xyz);
            let steps = bitcast<vec3<f32>>(((vec3<u32>(head.w) >> vec3<u32>(0u, 8u, 16u)) & vec3<u32>(0xffu)) << vec3<u32>(23u));
            let used = ((vec4<u32>(head.w) >> vec4<u32>(24u, 25u, 26u, 27u)) & vec4<u32>(1u)) != vec4<u32>(0u);
            let fw = ray.forward;
            // Rows: rows_a = (min x, min y, min z, max x), rows_b = (max y, max z, -, -).
            let tx0 = (plane_row(select(rows_a.w, rows_a.x, fw.x), origin_grid.x, steps.x) - vec4<f32>(o.x)) * inv.x;
            let tx1 = (plane_row(select(rows_a.x, rows_a.w, fw.x), origin_grid.x, steps.x) - vec4<f32>(o.x)) * inv.x;
            let ty0 = (plane_row(select(rows_b.x, rows_a.y, fw.y), origin_grid.y, steps.y) - vec4<f32>(o.y)) * inv.y;
            let ty1 = (plane_row(select(rows_a.y, rows_b.x, fw.y), origin_grid.y, steps.y) - vec4<f32>(o.y)) * inv.y;
            let tz0 = (plane_row(select(rows_b.y, rows_a.z, fw.z), origin_grid.z, steps.z) - vec4<f32>(o.z)) * inv.z;
            let tz1 = (plane_row(select(rows_a.z, rows_b.y, fw.z), origin_grid.z, steps.z) - vec4<f32>(o.z)) * inv.z;
            let t_near = max(max(max(vec4<f32>(0.0), tx0), ty0), tz0);
            let t_far = min(min(min(vec4<f32>(t_max), tx1 * ROBUST_FAR), ty1 * ROBUST_FAR), tz1 * ROBUST_FAR);
            let hit = used & (t_near <= t_far);
            if any(hit) {
                // The nearest hit child next (the first of equals, as on the CPU), the others
                // onto the stack.
                var nearest = 0u;
                var nearest_t = t_near.x;
                if !hit.x {
                    nearest = 4u;
                }
                if hit.y && (nearest == 4u || t_near.y < nearest_t) {
                    nearest = 1u;
                    nearest_t = t_near.y;
                }
                if hit.z && (nearest == 4u || t_near.z < nearest_t) {
                    nearest = 2u;
                    nearest_t = t_near.z;
                }
                if hit.w && (nearest == 4u || t_near.w < nearest_t) {
                    nearest = 3u;
                }
                let children = nodes[4u * current + 3u];
                let others = hit & (vec4<u32>(0u, 1u, 2u, 3u) != vec4<u32>(nearest));
                let pushes = dot(select(vec4<u32>(0u), vec4<u32>(1u), others), vec4<u32>(1u));
                if sp + pushes > STACK_SIZE {
                    // Cannot happen with the stack sized from the BVH (FlatBvh::stack_entries);
                    // a smaller one is flagged, and the flag turns into an error.
                    atomicStore(&bvh_info.overflowed, 1u);
                    return 0.0;
                }
                if others.x {
                    stack[sp] = children.x;
                    sp++;
                }
                if others.y {
                    stack[sp] = children.y;
                    sp++;
                }
                if others.z {
                    stack[sp] = children.z;
                    sp++;
                }
                if others.w {
                    stack[sp] = children.w;
                    sp++;
                }
                current = select(select(select(children.x, children.y, nearest == 1u), children.z, nearest == 2u), children.w, nearest == 3u);
                continue;
            }
        }
        if sp == 0u {
            return transmitted;
        }
        sp--;
        current = stack[sp];
    }
    return transmitted;
}
