// light_map's per-frame pass: the scene's triangles drawn with their light-map coordinates,
// unwelded (a chart seam splits a vertex), onto the frame's own surfaces (surface_on_plane,
// the world-space depth test), S_l the bilinear lookup of this light's layer of the atlas.

struct Lookup {
    // The layer of this light.
    layer: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
};

@group(2) @binding(0) var light_map: texture_2d_array<f32>;
@group(2) @binding(1) var<uniform> lookup: Lookup;

struct MapVertex {
    @builtin(position) @invariant clip: vec4<f32>,
    // Light-map coordinates in texels (texel centres at i + 0.5).
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) plane: vec4<f32>,
    @location(2) @interpolate(flat) mesh: u32,
};

@vertex
fn vs_map(@location(0) ws_position: vec3<f32>, @location(1) uv: vec2<f32>, @location(2) plane: vec4<f32>, @location(3) mesh: u32) -> MapVertex {
    return MapVertex(camera_clip(vec4<f32>(ws_position, 1.0)), uv, plane, mesh);
}

fn texel(base: vec2<i32>, size: vec2<i32>) -> f32 {
    return textureLoad(light_map, clamp(base, vec2<i32>(0), size - vec2<i32>(1)), lookup.layer, 0).r;
}

// Bilinear with clamped texel reads (unfilterable R32Float needs no device feature).
fn bilinear(uv: vec2<f32>) -> f32 {
    let size = vec2<i32>(textureDimensions(light_map));
    let st = uv - vec2<f32>(0.5);
    let base = vec2<i32>(floor(st));
    let f = st - floor(st);
    let bottom = mix(texel(base, size), texel(base + vec2<i32>(1, 0), size), f.x);
    let top = mix(texel(base + vec2<i32>(0, 1), size), texel(base + vec2<i32>(1, 1), size), f.x);
    return mix(bottom, top, f.y);
}

@fragment
fn fs_map(v: MapVertex) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(v.clip.xy);
    if !surface_on_plane(load_surface(pixel), pixel, v.mesh, v.plane) {
        discard;
    }
    return vec4<f32>(bilinear(v.uv), 0.0, 0.0, 0.0);
}

// Debug AOV `texel_density`: light-map texels per screen pixel (the geometric mean of the
// light-map coordinates' screen derivatives), on the frame's own surfaces.
@fragment
fn fs_density(v: MapVertex) -> @location(0) vec4<f32> {
    let density = sqrt(length(dpdx(v.uv)) * length(dpdy(v.uv)));
    let pixel = vec2<u32>(v.clip.xy);
    if !surface_on_plane(load_surface(pixel), pixel, v.mesh, v.plane) {
        discard;
    }
    return vec4<f32>(density, 0.0, 0.0, 0.0);
}
