// area_subdivision's per-frame passes: the shadow polygons (and their outlines, for the debug
// AOV), world-space triangles on their receivers' planes, drawn from the camera. A fragment
// counts only where the frame's own surface at that pixel is its receiver: the same mesh,
// and the G-buffer point on the receiver's plane (surface_on_plane)
// (the depth test, in world space: the polygons' vertices are not the mesh's, so their
// rasterised depth would not equal the G-buffer's).

struct Receiver {
    // Unit normal and offset: dot(plane.xyz, p) + plane.w = 0 on the receiver.
    plane: vec4<f32>,
    mesh: u32,
    // 1 when the light is an area light taken as its centre.
    area_light: u32,
    _pad1: u32,
    _pad2: u32,
};

@group(2) @binding(0) var<storage, read> receivers: array<Receiver>;

struct PolygonVertex {
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) @interpolate(flat) receiver: u32,
};

@vertex
fn vs_polygon(@location(0) ws_position: vec3<f32>, @location(1) receiver: u32) -> PolygonVertex {
    return PolygonVertex(camera_clip(vec4<f32>(ws_position, 1.0)), receiver);
}

// A translucent shadow polygon's vertex: its caster lets `transmittance` through.
struct TranslucentVertex {
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) @interpolate(flat) receiver: u32,
    @location(1) @interpolate(flat) transmittance: f32,
};

@vertex
fn vs_translucent(@location(0) ws_position: vec3<f32>, @location(1) receiver: u32, @location(2) transmittance: f32) -> TranslucentVertex {
    return TranslucentVertex(camera_clip(vec4<f32>(ws_position, 1.0)), receiver, transmittance);
}

fn on_receiver(clip: vec4<f32>, receiver: u32) -> bool {
    let pixel = vec2<u32>(clip.xy);
    let surface = load_surface(pixel);
    let r = receivers[receiver];
    if !surface_on_plane(surface, pixel, r.mesh, r.plane) {
        return false;
    }
    // The camera sees the receiver's side away from the light (its plane normal points to the
    // light, the G-buffer's to the camera): that side's own shadow is the facet itself, which
    // the facing term knows better where the shading normal bends toward the light (a shadow
    // offset h > 0: --terminator offset on a smooth mesh, where the reference decides at the
    // curved surface the vertex normals describe) and under an area light, whose centre may
    // be behind a face that sees much of its area: there the facet's polygons leave it to it.
    let away = dot(r.plane.xyz, surface.ws_normal) < 0.0;
    return !(away && (surface.shadow_offset > 0.0 || r.area_light != 0u));
}

// S_l = 0 on the shadowed polygons (the pass clears S_l to 1).
@fragment
fn fs_shadow(v: PolygonVertex) -> @location(0) vec4<f32> {
    if !on_receiver(v.clip, v.receiver) {
        discard;
    }
    return vec4<f32>(0.0);
}

// The factor a translucent shadow polygon multiplies S_l by (the pipeline's blend): one
// polygon per caster triangle between the receiver and the light, so overlapping ones multiply.
@fragment
fn fs_translucent(v: TranslucentVertex) -> @location(0) vec4<f32> {
    if !on_receiver(v.clip, v.receiver) {
        discard;
    }
    return vec4<f32>(v.transmittance);
}

// 1 where a polygon or outline is drawn (the debug AOV's channels are cleared to 0).
@fragment
fn fs_mark(v: PolygonVertex) -> @location(0) vec4<f32> {
    if !on_receiver(v.clip, v.receiver) {
        discard;
    }
    return vec4<f32>(1.0);
}
