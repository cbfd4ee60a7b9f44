// Technique `shadow_map`, dual-paraboloid faces (Brabec, Annen & Seidel 02), shared by the
// caster, moments and lookup shaders. A face's light space has the paraboloid's axis on +z;
// direction d̂ maps to the face's clip (x, y) = scale · d̂.xy / (1 + d̂.z) (the stereographic
// projection: the hemisphere fills a disk of radius `scale`), depth is reversed linear
// distance 1 − |ls| / far. light_space.rs has the same mapping on the CPU.

// Directions more than 135° from the axis land outside the face for every scale the CPU
// allows (≥ 0.75); nearer the antipode the mapping runs to infinity, so they are not drawn.
const PARABOLOID_CUT_COS: f32 = -0.7071;

fn paraboloid_from_light(ls: vec3<f32>, scale: f32) -> vec2<f32> {
    let d = ls / max(length(ls), 1e-20);
    // Bounded for the cut directions, whose (x, y) only place the clipped remainder of
    // triangles crossing the cut (outside the face).
    return d.xy / max(1.0 + d.z, 1.0 + PARABOLOID_CUT_COS) * scale;
}

// The unit light-space direction at clip (x, y): (2a, 2b, 1 − r²) / (1 + r²), a = xy / scale.
fn light_from_paraboloid(xy: vec2<f32>, scale: f32) -> vec3<f32> {
    let a = xy / scale;
    let r2 = dot(a, a);
    return vec3<f32>(2.0 * a, 1.0 - r2) / (1.0 + r2);
}

// A caster vertex's clip position in a paraboloid face (w = 1: nothing to divide). Past the
// cut, or when `dropped`, z leaves [0, 1], so the clipper removes triangles there (and needs
// depth clipping on); a tessellated triangle across that border keeps a sliver (one small
// triangle wide, tessellate.rs) whose depth runs toward the far plane, where it hides nothing.
fn paraboloid_clip(ls: vec3<f32>, scale: f32, inverse_far: f32, dropped: bool) -> vec4<f32> {
    let distance = length(ls);
    let behind = dropped || ls.z < PARABOLOID_CUT_COS * distance;
    let depth = select(1.0 - distance * inverse_far, -1.0, behind);
    return vec4<f32>(paraboloid_from_light(ls, scale), depth, 1.0);
}
