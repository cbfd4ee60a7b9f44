// radiosity's per-frame passes: the solution's display triangles (elements, T-vertices closed)
// drawn onto the frame's own surfaces (surface_on_plane, the world-space depth test), each
// corner carrying a value the rasteriser interpolates linearly (Gouraud): the incident radiance
// H for the radiance pass, S_l for a light's pass, the element's id for the debug view.

struct Display {
    // Incident radiance added everywhere: the solver's ambient term (while it converges), plus
    // the scene's own ambient when the frame has no ambient-occlusion method.
    ambient: vec3<f32>,
    _pad: f32,
    // The scene's ambient sky when the frame has an ambient-occlusion method, weighted by AO
    // (0 otherwise, so that the sum keeps its bits).
    sky: vec3<f32>,
    _pad2: f32,
};

@group(2) @binding(0) var<uniform> display: Display;
@group(2) @binding(1) var ambient_occlusion: texture_2d<f32>;

struct Corner {
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) value: vec4<f32>,
    // The corner's barycentric coordinates in its element (not its display triangle), for the
    // element edges of the debug view.
    @location(1) element_barycentric: vec3<f32>,
    @location(2) @interpolate(flat) plane: vec4<f32>,
    @location(3) @interpolate(flat) mesh: u32,
    @location(4) @interpolate(flat) two_sided: u32,
};

@vertex
fn vs_display(
    @location(0) ws_position: vec3<f32>,
    @location(1) plane: vec4<f32>,
    @location(2) mesh: u32,
    @location(3) element_barycentric: vec3<f32>,
    @location(4) value: vec4<f32>,
    @location(5) two_sided: u32,
) -> Corner {
    return Corner(camera_clip(vec4<f32>(ws_position, 1.0)), value, element_barycentric, plane, mesh, two_sided);
}

// Whether this corner's element is what the camera sees at `pixel`: on its plane, and for a
// side of a double-sided surface, the side the G-buffer's normal (turned to the camera) is on.
fn drawn_here(c: Corner, pixel: vec2<u32>) -> bool {
    let surface = load_surface(pixel);
    return surface_on_plane(surface, pixel, c.mesh, c.plane) && (c.two_sided == 0u || dot(surface.ws_normal, c.plane.xyz) > 0.0);
}

// L = emission + ρ (H + ambient + A · AO), with ρ and the emission the G-buffer's at this pixel.
@fragment
fn fs_radiance(c: Corner) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(c.clip.xy);
    if !drawn_here(c, pixel) {
        discard;
    }
    let albedo = textureLoad(gbuffer_albedo, pixel, 0).rgb;
    let emission = textureLoad(gbuffer_emission, pixel, 0).rgb;
    let sky = display.sky * textureLoad(ambient_occlusion, pixel, 0).r;
    return vec4<f32>(emission + albedo * (c.value.rgb + display.ambient + sky), 1.0);
}

@fragment
fn fs_visibility(c: Corner) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(c.clip.xy);
    if !drawn_here(c, pixel) {
        discard;
    }
    return vec4<f32>(clamp(c.value.x, 0.0, 1.0), 0.0, 0.0, 0.0);
}

// Debug AOV `elements`: r the element's index, g its adaptive level, b 1 within about a pixel
// of an element edge (the smallest barycentric coordinate against its screen derivative).
@fragment
fn fs_elements(c: Corner) -> @location(0) vec4<f32> {
    let edge_distance = c.element_barycentric / max(fwidth(c.element_barycentric), vec3<f32>(1e-12));
    let edge = select(0.0, 1.0, min(edge_distance.x, min(edge_distance.y, edge_distance.z)) < 1.0);
    let pixel = vec2<u32>(c.clip.xy);
    if !drawn_here(c, pixel) {
        discard;
    }
    return vec4<f32>(c.value.x, c.value.y, edge, 1.0);
}
