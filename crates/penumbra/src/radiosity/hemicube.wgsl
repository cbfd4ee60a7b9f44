// Hemicube form factors (Cohen & Greenberg 85): every element drawn from the hemicube's centre
// onto its five faces, one viewport each in one atlas, the nearest element's id + 1 kept per
// texel (0 where nothing is seen). hemicube.rs sums the texels' delta form factors per id.
// Needs FACES (generated).

// `GpuHemicube` in hemicube.rs.
struct Hemicube {
    // Subtracted from every vertex before projecting, so that a scene far from the origin keeps
    // f32 precision near the centre, where the hemicube is most sensitive.
    ws_center: vec3<f32>,
    // Per face: clip space from the world's axes with the origin at the centre, reversed-Z
    // with the far plane at infinity (`clip_from_centred` in hemicube.rs).
    clip_from_centred: array<mat4x4<f32>, FACES>,
};

@group(2) @binding(0) var<uniform> hemicube: Hemicube;

struct IdOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) @interpolate(flat) id: u32,
};

// One draw per face, the face as the instance (first_instance). `element` is read from a
// triangle's first corner only (flat), which hemicube.rs gives every triangle of its own.
@vertex
fn vs_hemicube(@location(0) ws_position: vec3<f32>, @location(1) element: u32, @builtin(instance_index) face: u32) -> IdOut {
    let centred = ws_position - hemicube.ws_center;
    return IdOut(hemicube.clip_from_centred[face] * vec4<f32>(centred, 1.0), element + 1u);
}

@fragment
fn fs_hemicube(in: IdOut) -> @location(0) u32 {
    return in.id;
}
