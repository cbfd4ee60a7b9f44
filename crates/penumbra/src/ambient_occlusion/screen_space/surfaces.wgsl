// The screen-space methods' first pass: the surfaces their samples meet, one texel per AO pixel
// (its block's top-left pixel at half resolution, as ao_pixel picks), in one Rgba32Uint texel:
// the G-buffer's exact point (its f32 bits in xyz) and its normal in w, octahedral on the
// hemisphere (a plane's normal has no sign: the G-buffer's faces the camera, and the
// intersection in surface_along divides it out), 16 bits a coordinate. Why: a method reads one
// such texel per sample where it read the G-buffer's position and normal (two texels of four
// floats at full resolution), and at half resolution a quarter of the memory: texture loads and
// their cache misses are most of a method's time on a CPU rasteriser (gtao at 4 × 6 samples:
// 266 ms of loads against 54 ms of arithmetic at half 1080p on lavapipe).

// The hemisphere around +z folded flat: |e.x| + |e.y| ≤ 1, quantised to [0, 65534] a
// coordinate, so that no normal's code is NO_SURFACE.
fn encode_normal(normal: vec3<f32>) -> u32 {
    let m = select(normal, -normal, normal.z < 0.0);
    let e = m.xy / (abs(m.x) + abs(m.y) + m.z);
    let q = round((0.5 * e + 0.5) * 65534.0);
    return u32(q.x) | (u32(q.y) << 16u);
}

@fragment
fn fs_surfaces(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<u32> {
    let surface = load_surface(ao_pixel(frag.xy));
    if !surface.valid {
        return vec4<u32>(0u, 0u, 0u, NO_SURFACE);
    }
    return vec4<u32>(bitcast<vec3<u32>>(surface.ws_position), encode_normal(normalize(surface.ws_normal)));
}
