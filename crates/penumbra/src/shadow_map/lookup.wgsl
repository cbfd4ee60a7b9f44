// Technique `shadow_map`, lookup pass: S_l at each G-buffer point from the light's depth atlas.
// Needs common/frame.wgsl, common/lights.wgsl, paraboloid.wgsl and lookup_transmittance.wgsl.
// Depth is reversed-Z (larger is nearer the light), so a receiver is lit where its depth is at
// least the stored caster depth.

// FILTER is one of the generated FILTER_* codes (the `filter` words): FILTER_NONE (hard, one
// texel), FILTER_PCF (TAPS = k² texels on a grid), FILTER_POISSON (TAPS rotated Poisson-disk
// taps), FILTER_HARDWARE (the comparison sampler's 2×2 bilinear), FILTER_PCSS (TAPS-tap
// blocker search, then TAPS Poisson taps over the estimated penumbra), FILTER_VSM and
// FILTER_ESM (the blurred moments of moments.wgsl). LAYOUT_*, MAX_POISSON and ESM_C are
// generated from Rust too (gpu::shared_constants).
override FILTER: u32 = FILTER_NONE;
override TAPS: u32 = 1u;
override RECEIVER_PLANE: bool = true;
// Whether any light's map may be cascades (warp=cascades), so the lookup blends between them.
override CASCADES: bool = true;

// `GpuShadowLight` in gpu.rs.
struct ShadowLight {
    // Per face: texture (u, v, reversed-Z depth) from world, and its inverse; paraboloid
    // faces: light from world and its inverse (the mapping is not a matrix, see to_texture).
    texture_from_world: array<mat4x4<f32>, 6>,
    world_from_texture: array<mat4x4<f32>, 6>,
    // Perspective maps: the light's position.
    ws_position: vec3<f32>,
    // How faces are chosen: LAYOUT_SINGLE one face; LAYOUT_CUBE by the major axis from the
    // light; LAYOUT_CASCADES by view depth; LAYOUT_PARABOLOID by the side of the light's plane.
    face_layout: u32,
    normal_offset_texels: f32,
    // The comparison's relative depth tolerance.
    relative_bias: f32,
    face_texels: f32,
    // Poisson disk or blur radius.
    kernel_radius_texels: f32,
    atlas_texels: vec2<f32>,
    // PCSS: metres for perspective maps, the tangent of the angular diameter for directional ones.
    light_size: f32,
    // Moments depth units per metre (1 / far, or 1 / the scene's extent along a directional
    // light); paraboloids' depth is 1 − depth_per_metre · distance.
    depth_per_metre: f32,
    // Directional: metres along the light from the scene's extent nearest it, dot(plane, (p, 1)).
    depth_plane: vec4<f32>,
    // 1 for perspective maps.
    perspective: u32,
    atlas_columns: u32,
    face_count: u32,
    // The fraction of a cascade blended into the next.
    cascade_blend: f32,
    // Cascades: the view depth where each ends.
    cascade_ends: vec4<f32>,
    // The camera's forward axis (cascade selection; the eye is frame.ws_camera).
    ws_forward: vec3<f32>,
    paraboloid_scale: f32,
    // Unit-disk Poisson taps, two per element.
    poisson: array<vec4<f32>, MAX_POISSON / 2u>,
};

@group(1) @binding(0) var<uniform> light: Light;
@group(2) @binding(0) var<uniform> shadow: ShadowLight;
@group(2) @binding(1) var shadow_atlas: texture_depth_2d;
@group(2) @binding(2) var shadow_compare: sampler_comparison;
// VSM: (d, d²); ESM: exp(c·d); of linear depth d (moments.wgsl), blurred.
@group(2) @binding(3) var shadow_moments: texture_2d<f32>;
// Nearest texels, clamped at the atlas's edge: PCF's textureGather.
@group(2) @binding(4) var shadow_gather: sampler;

// The VSM light-bleeding cut (Lauritzen 07: p below it is bleeding through a nearer caster
// and maps to 0).
const VSM_BLEEDING: f32 = 0.2;

// The layouts this pipeline's lights use, one bit per LAYOUT_* code (shadow_map/mod.rs). With
// one bit, layout_of() is a constant and every branch on it folds away when the pipeline is
// created: llvmpipe runs a branch's code under a mask even where no pixel takes it (the cube
// seam code in every PCF tap of a sun's map: sphere-box-1m at 1080p, PCF 16 lookup 620 → 150 ms).
override LAYOUTS: u32 = 0xfu;

fn layout_of() -> u32 {
    if countOneBits(LAYOUTS) == 1u {
        return firstTrailingBit(LAYOUTS);
    }
    return shadow.face_layout;
}

fn cube_face(d: vec3<f32>) -> u32 {
    let a = abs(d);
    if a.x >= a.y && a.x >= a.z {
        return select(1u, 0u, d.x >= 0.0);
    }
    if a.y >= a.z {
        return select(3u, 2u, d.y >= 0.0);
    }
    return select(5u, 4u, d.z >= 0.0);
}

// The receiver's depth along the camera's forward axis (cascade selection).
fn view_depth(p: vec3<f32>) -> f32 {
    return dot(p - frame.ws_camera.xyz, shadow.ws_forward);
}

// The face that holds world point `p`.
fn face_of(p: vec3<f32>) -> u32 {
    switch layout_of() {
        case LAYOUT_CUBE: {
            return cube_face(p - shadow.ws_position);
        }
        case LAYOUT_PARABOLOID: {
            return select(1u, 0u, (shadow.texture_from_world[0] * vec4<f32>(p, 1.0)).z >= 0.0);
        }
        case LAYOUT_CASCADES: {
            let depth = view_depth(p);
            let last = shadow.face_count - 1u;
            for (var i = 0u; i < last; i++) {
                if depth < shadow.cascade_ends[i] {
                    return i;
                }
            }
            return last;
        }
        default: {
            return 0u;
        }
    }
}

// Cascades: how far (0..1) `p` lies into the blend band at the end of its cascade `face`,
// where the lookup fades into the next cascade; 0 elsewhere.
fn cascade_blend(p: vec3<f32>, face: u32) -> f32 {
    if layout_of() != LAYOUT_CASCADES || face + 1u >= shadow.face_count {
        return 0.0;
    }
    let start = select(0.0, shadow.cascade_ends[max(face, 1u) - 1u], face > 0u);
    let end = shadow.cascade_ends[face];
    let band = shadow.cascade_blend * (end - start);
    return clamp((view_depth(p) - (end - band)) / max(band, 1e-6), 0.0, 1.0);
}

// Where a receiver lands in its face: (u, v, depth), the depth gradient of its tangent plane
// over (u, v), and the face's texel origin in the atlas.
struct Lookup {
    face: u32,
    uvz: vec3<f32>,
    grad: vec2<f32>,
    origin: vec2<f32>,
    // The normal-offset lookup point.
    ws: vec3<f32>,
    // World-space size of one texel at the receiver.
    texel_world: f32,
    // World-space depth change of the receiver's plane across one texel, along the light.
    texel_slope: f32,
    // The receiver's tangent plane through `ws`, (n, −n · ws) (paraboloids' receiver plane).
    ws_plane: vec4<f32>,
};

fn is_paraboloid() -> bool {
    return layout_of() == LAYOUT_PARABOLOID;
}

// Texture coordinates (u, v, reversed-Z depth) of world point `p` in `face`.
fn to_texture(face: u32, p: vec3<f32>) -> vec3<f32> {
    let q = shadow.texture_from_world[face] * vec4<f32>(p, 1.0);
    if is_paraboloid() {
        let xy = paraboloid_from_light(q.xyz, shadow.paraboloid_scale);
        return vec3<f32>(0.5 + 0.5 * xy.x, 0.5 - 0.5 * xy.y, 1.0 - length(q.xyz) * shadow.depth_per_metre);
    }
    return q.xyz / q.w;
}

// A paraboloid face's world-space direction at texture (u, v).
fn paraboloid_ws_direction(face: u32, uv: vec2<f32>) -> vec3<f32> {
    let ls = light_from_paraboloid(vec2<f32>(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y), shadow.paraboloid_scale);
    return (shadow.world_from_texture[face] * vec4<f32>(ls, 0.0)).xyz;
}

// The world point at texture coordinates (u, v, z) of `face`.
fn unproject(face: u32, uvz: vec3<f32>) -> vec3<f32> {
    if is_paraboloid() {
        return shadow.ws_position + paraboloid_ws_direction(face, uvz.xy) * (1.0 - uvz.z) / shadow.depth_per_metre;
    }
    let h = shadow.world_from_texture[face] * vec4<f32>(uvz, 1.0);
    return h.xyz / h.w;
}

// The depth of plane `ws_plane` along a paraboloid face's ray through texture (u, v): exact,
// since the paraboloid maps planes to no plane a gradient could hold. -1 (behind everything)
// where the ray misses the plane.
fn paraboloid_plane_depth(face: u32, ws_plane: vec4<f32>, uv: vec2<f32>) -> f32 {
    let d = paraboloid_ws_direction(face, uv);
    let along = dot(ws_plane.xyz, d);
    let distance = -dot(ws_plane, vec4<f32>(shadow.ws_position, 1.0)) / along;
    return select(-1.0, 1.0 - distance * shadow.depth_per_metre, along < 0.0 && distance > 0.0);
}

// Distance from the light (perspective maps) or along it (directional), in metres.
fn light_depth(p: vec3<f32>) -> f32 {
    if shadow.perspective != 0u {
        return length(p - shadow.ws_position);
    }
    return dot(shadow.depth_plane, vec4<f32>(p, 1.0));
}

fn lookup_at(face: u32, p: vec3<f32>, n: vec3<f32>, to_light: vec3<f32>) -> Lookup {
    let uvz0 = to_texture(face, p);
    // The texel's world size here, the larger of its two sides: warped maps' texels are
    // neither square nor the same size across the map.
    let texel = 1.0 / shadow.face_texels;
    let c = unproject(face, uvz0);
    let texel_world = max(length(unproject(face, uvz0 + vec3<f32>(texel, 0.0, 0.0)) - c), length(unproject(face, uvz0 + vec3<f32>(0.0, texel, 0.0)) - c));
    // Normal offset, scaled by sin θ (none facing the light).
    let cos_theta = clamp(dot(n, to_light), 0.0, 1.0);
    let sin_theta = sqrt(1.0 - cos_theta * cos_theta);
    let offset = shadow.normal_offset_texels * texel_world * sin_theta;
    let ps = p + n * offset;
    let uvz = to_texture(face, ps);
    let ws_plane = vec4<f32>(n, -dot(n, ps));
    // The tangent plane in texture space (planes map to planes under a projective map):
    // π_t = transpose(world_from_texture) π_w, and π_t · (u, v, z, 1) = 0 solves for z.
    let plane_t = transpose(shadow.world_from_texture[face]) * ws_plane;
    var grad = -plane_t.xy / select(plane_t.z, 1e-30, abs(plane_t.z) < 1e-30);
    if is_paraboloid() {
        // Only the hardware filter's 2×2 footprint reads the gradient here: the plane's
        // depth one texel either side (texel_depths evaluates the plane exactly instead).
        let du = vec2<f32>(texel, 0.0);
        let dv = vec2<f32>(0.0, texel);
        grad = vec2<f32>(
            paraboloid_plane_depth(face, ws_plane, uvz.xy + du) - paraboloid_plane_depth(face, ws_plane, uvz.xy - du),
            paraboloid_plane_depth(face, ws_plane, uvz.xy + dv) - paraboloid_plane_depth(face, ws_plane, uvz.xy - dv),
        ) / (2.0 * texel);
    }
    let texel_slope = texel_world * min(sin_theta / max(cos_theta, 1e-4), 10.0);
    return Lookup(face, uvz, grad, face_origin(face), ps, texel_world, texel_slope, ws_plane);
}

// One depth texel a kernel tap reads.
struct Tap {
    // False outside the map: nothing was rendered there, so nothing casts.
    inside: bool,
    // The receiver's depth at the texel, and the caster depth stored there.
    receiver: f32,
    stored: f32,
    // Where the stored depth lies: its face, its texel centre in (u, v) and its atlas texel.
    face: u32,
    uv: vec2<f32>,
    texel: vec2<i32>,
};

fn face_origin(face: u32) -> vec2<f32> {
    let columns = shadow.atlas_columns;
    return vec2<f32>(f32(face % columns), f32(face / columns)) * shadow.face_texels;
}

// The receiver's depth, bias applied, at `centre` (u, v) of `face`, for a receiver at `uvz`
// whose plane `ws_plane` has depth gradient `grad` there (paraboloids evaluate the plane
// itself).
fn receiver_depth(face: u32, grad: vec2<f32>, ws_plane: vec4<f32>, uvz: vec3<f32>, centre: vec2<f32>) -> f32 {
    var z = uvz.z;
    if RECEIVER_PLANE {
        // Only toward the light: where the plane runs on past a crease (a wall meeting the
        // floor) its extension lies behind the other surface and would shadow the wall.
        if is_paraboloid() {
            z = max(z, paraboloid_plane_depth(face, ws_plane, centre));
        } else {
            z = max(z, z + dot(grad, centre - uvz.xy));
        }
    }
    return z * (1.0 + shadow.relative_bias);
}

// Whether texel `texel` (integer coordinates) lies in its face: outside nothing was rendered,
// so nothing casts.
fn inside_face(texel: vec2<f32>) -> bool {
    return all(texel >= vec2<f32>(0.0)) && all(texel < vec2<f32>(shadow.face_texels));
}

// The texel of `face` under `uv`, for a receiver at `uvz` whose plane `ws_plane` has depth
// gradient `grad` there.
fn read_texel(face: u32, grad: vec2<f32>, ws_plane: vec4<f32>, uvz: vec3<f32>, uv: vec2<f32>) -> Tap {
    let size = shadow.face_texels;
    let texel = floor(uv * size);
    let centre = (texel + 0.5) / size;
    let atlas_texel = vec2<i32>(face_origin(face) + texel);
    if !inside_face(texel) {
        return Tap(false, 0.0, 0.0, face, centre, atlas_texel);
    }
    let stored = textureLoad(shadow_atlas, atlas_texel, 0);
    return Tap(true, receiver_depth(face, grad, ws_plane, uvz, centre), stored, face, centre, atlas_texel);
}


// The texel under `uv` (in the receiver's face texture space). A cube's faces are seamless
// for PCSS: past the face's edge the tap's direction from the light is looked up in the face
// that holds it, with the receiver (and its plane) projected into that face, so its wide
// blocker search (up to an eighth of the map) needs no margin there. Every other kernel stays
// inside its face, which is widened by the kernel's reach (`Filter::reach_texels`), so the
// seam code is compiled for PCSS alone: llvmpipe ran it under a mask in every PCF tap
// (sphere-box-point-1m at 1080p, PCF 16 lookup 1020 → 320 ms).
fn texel_depths(l: Lookup, uv: vec2<f32>) -> Tap {
    let outside = any(uv < vec2<f32>(0.0)) || any(uv >= vec2<f32>(1.0));
    if FILTER == FILTER_PCSS && outside && layout_of() == LAYOUT_CUBE {
        // Any depth in (0, 1] is a point in front of the light on the tap's ray.
        let on_ray = unproject(l.face, vec3<f32>(uv, 0.5));
        let face = cube_face(on_ray - shadow.ws_position);
        let m = shadow.texture_from_world[face];
        let tap_q = m * vec4<f32>(on_ray, 1.0);
        let receiver_q = m * vec4<f32>(l.ws, 1.0);
        let plane_t = transpose(shadow.world_from_texture[face]) * l.ws_plane;
        let grad = -plane_t.xy / select(plane_t.z, 1e-30, abs(plane_t.z) < 1e-30);
        return read_texel(face, grad, l.ws_plane, receiver_q.xyz / receiver_q.w, tap_q.xy / tap_q.w);
    }
    return read_texel(l.face, l.grad, l.ws_plane, l.uvz, uv);
}

// 1 where the texel under `uv` does not hide the receiver (times what its translucent casters
// let through), 0 where it does.
fn tap(l: Lookup, uv: vec2<f32>) -> f32 {
    let t = texel_depths(l, uv);
    var s = select(0.0, 1.0, !t.inside || t.receiver >= t.stored);
    if TRANSMITTANCE && t.inside {
        s *= through_translucent(t.texel, t.receiver);
    }
    return s;
}


fn hash(pixel: vec2<u32>) -> f32 {
    var h = pixel.x * 1973u + pixel.y * 9277u + 89173u;
    h = (h << 13u) ^ h;
    h = h * (h * h * 15731u + 789221u) + 1376312589u;
    return f32(h & 0xffffu) / 65536.0;
}

fn poisson_tap(i: u32) -> vec2<f32> {
    let pair = shadow.poisson[i / 2u];
    return select(pair.xy, pair.zw, (i & 1u) == 1u);
}

fn rotation(pixel: vec2<u32>) -> mat2x2<f32> {
    let angle = 6.2831853 * hash(pixel);
    return mat2x2<f32>(cos(angle), sin(angle), -sin(angle), cos(angle));
}

fn poisson_pcf(l: Lookup, rotation: mat2x2<f32>, radius_texels: f32) -> f32 {
    let scale = radius_texels / shadow.face_texels;
    var sum = 0.0;
    for (var i = 0u; i < min(TAPS, MAX_POISSON); i++) {
        sum += tap(l, l.uvz.xy + rotation * poisson_tap(i) * scale);
    }
    return sum / f32(min(TAPS, MAX_POISSON));
}

// The radius in texels, at the map, of the cone from a receiver at depth `receiver` (metres
// from the light, or along it) to the light, cut at depth `at`: where casters at that depth
// can hide part of the light. `texel_world` is a texel's size at the receiver.
fn light_cone_texels(receiver: f32, at: f32, texel_world: f32) -> f32 {
    let size = 0.5 * shadow.light_size * max(receiver - at, 0.0);
    if shadow.perspective != 0u {
        // Perspective: the cone's radius at `at`, size / receiver, over the texel's size
        // there, texel_world · at / receiver.
        return size / (texel_world * max(at, 1e-6));
    }
    return size / texel_world;
}

// PCSS (Fernando 05): the mean depth of the casters found in the light's cone from the
// receiver gives the penumbra width by similar triangles, which sets the PCF radius.
// Blockers are searched at half the receiver's depth, a bound that keeps the search within
// an eighth of the map. Cost: 2 · TAPS depth reads per pixel.
fn pcss(l: Lookup, rotation: mat2x2<f32>) -> f32 {
    let receiver = light_depth(l.ws);
    let texel_world = l.texel_world;
    let max_texels = shadow.face_texels / 8.0;
    let search = clamp(light_cone_texels(receiver, 0.5 * receiver, texel_world), 1.0, max_texels) / shadow.face_texels;
    var blockers = 0.0;
    var depth_sum = 0.0;
    for (var i = 0u; i < min(TAPS, MAX_POISSON); i++) {
        let uv = l.uvz.xy + rotation * poisson_tap(i) * search;
        let t = texel_depths(l, uv);
        if t.inside && t.receiver < t.stored {
            blockers += 1.0;
            depth_sum += light_depth(unproject(t.face, vec3<f32>(t.uv, t.stored)));
        }
    }
    if blockers == 0.0 {
        return centre_transmittance(l);
    }
    let radius = clamp(light_cone_texels(receiver, depth_sum / blockers, texel_world), 1.0, max_texels);
    return poisson_pcf(l, rotation, radius);
}

// Bilinear moments at the point (RG32Float need not be filterable, so four loads).
fn moments_at(l: Lookup) -> vec2<f32> {
    let size = shadow.face_texels;
    let t = clamp(l.uvz.xy * size - 0.5, vec2<f32>(0.0), vec2<f32>(size - 1.001));
    let base = floor(t);
    let f = t - base;
    let p = vec2<i32>(l.origin + base);
    let m00 = textureLoad(shadow_moments, p, 0).xy;
    let m10 = textureLoad(shadow_moments, p + vec2<i32>(1, 0), 0).xy;
    let m01 = textureLoad(shadow_moments, p + vec2<i32>(0, 1), 0).xy;
    let m11 = textureLoad(shadow_moments, p + vec2<i32>(1, 1), 0).xy;
    return mix(mix(m00, m10, f.x), mix(m01, m11, f.x), f.y);
}

// The receiver's linear depth in moments.wgsl's convention, pulled toward the light by how
// far its own plane recedes across the blur kernel (the blurred moments of a sloped receiver
// average depths on both sides of it) and by the relative bias.
fn moments_depth(l: Lookup) -> f32 {
    let per_metre = shadow.depth_per_metre;
    let d = light_depth(l.ws) * per_metre;
    let kernel_slope = l.texel_slope * (shadow.kernel_radius_texels + 1.0) * per_metre;
    return d * (1.0 - 50.0 * shadow.relative_bias) - kernel_slope;
}

fn vsm(l: Lookup) -> f32 {
    let m = moments_at(l);
    let d = moments_depth(l);
    if d <= m.x {
        return 1.0;
    }
    let variance = max(m.y - m.x * m.x, 1e-7);
    let p = variance / (variance + (d - m.x) * (d - m.x));
    return clamp((p - VSM_BLEEDING) / (1.0 - VSM_BLEEDING), 0.0, 1.0);
}

fn esm(l: Lookup) -> f32 {
    return clamp(exp(-ESM_C * moments_depth(l)) * moments_at(l).x, 0.0, 1.0);
}

// PCF (Reeves 87) over a k × k grid of taps one texel apart around the receiver: tap (i, j)
// reads texel first + (i, j), so the kernel is a k × k block of texels, read here in 2 × 2
// gathers (one textureGather instead of four loads; llvmpipe at 1080p, PCF 16 lookup on
// sphere-box-1m's sun 290 → 175 ms, on sphere-box-point-1m's cube 325 → 185 ms). Odd k leaves
// the last row and column of gathers half used. The kernel stays inside its face (the face is
// widened by its reach, `Filter::reach_texels`).
fn pcf_gathered(l: Lookup) -> f32 {
    let size = shadow.face_texels;
    let k = u32(round(sqrt(f32(TAPS))));
    let first = floor(l.uvz.xy * size - 0.5 * f32(k - 1u));
    let blocks = (k + 1u) / 2u;
    var sum = 0.0;
    for (var bj = 0u; bj < blocks; bj++) {
        for (var bi = 0u; bi < blocks; bi++) {
            let base = first + 2.0 * vec2<f32>(f32(bi), f32(bj));
            // Sampled at the block's shared corner, the gather returns texels
            // (0, 1), (1, 1), (1, 0), (0, 0) from `base`, in that order.
            let corner = (l.origin + base + 1.0) / shadow.atlas_texels;
            let stored = textureGather(shadow_atlas, shadow_gather, corner);
            var transmittance = vec4<f32>(1.0);
            var nearest = vec4<f32>(0.0);
            if TRANSMITTANCE {
                if RECEIVERS_TRANSLUCENT {
                    transmittance = textureGather(1, shadow_transmittance, shadow_gather, corner);
                } else {
                    transmittance = textureGather(0, shadow_transmittance, shadow_gather, corner);
                }
                nearest = textureGather(shadow_translucent_depth, shadow_gather, corner);
            }
            let offsets = array<vec2<f32>, 4>(vec2<f32>(0.0, 1.0), vec2<f32>(1.0, 1.0), vec2<f32>(1.0, 0.0), vec2<f32>(0.0, 0.0));
            for (var c = 0u; c < 4u; c++) {
                let step = offsets[c];
                let in_kernel = 2u * bi + u32(step.x) < k && 2u * bj + u32(step.y) < k;
                let texel = base + step;
                let receiver = receiver_depth(l.face, l.grad, l.ws_plane, l.uvz, (texel + 0.5) / size);
                let lit = !inside_face(texel) || receiver >= stored[c];
                var s = select(0.0, 1.0, lit);
                if TRANSMITTANCE && inside_face(texel) && receiver < nearest[c] {
                    s *= transmittance[c];
                }
                sum += select(0.0, s, in_kernel);
            }
        }
    }
    return sum / f32(k * k);
}

fn filtered(l: Lookup, pixel: vec2<u32>) -> f32 {
    let texel = 1.0 / shadow.face_texels;
    switch FILTER {
        case FILTER_PCF: {
            return pcf_gathered(l);
        }
        case FILTER_POISSON: {
            return poisson_pcf(l, rotation(pixel), shadow.kernel_radius_texels);
        }
        case FILTER_PCSS: {
            return pcss(l, rotation(pixel));
        }
        case FILTER_VSM, FILTER_ESM: {
            if any(l.uvz.xy < vec2<f32>(0.0)) || any(l.uvz.xy > vec2<f32>(1.0)) {
                return 1.0;
            }
            return select(esm(l), vsm(l), FILTER == FILTER_VSM) * centre_transmittance(l);
        }
        case FILTER_HARDWARE: {
            if any(l.uvz.xy < vec2<f32>(0.0)) || any(l.uvz.xy > vec2<f32>(1.0)) {
                return 1.0;
            }
            var z = l.uvz.z * (1.0 + shadow.relative_bias);
            if RECEIVER_PLANE {
                // The four texels lie within one texel of the point on each axis.
                z += (abs(l.grad.x) + abs(l.grad.y)) * texel;
            }
            let uv = (l.origin + l.uvz.xy * shadow.face_texels) / shadow.atlas_texels;
            return textureSampleCompareLevel(shadow_atlas, shadow_compare, uv, z) * centre_transmittance(l);
        }
        default: {
            return tap(l, l.uvz.xy);
        }
    }
}

// Unit vector from `p` toward the point the map is rendered from (the sun's direction for
// directional lights; an area light's centre).
fn to_map_light(p: vec3<f32>) -> vec3<f32> {
    if light.kind == LIGHT_DIRECTIONAL {
        return -light.ws_direction;
    }
    return normalize(shadow.ws_position - p);
}

// Technique `penumbra_map` (penumbra_map/): the penumbra atlas beside the depth atlas, the
// lit fraction of the outer penumbra per texel (1 where no penumbra was drawn); the lookup
// multiplies it into the hard result. Compiled in only there.
override PENUMBRA: bool = false;
@group(2) @binding(7) var penumbra_atlas: texture_depth_2d;

// The penumbra atlas's texel under receiver `p` (the surface point itself: the hard lookup's
// normal offset would move it a texel outward, and where the light grazes an occluder that
// texel holds the ground beyond its silhouette, whose penumbra starts dark), 1 where the depth
// map holds another surface there, well behind `p` (the penumbra is that surface's). The
// nearest texel: between the hard shadow's texels, which hold 1, and the penumbra's first,
// which hold about 0, a bilinear weight would light the shadow's edge.
fn penumbra_at(l: Lookup, p: vec3<f32>) -> f32 {
    let uvz = to_texture(l.face, p);
    let texel = floor(uvz.xy * shadow.face_texels);
    if !inside_face(texel) {
        return 1.0;
    }
    let atlas_texel = vec2<i32>(l.origin + texel);
    let stored = textureLoad(shadow_atlas, atlas_texel, 0);
    let centre = (texel + 0.5) / shadow.face_texels;
    let depth = light_depth(p);
    if light_depth(unproject(l.face, vec3<f32>(centre, stored))) > depth * 1.02 + 2.0 * l.texel_slope {
        return 1.0;
    }
    return textureLoad(penumbra_atlas, atlas_texel, 0);
}

// The filtered hard result at receiver `p`, times the penumbra's lit fraction under technique
// penumbra_map.
fn lit(l: Lookup, p: vec3<f32>, pixel: vec2<u32>) -> f32 {
    let s = filtered(l, pixel);
    if PENUMBRA && s > 0.0 {
        return s * penumbra_at(l, p);
    }
    return s;
}

@fragment
fn fs_visibility(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let pixel = vec2<u32>(frag.xy);
    let point = screen_point(light, pixel);
    if point.known {
        return point.s;
    }
    let surface = point.surface;
    // The receiver offset that matches the reference's shadow rays (--terminator).
    let receiver = shadow_point(surface);
    let to_light = to_map_light(receiver);
    if is_area_light(light) && dot(surface.ws_normal, to_light) <= 0.0 {
        // The map is a hard approximation from the light's centre. With the centre below this
        // surface's horizon the part of the light above it is seen past the surface's own
        // object, which the centre's map would report as a shadow.
        return 1.0;
    }
    let face = face_of(receiver);
    let s = lit(lookup_at(face, receiver, surface.ws_normal, to_light), receiver, pixel);
    // Compiled only into pipelines that may see cascades: the second lookup's code alone, never
    // run, made every other map's lookup 35 % slower on llvmpipe (1080p: 270 → 200 ms).
    if CASCADES {
        let blend = cascade_blend(receiver, face);
        if blend > 0.0 {
            // Fade into the next cascade, so the switch in resolution leaves no visible seam.
            return mix(s, lit(lookup_at(face + 1u, receiver, surface.ws_normal, to_light), receiver, pixel), blend);
        }
    }
    return s;
}

// Debug AOVs (`Technique::debug_aovs`): 0 `shadow_map` (penumbra_map's `penumbra_depth`), the
// atlas resampled over the frame as linear depth in [0, 1] (1 where nothing was drawn); 1
// `texel_density`, shadow-map texels per screen pixel (the square root of the Jacobian's
// determinant; 0 on the background); 2 `penumbra_map`, the penumbra atlas resampled alike.
override AOV: u32 = 0u;

@fragment
fn fs_debug(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let surface = load_surface(vec2<u32>(frag.xy));
    let to_light = to_map_light(surface.ws_position);
    let l = lookup_at(face_of(surface.ws_position), surface.ws_position, surface.ws_normal, to_light);
    // Derivatives before any branch on the pixel's own data (uniform control flow).
    let texels = l.uvz.xy * shadow.face_texels;
    let dx = dpdx(texels);
    let dy = dpdy(texels);
    if AOV == 1u {
        return select(0.0, sqrt(abs(dx.x * dy.y - dx.y * dy.x)), surface.valid);
    }
    let atlas = vec2<f32>(textureDimensions(shadow_atlas));
    let frame_size = vec2<f32>(f32(frame.width), f32(frame.height));
    let texel = frag.xy / frame_size * atlas;
    let z = textureLoad(shadow_atlas, vec2<i32>(texel), 0);
    let cell = floor(texel / shadow.face_texels);
    let face = u32(cell.y) * shadow.atlas_columns + u32(cell.x);
    if z <= 0.0 || face >= shadow.face_count {
        return 1.0;
    }
    if PENUMBRA && AOV == 2u {
        return textureLoad(penumbra_atlas, vec2<i32>(texel), 0);
    }
    let uv = texel / shadow.face_texels - cell;
    return clamp(light_depth(unproject(face, vec3<f32>(uv, z))) * shadow.depth_per_metre, 0.0, 1.0);
}
