// Shadow volumes, screen-space passes: S_l from the stencil count, and the debug AOVs' images.
// Needs common/frame.wgsl and common/lights.wgsl.

@group(1) @binding(0) var<uniform> light: Light;
// The stencil aspect of the technique's depth-stencil target: the volume count mod 256.
@group(2) @binding(0) var stencil_counts: texture_2d<u32>;

// Debug AOV `volumes`: the frame's radiance and the accumulated wireframe (rgb: line colour,
// a: volume fragments).
@group(2) @binding(1) var radiance: texture_2d<f32>;
@group(2) @binding(2) var wireframe: texture_2d<f32>;

// S_l = 1 where no volume holds the surface and the surface faces the light; 1 on background.
@fragment
fn fs_resolve(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let pixel = vec2<u32>(frag.xy);
    let point = screen_point(light, pixel);
    if point.known {
        return point.s;
    }
    let surface = point.surface;
    // An area light casts its volumes from its centre. Where that centre is below the surface's
    // horizon but part of the light is above it, the surface is a caster's own back face and
    // the volumes say nothing about it: call it lit, as shadow_map does. (Mesh lights have no
    // centre in `Light`; they keep the plain test.)
    let centre_below = dot(surface.ws_normal, light.ws_position - surface.ws_position) <= 0.0;
    if is_area_light(light) && light.kind != LIGHT_MESH && centre_below {
        return 1.0;
    }
    return select(0.0, 1.0, textureLoad(stencil_counts, pixel, 0).r == 0u);
}

// Debug AOV `stencil`: the count as a signed number (z-pass gone wrong leaves −1 = 255).
@fragment
fn fs_stencil_count(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let s = i32(textureLoad(stencil_counts, vec2<u32>(frag.xy), 0).r & 0xffu);
    return f32(select(s, s - 256, s >= 128));
}

// Debug AOV `volumes`: rgb the wireframe over the radiance, a the volume fragments per pixel.
@fragment
fn fs_composite(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let lines = textureLoad(wireframe, pixel, 0);
    let cover = min(max(lines.r, max(lines.g, lines.b)), 1.0);
    let base = textureLoad(radiance, pixel, 0).rgb;
    return vec4<f32>(base * (1.0 - cover) + min(lines.rgb, vec3<f32>(1.0)), lines.a);
}
