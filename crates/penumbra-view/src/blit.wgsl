// The viewport: a frame's buffer drawn 1:1 into the window (or a screenshot), tone-mapped as
// `penumbra render` writes its PNG (penumbra_metrics::linear_to_srgb8): linear radiance ×
// exposure, NaN as 0, clamped to [0, 1], sRGB-encoded to 8 bits. The 8-bit level is found
// among the CPU encoding's own level thresholds (display.rs, `srgb8_thresholds`) rather than
// by the GPU's pow(), which rounds differently at a level's edge, so the result is the PNG's
// to the bit on any device. The target is a *unorm* (not sRGB) format that stores level/255
// as the level itself.

struct Blit {
    // The viewport's top-left corner in the target, in pixels.
    origin: vec2<i32>,
    exposure: f32,
    // VIEW_* (display.rs's SourceKind, composed in as constants).
    mode: u32,
    // Split view: viewport columns from `split` on show `right`, the others `source`, with a
    // divider line at `split` (no split: a column past the viewport).
    split: i32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> blit: Blit;
@group(0) @binding(1) var source: texture_2d<f32>;
@group(0) @binding(2) var right: texture_2d<f32>;
// thresholds[b]: the least linear value the CPU encodes as level b (b in 1..=255), 4 a row.
@group(0) @binding(3) var<uniform> thresholds: array<vec4<f32>, 64>;

fn threshold(level: u32) -> f32 {
    return thresholds[level / 4u][level % 4u];
}

fn srgb_encode(linear: f32) -> f32 {
    // NaN, negative and tiny values are level 0; the search keeps threshold(level) <= linear.
    if !(linear >= threshold(1u)) {
        return 0.0;
    }
    var level = 1u;
    for (var step = 128u; step > 0u; step = step / 2u) {
        if level + step <= 255u && threshold(level + step) <= linear {
            level = level + step;
        }
    }
    return f32(level) / 255.0;
}

@fragment
fn fs_blit(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = vec2<i32>(floor(position.xy)) - blit.origin;
    let size = vec2<i32>(textureDimensions(source));
    if any(texel < vec2<i32>(0)) || any(texel >= size) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    if texel.x == blit.split || texel.x == blit.split - 1 {
        return vec4<f32>(1.0, 1.0, 1.0, 1.0);
    }
    var value = textureLoad(source, texel, 0);
    if texel.x > blit.split && all(texel < vec2<i32>(textureDimensions(right))) {
        value = textureLoad(right, texel, 0);
    }
    if blit.mode == VIEW_ENCODED {
        return vec4<f32>(value.rgb, 1.0);
    }
    if blit.mode == VIEW_OVERLAY {
        return value;
    }
    if blit.mode == VIEW_GREY {
        // S_l and other [0, 1] buffers as `write_visibility_png` writes them: not encoded.
        let s = select(clamp(value.r, 0.0, 1.0), 0.0, value.r != value.r);
        return vec4<f32>(s, s, s, 1.0);
    }
    let c = value.rgb * blit.exposure;
    return vec4<f32>(srgb_encode(c.r), srgb_encode(c.g), srgb_encode(c.b), 1.0);
}
