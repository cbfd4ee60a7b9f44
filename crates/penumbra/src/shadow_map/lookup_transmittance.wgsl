// Technique `shadow_map`, lookup pass: what the translucent casters let through, from the
// transmittance map (transmittance.rs) beside the depth atlas. Composed with lookup.wgsl.

// Whether the scene has translucent casters, whose transmittance map (transmittance.rs) the
// lookup multiplies in; without, none of its code is compiled. RECEIVERS_TRANSLUCENT: the
// G-buffer holds a translucent layer the frame peeled (Technique::begin_translucent_layer),
// whose surfaces behind the nearest translucent layer take that layer's transmittance alone.
override TRANSMITTANCE: bool = false;
override RECEIVERS_TRANSLUCENT: bool = false;

// Per atlas texel, the transmittance of the translucent casters in front of the opaque depth
// (red) and of the nearest of them alone (green), and the nearest one's depth
// (transmittance.rs).
@group(2) @binding(5) var shadow_transmittance: texture_2d<f32>;
@group(2) @binding(6) var shadow_translucent_depth: texture_depth_2d;

// What reaches a receiver at (biased) depth `receiver` through the translucent casters at atlas
// texel `texel`: all the light in front of the nearest of them (a surface between the light and
// a pane, the nearest pane itself), else what they let through.
fn through_translucent(texel: vec2<i32>, receiver: f32) -> f32 {
    let nearest = textureLoad(shadow_translucent_depth, texel, 0);
    let t = textureLoad(shadow_transmittance, texel, 0);
    return select(select(t.x, t.y, RECEIVERS_TRANSLUCENT), 1.0, receiver >= nearest);
}

// The translucent casters' share at the receiver's own texel (1 without them): what the
// moments, the hardware 2 × 2 filter and PCSS without blockers multiply in.
fn centre_transmittance(l: Lookup) -> f32 {
    if !TRANSMITTANCE {
        return 1.0;
    }
    let t = texel_depths(l, l.uvz.xy);
    return select(1.0, through_translucent(t.texel, t.receiver), t.inside);
}
