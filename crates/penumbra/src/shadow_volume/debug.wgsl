// Shadow volumes, debug AOV `volumes`: every volume triangle's edges, bright where in front of
// the surface and dim where hidden, accumulated additively (alpha counts the fragments, the
// volumes' fill). Reads the emitted vertex stream as storage to see each whole triangle.
// Needs common/frame_uniform.wgsl.

@group(2) @binding(0) var<storage, read> stream: array<vec4<f32>>;
// The depth aspect of the frame's camera depth-stencil.
@group(2) @binding(1) var scene_depth: texture_depth_2d;

struct WireVertex {
    @builtin(position) clip: vec4<f32>,
    // Barycentric coordinates; a component held at 1 hides the edge opposite its vertex.
    @location(0) bary: vec3<f32>,
};

@vertex
fn vs_wire(@builtin(vertex_index) i: u32) -> WireVertex {
    let first = i - i % 3u;
    var bary = vec3<f32>(0.0);
    bary[i % 3u] = 1.0;
    // A side quad's two triangles share the diagonal opposite their first vertex, the only
    // triangles whose w pattern is (w, 1 - w, w): hide it.
    let w = vec3<f32>(stream[first].w, stream[first + 1u].w, stream[first + 2u].w);
    if w.x == w.z && w.x != w.y {
        bary.x = 1.0;
    }
    return WireVertex(camera_clip(stream[i]), bary);
}

@fragment
fn fs_wire(v: WireVertex) -> @location(0) vec4<f32> {
    let pixels_to_edge = v.bary / max(fwidth(v.bary), vec3<f32>(1e-12));
    let line = 1.0 - smoothstep(0.5, 1.5, min(pixels_to_edge.x, min(pixels_to_edge.y, pixels_to_edge.z)));
    // reversed-Z: in front of the surface is a larger depth
    let visible = v.clip.z >= textureLoad(scene_depth, vec2<u32>(v.clip.xy), 0);
    let colour = select(vec3<f32>(0.05, 0.12, 0.35), vec3<f32>(1.0, 0.8, 0.1), visible);
    return vec4<f32>(colour * line, 1.0);
}
