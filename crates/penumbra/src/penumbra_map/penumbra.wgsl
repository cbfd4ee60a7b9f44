// The penumbra pass of technique penumbra_map (mod.rs), after shadow_map's lookup.wgsl (its
// ShadowLight, depth atlas and unprojection), `PenumbraLight` and the OUTLINE_* constants:
// every sheet and fan of one light through each face of its atlas (the instance index is the
// face, its viewport set by the pass). A fragment covers a receiver, the depth map's surface
// at its texel, that lies beyond the sheet (z_F < z_P, depths along the light's rays) on the
// silhouette's outer side (the hard map decides the occluder's own surface). It writes what the receiver sees of the light: with PAPER, the
// paper's intensity (z_F − z_V) / (z_P − z_V); else the coverage past the fragment's edge.
// The depth test keeps the darkest (it is the fragment's depth, compare Less, cleared to 1).

@group(2) @binding(2) var<uniform> penumbra_light: PenumbraLight;

override PAPER: bool = false;

struct SheetVertex {
    @location(0) ws_position: vec3<f32>,
    @location(1) ws_anchor: vec3<f32>,
    @location(2) ws_out: vec3<f32>,
    @location(3) ws_edge: vec3<f32>,
    @location(4) ws_out_2: vec3<f32>,
    @location(5) ws_edge_2: vec3<f32>,
};

struct SheetFragment {
    @builtin(position) clip: vec4<f32>,
    @location(0) ws_position: vec3<f32>,
    @location(1) ws_anchor: vec3<f32>,
    @location(2) @interpolate(flat) face: u32,
    @location(3) @interpolate(flat) ws_out: vec3<f32>,
    @location(4) @interpolate(flat) ws_edge: vec3<f32>,
    @location(5) @interpolate(flat) ws_out_2: vec3<f32>,
    @location(6) @interpolate(flat) ws_edge_2: vec3<f32>,
};

@vertex
fn vs_penumbra(v: SheetVertex, @builtin(instance_index) face: u32) -> SheetFragment {
    let t = shadow.texture_from_world[face] * vec4<f32>(v.ws_position, 1.0);
    // texture_from_clip (light_space.rs) undone: u = (x + w) / 2, v = (w − y) / 2.
    let clip = vec4<f32>(2.0 * t.x - t.w, t.w - 2.0 * t.y, t.z, t.w);
    return SheetFragment(clip, v.ws_position, v.ws_anchor, face, v.ws_out, v.ws_edge, v.ws_out_2, v.ws_edge_2);
}

// Point k of the light's outline in its 2D coordinates, counter-clockwise: a rect's corners
// (±1, ±1), else the unit RIM_POINTS-gon.
fn outline_point(k: u32) -> vec2<f32> {
    if penumbra_light.kind == OUTLINE_RECT {
        let corner = k % 4u;
        return vec2<f32>(select(-1.0, 1.0, corner == 0u || corner == 3u), select(-1.0, 1.0, corner < 2u));
    }
    let t = 6.283185307 * f32(k % RIM_POINTS) / f32(RIM_POINTS);
    return vec2<f32>(cos(t), sin(t));
}

fn cross_2d(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.y - a.y * b.x;
}

// Two unit vectors across unit `n` (Duff et al. 2017).
fn across(n: vec3<f32>) -> mat2x3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    return mat2x3<f32>(vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x), vec3<f32>(b, s + n.y * n.y * a, -n.y));
}

// The light's points the straight edge through `anchor` along `edge` hides from receiver `p`,
// its occluder toward −`out`: where s(x, y) = s.x + s.y x + s.z y > 0 for the light's point
// c + x u + y v (a direction for a sun; `axes` = (u, v)). The plane through p and the edge
// line cuts the light there.
fn hiding_plane(p: vec3<f32>, anchor: vec3<f32>, edge: vec3<f32>, out: vec3<f32>, axes: mat2x3<f32>) -> vec3<f32> {
    let c = penumbra_light.centre;
    let n = cross(edge, anchor - p);
    let side = select(-1.0, 1.0, dot(n, -out) >= 0.0);
    return side * vec3<f32>(dot(n, c.xyz - anchor * c.w), dot(n, axes[0]), dot(n, axes[1]));
}

fn plane_at(s: vec3<f32>, q: vec2<f32>) -> f32 {
    return s.x + s.y * q.x + s.z * q.y;
}

// Where a receiver sees the light from: its point, the light's axes there, and the direction
// its irradiance is taken along (toward the light's centre).
struct Viewer {
    p: vec3<f32>,
    axes: mat2x3<f32>,
    toward: vec3<f32>,
};

// The light's point (or a sun's direction) at outline coordinates q, from the viewer.
fn seen(v: Viewer, q: vec2<f32>) -> vec3<f32> {
    let c = penumbra_light.centre;
    return c.xyz + v.axes * q - v.p * c.w;
}

// Side a → b of a polygon on the light, as it adds to the irradiance the polygon sends the
// viewer (Lambert's formula: the angle the side subtends times the cosine of its plane
// through the viewer with `toward`, the half of which summed over the sides is the polygon's
// irradiance per unit radiance). A sun's tiny disk weighs its directions alike: its area.
fn side_term(v: Viewer, a: vec2<f32>, b: vec2<f32>) -> f32 {
    if penumbra_light.centre.w == 0.0 {
        return cross_2d(a, b);
    }
    let da = seen(v, a);
    let db = seen(v, b);
    let normal = cross(da, db);
    let length_squared = dot(normal, normal);
    if length_squared <= 1e-30 {
        return 0.0;
    }
    let angle = acos(clamp(dot(da, db) * inverseSqrt(dot(da, da) * dot(db, db)), -1.0, 1.0));
    return angle * dot(normal, v.toward) * inverseSqrt(length_squared);
}

// Clips a polygon against one hiding plane, summing the part kept into its irradiance as its
// vertices are emitted (Sutherland–Hodgman against one plane).
struct Hidden {
    sum: f32,
    first: vec2<f32>,
    previous: vec2<f32>,
    emitted: bool,
};

fn emit(v: Viewer, h: Hidden, point: vec2<f32>) -> Hidden {
    if h.emitted {
        return Hidden(h.sum + side_term(v, h.previous, point), h.first, point, true);
    }
    return Hidden(0.0, point, point, true);
}

// The side q0 → q1 of the polygon against hiding plane `s`: its first vertex where hidden,
// then its crossing where the side changes.
fn clip_side(v: Viewer, h: Hidden, s: vec3<f32>, q0: vec2<f32>, q1: vec2<f32>) -> Hidden {
    let s_0 = plane_at(s, q0);
    let s_1 = plane_at(s, q1);
    var out = h;
    if s_0 > 0.0 {
        out = emit(v, out, q0);
    }
    if (s_0 > 0.0) != (s_1 > 0.0) {
        out = emit(v, out, q0 + (q1 - q0) * (s_0 / (s_0 - s_1)));
    }
    return out;
}

// The fraction of the light's irradiance that receiver `p` gets past the fragment's edge (and
// at a convex corner its second edge: hidden where both hide): the light's outline clipped by
// the planes through p and each edge line, on the occluder's side, each polygon's irradiance
// by Lambert's formula along the direction toward the light's centre (the receiver's normal
// is not in the depth map; the light's points are weighed by their solid angle and that
// cosine, which is what changes across a large light). One edge streams the outline through
// the clip; a corner keeps the first clip's polygon in an array (which llvmpipe holds in
// memory: only fans pay for it).
fn coverage(p: vec3<f32>, anchor: vec3<f32>, edge: vec3<f32>, out: vec3<f32>, edge_2: vec3<f32>, out_2: vec3<f32>) -> f32 {
    var axes = mat2x3<f32>(penumbra_light.axis_u, penumbra_light.axis_v);
    let c = penumbra_light.centre;
    if penumbra_light.kind == OUTLINE_SPHERE {
        axes = penumbra_light.radius * across(normalize(p - c.xyz));
    }
    let count = select(RIM_POINTS, 4u, penumbra_light.kind == OUTLINE_RECT);
    let corner = dot(edge_2, edge_2) > 0.0;
    let s = hiding_plane(p, anchor, edge, out, axes);
    let s_2 = hiding_plane(p, anchor, edge_2, out_2, axes);
    // Before any arithmetic of Lambert's: the light all seen (no outline point hidden by a
    // plane: a convex polygon meets a half-plane only at a vertex inside it) or all hidden.
    var hidden_points = 0u;
    var hidden_points_2 = 0u;
    for (var k = 0u; k < count; k++) {
        let q = outline_point(k);
        hidden_points += u32(plane_at(s, q) > 0.0);
        hidden_points_2 += u32(plane_at(s_2, q) > 0.0);
    }
    if hidden_points == 0u || (corner && hidden_points_2 == 0u) {
        return 1.0;
    }
    if hidden_points == count && (!corner || hidden_points_2 == count) {
        return 0.0;
    }
    let toward = select(normalize(c.xyz - p), c.xyz, c.w == 0.0);
    let v = Viewer(p, axes, toward);
    var total = 0.0;
    for (var k = 0u; k < count; k++) {
        total += side_term(v, outline_point(k), outline_point(k + 1u));
    }
    var h = Hidden(0.0, vec2<f32>(0.0), vec2<f32>(0.0), false);
    if !corner {
        for (var k = 0u; k < count; k++) {
            h = clip_side(v, h, s, outline_point(k), outline_point(k + 1u));
        }
    } else {
        var polygon: array<vec2<f32>, 16>;
        var n = 0u;
        for (var k = 0u; k < count; k++) {
            let q0 = outline_point(k);
            let q1 = outline_point(k + 1u);
            let s_0 = plane_at(s_2, q0);
            let s_1 = plane_at(s_2, q1);
            if s_0 > 0.0 {
                polygon[n] = q0;
                n++;
            }
            if (s_0 > 0.0) != (s_1 > 0.0) {
                polygon[n] = q0 + (q1 - q0) * (s_0 / (s_0 - s_1));
                n++;
            }
        }
        for (var k = 0u; k < n; k++) {
            h = clip_side(v, h, s, polygon[k], polygon[(k + 1u) % n]);
        }
    }
    if !h.emitted || total == 0.0 {
        return 1.0;
    }
    let hidden = h.sum + side_term(v, h.previous, h.first);
    return clamp(1.0 - hidden / total, 0.0, 1.0);
}

@fragment
fn fs_penumbra(in: SheetFragment) -> @builtin(frag_depth) f32 {
    let stored = textureLoad(shadow_atlas, vec2<i32>(in.clip.xy), 0);
    if stored <= 0.0 {
        // Nothing drawn here: no receiver.
        discard;
    }
    let uv = (in.clip.xy - face_origin(in.face)) / shadow.face_texels;
    let receiver = unproject(in.face, vec3<f32>(uv, stored));
    if dot(receiver - in.ws_anchor, in.ws_out) <= 0.0 {
        // The receiver lies on the occluder's side of the silhouette (the occluder's own
        // surface near its terminator, which the hard map decides): the outer penumbra is
        // the other side's.
        discard;
    }
    let z_receiver = light_depth(receiver);
    let z_sheet = light_depth(in.ws_position);
    if z_sheet >= z_receiver {
        // The sheet passes behind the receiver, which is past this penumbra's end.
        discard;
    }
    if PAPER {
        // The anchor interpolated over a sheet's triangle drifts along the edge (the far
        // vertices' rays diverge), which the paper's z_V carries; the coverage needs only a
        // point on the edge's line.
        let z_edge = light_depth(in.ws_anchor);
        if z_receiver <= z_edge {
            discard;
        }
        return clamp((z_sheet - z_edge) / (z_receiver - z_edge), 0.0, 1.0);
    }
    let lit = coverage(receiver, in.ws_anchor, in.ws_edge, in.ws_out, in.ws_edge_2, in.ws_out_2);
    if lit >= 1.0 {
        // Changes nothing the cleared 1 and the Less test would keep.
        discard;
    }
    return lit;
}
