// G-buffer pass: one draw of every mesh from the camera, writing the surface each pixel sees and
// the frame's camera depth-stencil. Needs common/frame_uniform.wgsl (group 0, binding 0).
// `fs_gbuffer` leaves the shadow offset 0 (`--terminator raw`); gbuffer_terminator.wgsl's
// `fs_gbuffer_offset` computes it.

// The material's colour texture multiplies its base colour (group 3, common/material.wgsl).
override TEXTURED: bool = false;
// A cut-out: fragments where it has a hole are discarded.
override CUTOUT: bool = false;

@group(0) @binding(1) var<storage, read> materials: array<Material>;

struct VertexIn {
    @location(0) ws_position: vec3<f32>,
    @location(1) ws_normal: vec3<f32>,
    @location(2) material: u32,
    @location(3) mesh: u32,
    @location(4) uv: vec2<f32>,
};

struct VertexOut {
    @invariant @builtin(position) clip_position: vec4<f32>,
    @location(0) ws_position: vec3<f32>,
    @location(1) ws_normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
    @location(3) @interpolate(flat) mesh: u32,
    // The draw's first triangle in the index buffer (passed as first_instance), so that
    // first_triangle + primitive_index names the triangle.
    @location(4) @interpolate(flat) first_triangle: u32,
    @location(5) uv: vec2<f32>,
};

@vertex
fn vs_gbuffer(v: VertexIn, @builtin(instance_index) first_triangle: u32) -> VertexOut {
    var out: VertexOut;
    out.clip_position = camera_clip(vec4<f32>(v.ws_position, 1.0));
    out.ws_position = v.ws_position;
    out.ws_normal = v.ws_normal;
    out.material = v.material;
    out.mesh = v.mesh;
    out.first_triangle = first_triangle;
    out.uv = v.uv;
    return out;
}

struct GbufferOut {
    @location(0) ws_position: vec4<f32>,
    // xyz: the unit shading normal, toward the viewer; w: the shadow offset h, shadows are
    // decided at ws_position + h · normal (penumbra_scene::terminator).
    @location(1) ws_normal: vec4<f32>,
    @location(2) albedo: vec4<f32>,
    @location(3) emission: vec4<f32>,
};

// The G-buffer of a fragment, with no shadow offset.
fn gbuffer_out(in: VertexOut, front_facing: bool) -> GbufferOut {
    let material = materials[in.material];
    var base_color = material.base_color;
    var alpha = material.alpha;
    if TEXTURED {
        // Mip-filtered from the raster's derivatives, before any discard.
        let texel = textureSample(material_texture, material_sampler, in.uv);
        base_color *= texel.rgb;
        alpha *= texel.a;
    }
    if CUTOUT && !cutout_covers(material, in.uv) {
        discard;
    }
    // Back faces reach here only for double-sided materials (glTF): they shade and emit with
    // the normal flipped toward the viewer.
    let ws_normal = normalize(in.ws_normal) * select(-1.0, 1.0, front_facing);
    var out: GbufferOut;
    out.ws_position = vec4<f32>(in.ws_position, 1.0);
    out.ws_normal = vec4<f32>(ws_normal, 0.0);
    out.albedo = vec4<f32>(base_color, f32(in.mesh));
    // Opaque surfaces and cut-outs cover their pixel: opacity 1. A translucent layer's
    // (fs_peel) is its alpha.
    out.emission = vec4<f32>(material.emission, select(1.0, alpha, PEEL));
    return out;
}

@fragment
fn fs_gbuffer(in: VertexOut, @builtin(front_facing) front_facing: bool) -> GbufferOut {
    return gbuffer_out(in, front_facing);
}

// Depth peeling of translucent surfaces (frame/translucent.rs, Everitt 2001): layer k keeps
// the nearest fragment in front of the opaque surface and behind layer k − 1, both read from
// copies of their depth (reversed-Z: nearer is larger). The same surface is drawn at the same
// depth in every pass (`camera_clip` is @invariant), so `>=` drops the previous layer itself.
override PEEL: bool = false;

struct Peel {
    // 1 for the first layer, which has no previous one.
    first: u32,
};

@group(1) @binding(0) var opaque_depth: texture_depth_2d;
@group(1) @binding(1) var previous_depth: texture_depth_2d;
@group(1) @binding(2) var<uniform> peel: Peel;

@fragment
fn fs_peel(in: VertexOut, @builtin(front_facing) front_facing: bool) -> GbufferOut {
    // The whole G-buffer first: its texture reads need the derivatives of uniform control flow.
    let out = gbuffer_out(in, front_facing);
    let pixel = vec2<i32>(in.clip_position.xy);
    let depth = in.clip_position.z;
    if depth <= textureLoad(opaque_depth, pixel, 0) || (peel.first == 0u && depth >= textureLoad(previous_depth, pixel, 0)) {
        discard;
    }
    return out;
}
