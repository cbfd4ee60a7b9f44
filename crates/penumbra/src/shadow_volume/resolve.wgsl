// Shadow volumes, screen-space passes: S_l from the stencil count, and the debug AOVs' images.
// Needs common/frame.wgsl and common/lights.wgsl.

@group(1) @binding(0) var<uniform> light: Light;
// The stencil aspect of the technique's depth-stencil target: the volume count mod 256.
@group(2) @binding(0) var stencil_counts: texture_2d<u32>;

// Debug AOV `volumes`: the frame's radiance and the accumulated wireframe (rgb: line colour,
// a: volume fragments).
@group(2) @binding(2) var radiance: texture_2d<f32>;
@group(2) @binding(3) var wireframe: texture_2d<f32>;

// A translucent volume set (passes.rs's GpuVolumeSet): the fraction of light each of its
// surfaces lets through.
struct VolumeSet {
    transmittance: f32,
};
@group(2) @binding(1) var<uniform> volume_set: VolumeSet;

// What the stencil says at a pixel: S_l where it is known without the count (`known`), else
// the count of volumes holding the surface.
struct Counted {
    known: bool,
    s: f32,
    count: u32,
};

fn counted(pixel: vec2<u32>) -> Counted {
    let point = screen_point(light, pixel);
    if point.known {
        return Counted(true, point.s, 0u);
    }
    let surface = point.surface;
    // An area light casts its volumes from its centre. Where that centre is below the surface's
    // horizon but part of the light is above it, the surface is a caster's own back face and
    // the volumes say nothing about it: call it lit, as shadow_map does. (Mesh lights have no
    // centre in `Light`; they keep the plain test.)
    let centre_below = dot(surface.ws_normal, light.ws_position - surface.ws_position) <= 0.0;
    if is_area_light(light) && light.kind != LIGHT_MESH && centre_below {
        return Counted(true, 1.0, 0u);
    }
    return Counted(false, 0.0, textureLoad(stencil_counts, pixel, 0).r);
}

// S_l = 1 where no opaque volume holds the surface and the surface faces the light; 1 on
// background.
@fragment
fn fs_resolve(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let c = counted(vec2<u32>(frag.xy));
    return select(select(0.0, 1.0, c.count == 0u), c.s, c.known);
}

// A translucent set's factor, which the blend multiplies into S_l: its transmittance once for
// every one of its surfaces between the light and the point (1 where S_l is known), multiplied
// out as the reference's shadow ray multiplies it.
@fragment
fn fs_transmit(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let c = counted(vec2<u32>(frag.xy));
    var s = 1.0;
    if !c.known {
        for (var i = 0u; i < c.count; i++) {
            s *= volume_set.transmittance;
        }
    }
    return s;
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
