// penumbra_trace::rng on the GPU: the same PCG32 stream (O'Neill 2014, XSH-RR 64/32) for the
// same (seed, pixel, light slot, sample) key, through the same SplitMix64 finaliser, so that a
// GPU pixel draws exactly the numbers the reference draws for it. WGSL has no 64-bit
// integers: a u64 is vec2<u32>(low word, high word), and the few operations PCG and
// SplitMix64 need are spelled out below.

fn u64_add(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let low = a.x + b.x;
    return vec2<u32>(low, a.y + b.y + select(0u, 1u, low < a.x));
}

// The full 64-bit product of two 32-bit words, from 16-bit halves.
fn mul_wide(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let middle = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    let low = (p00 & 0xffffu) | (middle << 16u);
    let high = a1 * b1 + (p01 >> 16u) + (p10 >> 16u) + (middle >> 16u);
    return vec2<u32>(low, high);
}

// The low 64 bits of a · b (Rust's wrapping_mul).
fn u64_mul(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let low = mul_wide(a.x, b.x);
    return vec2<u32>(low.x, low.y + a.x * b.y + a.y * b.x);
}

// a >> n for 0 < n < 64.
fn u64_shr(a: vec2<u32>, n: u32) -> vec2<u32> {
    if n >= 32u {
        return vec2<u32>(a.y >> (n - 32u), 0u);
    }
    return vec2<u32>((a.x >> n) | (a.y << (32u - n)), a.y >> n);
}

// SplitMix64's output function (rng::mix64).
fn mix64(z_in: vec2<u32>) -> vec2<u32> {
    var z = z_in;
    z = u64_mul(z ^ u64_shr(z, 30u), vec2<u32>(0x1ce4e5b9u, 0xbf58476du));
    z = u64_mul(z ^ u64_shr(z, 27u), vec2<u32>(0x133111ebu, 0x94d049bbu));
    return z ^ u64_shr(z, 31u);
}

struct Pcg32 {
    state: vec2<u32>,
    increment: vec2<u32>,
};

fn pcg_next_u32(rng: ptr<function, Pcg32>) -> u32 {
    let old = (*rng).state;
    (*rng).state = u64_add(u64_mul(old, vec2<u32>(0x4c957f2du, 0x5851f42du)), (*rng).increment);
    let xorshifted = u64_shr(u64_shr(old, 18u) ^ old, 27u).x;
    let rotation = old.y >> 27u;
    return (xorshifted >> rotation) | (xorshifted << ((32u - rotation) & 31u));
}

// Uniform in [0, 1) from the top 24 bits (rng::Pcg32::next_f32).
fn pcg_next_f32(rng: ptr<function, Pcg32>) -> f32 {
    return f32(pcg_next_u32(rng) >> 8u) * (1.0 / 16777216.0);
}

// pcg32_srandom_r (rng::Pcg32::new).
fn pcg_new(seed: vec2<u32>, stream: vec2<u32>) -> Pcg32 {
    var rng = Pcg32(vec2<u32>(0u), vec2<u32>((stream.x << 1u) | 1u, (stream.y << 1u) | (stream.x >> 31u)));
    pcg_next_u32(&rng);
    rng.state = u64_add(rng.state, seed);
    pcg_next_u32(&rng);
    return rng;
}

// rng::Pcg32::for_key for a pixel index and slot below 2^32.
fn pcg_for_key(seed: vec2<u32>, pixel: u32, slot: u32, sample: u32) -> Pcg32 {
    return pcg_for_wide_key(seed, pixel, vec2<u32>(slot, 0u), sample);
}

// rng::Pcg32::for_key for a pixel index below 2^32 and any 64-bit slot (ambient occlusion's).
fn pcg_for_wide_key(seed: vec2<u32>, pixel: u32, slot: vec2<u32>, sample: u32) -> Pcg32 {
    var h = mix64(seed ^ vec2<u32>(0x7f4a7c15u, 0x9e3779b9u));
    h = mix64(h ^ vec2<u32>(pixel, 0u));
    h = mix64(h ^ u64_mul(slot, vec2<u32>(0xd9b4e019u, 0x632be59bu)));
    h = mix64(h ^ u64_mul(vec2<u32>(sample, 0u), vec2<u32>(0x6659fd93u, 0xd6e8feb8u)));
    return pcg_new(h, mix64(h ^ vec2<u32>(0xe4dd58b5u, 0xda942042u)));
}
