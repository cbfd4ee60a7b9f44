// multi_point's combine pass: one batch of an area light's point lights, whose visibility V_i
// the base technique wrote into the light set's S_l layers, folded into the running sums
// (Σ w_i V_i, Σ w_i) at each G-buffer point, w_i the point's irradiance kernel there
// (`point_kernel`, common/emitter_points.wgsl). The last batch writes S_l = Σ w V / Σ w instead
// (0 where no point counts: the light is below the horizon or the surface is behind every
// point's emitting side). Needs common/emitter_points.wgsl.

struct Batch {
    // The batch's first point in `points`, and how many it has.
    first_point: u32,
    count: u32,
    // The light-set layer of the batch's first point; the others follow, modulo SLOTS.
    first_slot: u32,
    // 1: add to the sums in `previous`; 0: the first batch starts from zero.
    has_previous: u32,
};

// Layers in the light set, and whether this pipeline writes S_l (the last batch) or the sums.
override SLOTS: u32 = 1u;
override RESOLVE: bool = true;

// The area (or punctual) light of the frame whose S_l this writes.
@group(1) @binding(0) var<uniform> light: Light;
@group(2) @binding(0) var<uniform> batch: Batch;
@group(2) @binding(1) var<storage, read> points: array<EmitterPoint>;
@group(2) @binding(2) var point_visibility: texture_2d_array<f32>;
@group(2) @binding(3) var previous: texture_2d<f32>;

@fragment
fn fs_combine(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    var sums = vec2<f32>(0.0);
    if batch.has_previous == 1u {
        sums = textureLoad(previous, pixel, 0).xy;
    }
    let point = screen_point(light, pixel);
    if !point.known {
        let p = point.surface.ws_position;
        let n = point.surface.ws_normal;
        for (var i = 0u; i < batch.count; i += 1u) {
            let w = point_kernel(points[batch.first_point + i], p, n);
            if w > 0.0 {
                let v = textureLoad(point_visibility, pixel, (batch.first_slot + i) % SLOTS, 0).r;
                sums += vec2<f32>(w * v, w);
            }
        }
    }
    if !RESOLVE {
        return vec4<f32>(sums, 0.0, 0.0);
    }
    if point.known {
        return vec4<f32>(point.s, 0.0, 0.0, 0.0);
    }
    return vec4<f32>(select(0.0, sums.x / sums.y, sums.y > 0.0), 0.0, 0.0, 0.0);
}
