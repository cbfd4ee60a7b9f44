// Group 0 of every screen-space pass after the G-buffer: the frame uniform (frame_uniform.wgsl),
// the G-buffer, and the scene's emitter triangles and lights. The LIGHT_* codes are generated
// from `penumbra::gpu_scene::LightCode` (shaders::shared_constants).

// One light, `penumbra::gpu_scene::GpuLight`; fields a kind does not use are zero.
struct Light {
    // Point, spot: position; rect, disk, sphere: centre.
    ws_position: vec3<f32>,
    // Disk, sphere: radius.
    radius: f32,
    // Directional: the unit direction the light travels; spot: the cone axis; disk: the
    // emitting normal.
    ws_direction: vec3<f32>,
    // LIGHT_*.
    kind: u32,
    // Intensity [W/sr] (point, spot), irradiance [W/m²] (directional), radiance (area).
    color: vec3<f32>,
    // Area lights: 1 when they emit from both sides.
    two_sided: u32,
    // Rect half axes; the rect emits toward u × v.
    ws_u_half: vec3<f32>,
    // Spot: cos of the outer cone angle.
    spot_cos_outer: f32,
    ws_v_half: vec3<f32>,
    // Spot: 1 / (cos inner − cos outer), the cone's smoothstep scale.
    spot_scale: f32,
    // Mesh lights: their triangles in `emitter_vertices`.
    first_emitter_vertex: u32,
    emitter_triangles: u32,
};

// xyz: world-space position; w: 1 where a surface was drawn, 0 for background.
@group(0) @binding(1) var gbuffer_position: texture_2d<f32>;
// xyz: world-space unit shading normal, facing the camera; w: the shadow offset h (shadows are
// decided at position + h · normal, penumbra_scene::terminator; 0 with --terminator raw).
@group(0) @binding(2) var gbuffer_normal: texture_2d<f32>;
// rgb: albedo ρ; a: the index of the mesh drawn (exact in f32 below 2^24 meshes).
@group(0) @binding(3) var gbuffer_albedo: texture_2d<f32>;
// rgb: emitted radiance toward the camera; a: the surface's opacity (1 but on the translucent
// layers frame/translucent.rs peels, where it is their alpha).
@group(0) @binding(4) var gbuffer_emission: texture_2d<f32>;
// Emissive-mesh light triangles, three world-space vertices each.
@group(0) @binding(5) var<storage, read> emitter_vertices: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> lights: array<Light>;

struct Surface {
    ws_position: vec3<f32>,
    ws_normal: vec3<f32>,
    // The shadow offset h along the normal (the G-buffer normal's w).
    shadow_offset: f32,
    // false for background pixels.
    valid: bool,
};

fn load_surface(pixel: vec2<u32>) -> Surface {
    let p = textureLoad(gbuffer_position, pixel, 0);
    let n = textureLoad(gbuffer_normal, pixel, 0);
    return Surface(p.xyz, n.xyz, n.w, p.w > 0.5);
}

// Where the surface's shadows are decided: the point its vertex normals describe
// (`--terminator offset`), or the surface point itself.
fn shadow_point(surface: Surface) -> vec3<f32> {
    return surface.ws_position + surface.shadow_offset * surface.ws_normal;
}

// The mesh the camera sees at `pixel` (background: undefined; check load_surface first).
fn load_mesh(pixel: vec2<u32>) -> u32 {
    return u32(textureLoad(gbuffer_albedo, pixel, 0).a);
}

// Whether the frame's surface at `pixel` is a triangle of `mesh` on `plane` (unit normal and
// offset: dot(plane.xyz, p) + plane.w = 0), to within PLANE_TOLERANCE of its largest coordinate:
// the world-space depth test of passes that draw geometry other than the G-buffer's own
// vertices onto it (area_subdivision's polygons, light_map's unwelded triangles).
fn surface_on_plane(surface: Surface, pixel: vec2<u32>, mesh: u32, plane: vec4<f32>) -> bool {
    if !surface.valid || load_mesh(pixel) != mesh {
        return false;
    }
    let p = surface.ws_position;
    let scale = max(max(abs(p.x), abs(p.y)), max(abs(p.z), 1e-3));
    return abs(dot(plane.xyz, p) + plane.w) <= PLANE_TOLERANCE * scale;
}
