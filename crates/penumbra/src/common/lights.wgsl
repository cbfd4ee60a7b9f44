// Unshadowed direct lighting, the WGSL twin of `penumbra_scene::radiometry` (see there for the
// derivations and the tests). Needs common/frame.wgsl, and PI and DISK_SEGMENTS (the sides of
// the polygon standing in for a disk, radiometry::DISK_SEGMENTS) from shaders::shared_constants.

// A convex polygon to integrate, produced vertex by vertex so no array is needed.
struct Polygon {
    // POLY_QUAD: center ± a ± b; POLY_DISK: regular polygon center + cos φ a + sin φ b;
    // POLY_TRIANGLE: emitter_vertices[first ..< first + 3].
    kind: u32,
    center: vec3<f32>,
    a: vec3<f32>,
    b: vec3<f32>,
    first: u32,
};
const POLY_QUAD: u32 = 0u;
const POLY_DISK: u32 = 1u;
const POLY_TRIANGLE: u32 = 2u;

fn polygon_count(poly: Polygon) -> u32 {
    switch poly.kind {
        case POLY_QUAD: { return 4u; }
        case POLY_DISK: { return DISK_SEGMENTS; }
        default: { return 3u; }
    }
}

fn polygon_vertex(poly: Polygon, i: u32) -> vec3<f32> {
    switch poly.kind {
        case POLY_QUAD: {
            let s = select(-1.0, 1.0, i == 1u || i == 2u);
            let t = select(-1.0, 1.0, i >= 2u);
            return poly.center + s * poly.a + t * poly.b;
        }
        case POLY_DISK: {
            let phi = 2.0 * PI * f32(i) / f32(DISK_SEGMENTS);
            return poly.center + cos(phi) * poly.a + sin(phi) * poly.b;
        }
        default: { return emitter_vertices[poly.first + i].xyz; }
    }
}

// Lambert's formula for one edge seen from the origin: subtended angle × n·(edge-plane normal).
fn edge_term(n: vec3<f32>, a_in: vec3<f32>, b_in: vec3<f32>) -> f32 {
    let a = normalize(a_in);
    let b = normalize(b_in);
    let c = cross(a, b);
    let s = length(c);
    if s <= 0.0 {
        return 0.0;
    }
    // atan2 keeps small angles accurate where acos(dot) loses them.
    return atan2(s, dot(a, b)) * dot(n, c) / s;
}

// ∫ max(0, cos θ) dω over the polygon, clipped to the hemisphere above (p, n): streamed
// Sutherland–Hodgman (a convex polygon exits and re-enters once), closing along the horizon.
fn polygon_projected_solid_angle(p: vec3<f32>, n: vec3<f32>, poly: Polygon) -> f32 {
    let count = polygon_count(poly);
    var sum = 0.0;
    var exit_point = vec3<f32>(0.0);
    var entry_point = vec3<f32>(0.0);
    var exited = false;
    var entered = false;
    var a = polygon_vertex(poly, 0u) - p;
    for (var i = 0u; i < count; i++) {
        let b = polygon_vertex(poly, (i + 1u) % count) - p;
        let ha = dot(n, a);
        let hb = dot(n, b);
        if ha > 0.0 && hb > 0.0 {
            sum += edge_term(n, a, b);
        } else if ha > 0.0 {
            let x = a + (b - a) * (ha / (ha - hb));
            sum += edge_term(n, a, x);
            exit_point = x;
            exited = true;
        } else if hb > 0.0 {
            let x = a + (b - a) * (ha / (ha - hb));
            sum += edge_term(n, x, b);
            entry_point = x;
            entered = true;
        }
        a = b;
    }
    if exited && entered {
        sum += edge_term(n, exit_point, entry_point);
    }
    return 0.5 * abs(sum);
}

// Duff et al. 2017, "Building an orthonormal basis, revisited" (glam's any_orthonormal_pair).
fn orthonormal_pair(v: vec3<f32>) -> array<vec3<f32>, 2> {
    let sign = select(-1.0, 1.0, v.z >= 0.0);
    let a = -1.0 / (sign + v.z);
    let b = v.x * v.y * a;
    return array<vec3<f32>, 2>(
        vec3<f32>(1.0 + sign * v.x * v.x * a, sign * b, -sign * v.x),
        vec3<f32>(b, sign + v.y * v.y * a, -v.y),
    );
}

// The regular polygon with the disk's area (radiometry::disk_polygon).
fn disk_polygon(center: vec3<f32>, normal: vec3<f32>, radius: f32) -> Polygon {
    let basis = orthonormal_pair(normal);
    let step = 2.0 * PI / f32(DISK_SEGMENTS);
    let r = radius * sqrt(step / sin(step));
    return Polygon(POLY_DISK, center, r * basis[0], r * basis[1], 0u);
}

fn on_emitting_side(p: vec3<f32>, on_plane: vec3<f32>, emit_normal: vec3<f32>, two_sided: bool) -> bool {
    let h = dot(p - on_plane, emit_normal);
    return h > 0.0 || (two_sided && h < 0.0);
}

// The light kinds a pipeline may meet, one bit per LIGHT_* code. A pass built for one scene sets
// it (penumbra::gpu_scene::light_kind_mask) so that the code of the kinds the scene lacks folds
// away at pipeline creation: llvmpipe runs every branch of a switch under a lane mask, so an
// area-light branch no pixel takes costs as much as one they all take.
override LIGHT_KINDS: u32 = 0xffffffffu;

fn may_be(kind: u32) -> bool {
    return (LIGHT_KINDS & (1u << kind)) != 0u;
}

// Projected solid angle of an area light's emitting side seen from (p, n); 0 for punctual lights.
fn area_projected_solid_angle(light: Light, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let kind = light.kind;
    let two_sided = light.two_sided != 0u;
    let center = light.ws_position;
    switch kind {
        case LIGHT_RECT: {
            if !may_be(LIGHT_RECT) {
                return 0.0;
            }
            let u = light.ws_u_half;
            let v = light.ws_v_half;
            if !on_emitting_side(p, center, cross(u, v), two_sided) {
                return 0.0;
            }
            return polygon_projected_solid_angle(p, n, Polygon(POLY_QUAD, center, u, v, 0u));
        }
        case LIGHT_DISK: {
            if !may_be(LIGHT_DISK) {
                return 0.0;
            }
            let normal = light.ws_direction;
            if !on_emitting_side(p, center, normal, two_sided) {
                return 0.0;
            }
            return polygon_projected_solid_angle(p, n, disk_polygon(center, normal, light.radius));
        }
        case LIGHT_SPHERE: {
            if !may_be(LIGHT_SPHERE) {
                return 0.0;
            }
            // The sphere's silhouette disk subtends the same directions (radiometry::sphere_silhouette_disk).
            let radius = light.radius;
            let to_center = center - p;
            let d2 = dot(to_center, to_center);
            if d2 <= radius * radius {
                return 0.0;
            }
            let d = sqrt(d2);
            let axis = to_center / d;
            let tangent2 = d2 - radius * radius;
            let poly = disk_polygon(p + axis * (tangent2 / d), -axis, radius * sqrt(tangent2) / d);
            return polygon_projected_solid_angle(p, n, poly);
        }
        case LIGHT_MESH: {
            if !may_be(LIGHT_MESH) {
                return 0.0;
            }
            var total = 0.0;
            for (var t = 0u; t < light.emitter_triangles; t++) {
                let first = light.first_emitter_vertex + 3u * t;
                let v0 = emitter_vertices[first].xyz;
                let emit_normal = cross(emitter_vertices[first + 1u].xyz - v0, emitter_vertices[first + 2u].xyz - v0);
                if on_emitting_side(p, v0, emit_normal, two_sided) {
                    total += polygon_projected_solid_angle(p, n, Polygon(POLY_TRIANGLE, v0, v0, v0, first));
                }
            }
            return total;
        }
        default: { return 0.0; }
    }
}

fn is_area_light(light: Light) -> bool {
    return light.kind >= LIGHT_RECT;
}

// Unit vector from p toward a punctual light.
fn punctual_direction(light: Light, p: vec3<f32>) -> vec3<f32> {
    if light.kind == LIGHT_DIRECTIONAL {
        return -light.ws_direction;
    }
    return normalize(light.ws_position - p);
}

// Does any of the light reach the front of the surface geometrically (ignoring occluders)?
// Where it does not, S_l is 0 for every technique.
fn light_faces_surface(light: Light, p: vec3<f32>, n: vec3<f32>) -> bool {
    if is_area_light(light) {
        return area_projected_solid_angle(light, p, n) > 0.0;
    }
    return dot(n, punctual_direction(light, p)) > 0.0;
}

// Unshadowed irradiance [W/m²] at (p, n) (radiometry::punctual_irradiance and area_light_irradiance).
fn unshadowed_irradiance(light: Light, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    switch light.kind {
        case LIGHT_DIRECTIONAL: {
            if !may_be(LIGHT_DIRECTIONAL) {
                return vec3<f32>(0.0);
            }
            return light.color * max(dot(n, -light.ws_direction), 0.0);
        }
        case LIGHT_POINT, LIGHT_SPOT: {
            if !may_be(LIGHT_POINT) && !may_be(LIGHT_SPOT) {
                return vec3<f32>(0.0);
            }
            let to_light = light.ws_position - p;
            let r2 = dot(to_light, to_light);
            let l = to_light / sqrt(r2);
            var cone = 1.0;
            if may_be(LIGHT_SPOT) && light.kind == LIGHT_SPOT {
                let t = clamp((dot(light.ws_direction, -l) - light.spot_cos_outer) * light.spot_scale, 0.0, 1.0);
                cone = t * t;
            }
            return light.color * cone * max(dot(n, l), 0.0) / r2;
        }
        default: {
            return light.color * area_projected_solid_angle(light, p, n);
        }
    }
}

// A pixel as every S_l pass starts from it: `known` where S_l needs no technique, with that
// value in `s`: 1 on the background, 0 where no part of the light reaches the surface's front.
// (The frame applies the second at readback too; testing it first skips a technique's work.)
struct ScreenPoint {
    surface: Surface,
    known: bool,
    s: f32,
};

fn screen_point(light: Light, pixel: vec2<u32>) -> ScreenPoint {
    let surface = load_surface(pixel);
    if !surface.valid {
        return ScreenPoint(surface, true, 1.0);
    }
    let faces = light_faces_surface(light, surface.ws_position, surface.ws_normal);
    return ScreenPoint(surface, !faces, 0.0);
}
