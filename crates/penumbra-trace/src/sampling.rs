//! Sample warps: stratified points in the unit square, the concentric disk, uniform triangles.

use crate::rng::Pcg32;
use glam::Vec2;

/// Sample `index` of `count` in [0,1)²: the first m² (m = ⌊√count⌋) samples jitter the cells
/// of an m × m grid, the rest are uniform. Every sample is marginally uniform, so an equally
/// weighted average stays unbiased for any count.
pub fn stratified_2d(index: u32, count: u32, rng: &mut Pcg32) -> Vec2 {
    let m = count.isqrt();
    let jitter = Vec2::new(rng.next_f32(), rng.next_f32());
    if index < m * m {
        let cell = Vec2::new((index % m) as f32, (index / m) as f32);
        ((cell + jitter) / m as f32).min(Vec2::splat(1.0 - f32::EPSILON / 2.0))
    } else {
        jitter
    }
}

/// Sample `index` of `count` in [0,1), jittered in its stratum: the 1D twin of
/// [`stratified_2d`], used to pick mesh-light triangles from their area CDF.
pub fn stratified_1d(index: u32, count: u32, rng: &mut Pcg32) -> f32 {
    ((index as f32 + rng.next_f32()) / count as f32).min(1.0 - f32::EPSILON / 2.0)
}

/// Which strata of a larger stratified set one surface point's samples take: sample `i` of the
/// point is stratum `permute(first + i)` of `total`, under a random bijection of `0..total`
/// keyed by `key`. `traced` mode gives the `spp · N` samples of one pixel and light one set,
/// camera sample s taking the strata `s · N ..` of the shuffled order, so that the light is
/// stratified across the pixel's camera samples (as a stratified sampler does per dimension),
/// and the shuffle keeps the light strata independent of the camera jitter's. `own(N)` is the
/// identity over N strata: the point's samples stratify by themselves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Strata {
    pub total: u32,
    pub first: u32,
    /// 0: no shuffle (the identity).
    pub key: u32,
}

impl Strata {
    pub fn own(count: u32) -> Strata {
        Strata { total: count, first: 0, key: 0 }
    }

    /// The stratum of the point's sample `i`.
    pub fn of(&self, i: u32) -> u32 {
        if self.key == 0 { self.first + i } else { permute(self.first + i, self.total, self.key) }
    }
}

/// A keyed bijection of `0..n` (cycle walking on a bijective mix of the next power of two:
/// xor with the key, an odd multiplication and xorshifts, each invertible modulo 2^k).
pub fn permute(i: u32, n: u32, key: u32) -> u32 {
    if n <= 1 {
        return 0;
    }
    let bits = 32 - (n - 1).leading_zeros();
    let mask = if bits == 32 { u32::MAX } else { (1 << bits) - 1 };
    let shift = bits.div_ceil(2);
    let mut x = i;
    loop {
        x = (x ^ key) & mask;
        x = x.wrapping_mul(0x2c1b_3c6d) & mask;
        x ^= x >> shift;
        x = x.wrapping_add(key >> 7).wrapping_mul(0x297a_2d39) & mask;
        x ^= x >> shift;
        if x < n {
            return x;
        }
    }
}

/// Shirley & Chiu 97, "A Low Distortion Map Between Disk and Square": [0,1)² onto the unit
/// disk, area-preserving, so strata stay compact.
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, std::f32::consts::FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Uniform barycentrics (b1, b2) on a triangle from [0,1)² (Turk 90, "Generating random
/// points in triangles"; pbrt's square-root map).
pub fn uniform_triangle(u: Vec2) -> Vec2 {
    let s = u.x.sqrt();
    Vec2::new(s * (1.0 - u.y), s * u.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_bijection_for_every_size_and_the_identity_without_key() {
        for n in [1u32, 2, 3, 5, 16, 17, 100, 1024, 4097] {
            for key in [1u32, 0x1234_5678, u32::MAX] {
                let mut seen = vec![false; n as usize];
                (0..n).for_each(|i| seen[permute(i, n, key) as usize] = true);
                assert!(seen.iter().all(|&s| s), "n {n} key {key}");
            }
        }
        assert_eq!((0..8).map(|i| Strata { total: 16, first: 8, key: 0 }.of(i)).collect::<Vec<_>>(), (8..16).collect::<Vec<_>>());
        let shuffled: Vec<u32> = (0..16).map(|i| Strata { total: 16, first: 0, key: 99 }.of(i)).collect();
        assert_ne!(shuffled, (0..16).collect::<Vec<_>>());
    }

    #[test]
    fn a_square_count_puts_one_sample_in_each_cell() {
        let mut rng = Pcg32::new(1, 1);
        let mut cells = [0u32; 16];
        for i in 0..16 {
            let u = stratified_2d(i, 16, &mut rng);
            cells[(u.x * 4.0) as usize + 4 * (u.y * 4.0) as usize] += 1;
        }
        assert_eq!(cells, [1; 16]);
    }

    #[test]
    fn concentric_disk_stays_inside_and_preserves_area() {
        // Area preservation: a quarter of the square maps to a quarter of the disk's area.
        let mut rng = Pcg32::new(3, 3);
        let n = 20_000;
        let inner = (0..n)
            .filter(|_| {
                let d = concentric_disk(Vec2::new(rng.next_f32(), rng.next_f32()));
                assert!(d.length() <= 1.0 + 1e-6);
                d.length() < 0.5
            })
            .count();
        let fraction = inner as f32 / n as f32;
        assert!((fraction - 0.25).abs() < 0.015, "r < 1/2 holds {fraction} of the samples");
    }

    #[test]
    fn triangle_barycentrics_are_uniform() {
        let mut rng = Pcg32::new(5, 5);
        let n = 20_000;
        let mut mean = Vec2::ZERO;
        for _ in 0..n {
            let b = uniform_triangle(Vec2::new(rng.next_f32(), rng.next_f32()));
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
            mean += b / n as f32;
        }
        assert!((mean - Vec2::splat(1.0 / 3.0)).length() < 0.01, "centroid {mean}");
    }
}
