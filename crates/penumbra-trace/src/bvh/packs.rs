//! Leaf triangles four at a time: the watertight test of [`crate::triangle`] evaluated on a
//! structure-of-arrays pack of four triangles, lane by lane (Embree's `Triangle4` layout,
//! Wald et al. 2014). The ray's axis permutation picks whole rows of the pack, so the lanes
//! need no gathers and every operation is one 4-wide SIMD instruction.
//!
//! Each lane performs exactly the scalar test's operations in the same order (Rust does not
//! contract to FMA), so results are bit-identical to [`WatertightRay::intersect`] and
//! watertightness carries over.

use crate::triangle::{TriangleHit, WatertightRay, owns_ties};
use glam::{Vec2, Vec3, Vec4};

/// Four triangles; row `3 · vertex + axis` holds that coordinate of each lane's vertex.
#[derive(Clone, Copy, Debug)]
pub(super) struct TrianglePack {
    rows: [Vec4; 9],
}

impl TrianglePack {
    /// Packs up to four triangles; missing lanes are zero and must be masked by the caller.
    pub fn new(triangles: &[[Vec3; 3]]) -> Self {
        let mut rows = [Vec4::ZERO; 9];
        for (lane, tri) in triangles.iter().take(4).enumerate() {
            for (vertex, v) in tri.iter().enumerate() {
                for axis in 0..3 {
                    rows[3 * vertex + axis][lane] = v[axis];
                }
            }
        }
        TrianglePack { rows }
    }

    /// Row `3 · vertex + axis` holds that coordinate of each lane's vertex.
    pub fn rows(&self) -> [Vec4; 9] {
        self.rows
    }

    // Called for every candidate in the closest-hit loop, where LLVM otherwise calls the array
    // map out of line (4 % more instructions per camera ray, measured with callgrind).
    #[inline(always)]
    pub fn triangle(&self, lane: usize) -> [Vec3; 3] {
        let r = &self.rows;
        [0, 1, 2].map(|v| Vec3::new(r[3 * v][lane], r[3 * v + 1][lane], r[3 * v + 2][lane]))
    }

    /// Lane `lane`'s corners (x, y) in `ray`'s sheared frame: the values [`intersect_pack`]
    /// computes for that lane, by the same operations.
    fn sheared(&self, ray: &WatertightRay, lane: usize) -> [Vec2; 3] {
        let o = ray.ws_origin;
        [0, 1, 2].map(|vertex| {
            let r = |axis: usize| self.rows[3 * vertex + axis][lane];
            let z = r(ray.kz) - o[ray.kz];
            Vec2::new((r(ray.kx) - o[ray.kx]) - ray.sx * z, (r(ray.ky) - o[ray.ky]) - ray.sy * z)
        })
    }
}

/// Per-lane results of one pack test; `mask` bit i is set where lane i hit.
pub(super) struct PackHits {
    pub mask: u32,
    t_scaled: Vec4,
    /// The edge functions, exact where they are 0.
    u: Vec4,
    v: Vec4,
    w: Vec4,
    det: Vec4,
}

impl PackHits {
    pub fn hit(&self, lane: usize) -> TriangleHit {
        let inv_det = 1.0 / self.det[lane];
        TriangleHit { t: self.t_scaled[lane] * inv_det, b1: self.v[lane] * inv_det, b2: self.w[lane] * inv_det }
    }

    /// Whether lane `lane` (of `pack`, tested against `ray`) owns its hit: true off edges and
    /// vertices, and on them what the tie-break ([`owns_ties`]) says. Cost: three comparisons
    /// off edges.
    pub fn owns(&self, ray: &WatertightRay, pack: &TrianglePack, lane: usize) -> bool {
        let (u, v, w) = (self.u[lane], self.v[lane], self.w[lane]);
        if u != 0.0 && v != 0.0 && w != 0.0 {
            return true;
        }
        let [a, b, c] = pack.sheared(ray, lane);
        owns_ties(a, b, c, u, v, w)
    }
}

/// The first `lanes` triangles of `pack` against `ray` for t in (0, t_max], with glam's
/// 4-lane vectors (SSE2 on x86-64, scalar elsewhere).
#[inline(always)]
pub(super) fn intersect_pack(ray: &WatertightRay, pack: &TrianglePack, lanes: usize, t_max: f32) -> PackHits {
    let (kx, ky, kz) = (ray.kx, ray.ky, ray.kz);
    let o = ray.ws_origin;
    let (sx, sy) = (Vec4::splat(ray.sx), Vec4::splat(ray.sy));
    let r = &pack.rows;
    // Translated to the ray origin and sheared so the ray runs along +z: (x, y, z) per vertex.
    let shear = |vertex: usize| {
        let z = r[3 * vertex + kz] - Vec4::splat(o[kz]);
        let x = (r[3 * vertex + kx] - Vec4::splat(o[kx])) - sx * z;
        let y = (r[3 * vertex + ky] - Vec4::splat(o[ky])) - sy * z;
        (x, y, z)
    };
    let (a, b, c) = (shear(0), shear(1), shear(2));
    let mut u = c.0 * b.1 - c.1 * b.0;
    let mut v = a.0 * c.1 - a.1 * c.0;
    let mut w = b.0 * a.1 - b.1 * a.0;
    let valid = (1u32 << lanes) - 1;
    let mut zeros = (u.cmpeq(Vec4::ZERO) | v.cmpeq(Vec4::ZERO) | w.cmpeq(Vec4::ZERO)).bitmask() & valid;
    while zeros != 0 {
        let lane = zeros.trailing_zeros() as usize;
        zeros &= zeros - 1;
        // Exact in f64: the scalar test's tie-break on edges and vertices.
        let f = |p: Vec4, q: Vec4, r: Vec4, s: Vec4| {
            (p[lane] as f64 * q[lane] as f64 - r[lane] as f64 * s[lane] as f64) as f32
        };
        u[lane] = f(c.0, b.1, c.1, b.0);
        v[lane] = f(a.0, c.1, a.1, c.0);
        w[lane] = f(b.0, a.1, b.1, a.0);
    }
    let zero = Vec4::ZERO;
    let negative = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
    let positive = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
    let det = u + v + w;
    let t_scaled = Vec4::splat(ray.sz) * (u * a.2 + v * b.2 + w * c.2);
    let flip = det.cmplt(zero);
    let t_signed = Vec4::select(flip, -t_scaled, t_scaled);
    let det_abs = Vec4::select(flip, -det, det);
    let ok =
        !(negative & positive) & det.cmpne(zero) & t_signed.cmpgt(zero) & t_signed.cmple(Vec4::splat(t_max) * det_abs);
    PackHits { mask: ok.bitmask() & valid, t_scaled, u, v, w, det }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    #[test]
    fn packed_lanes_equal_the_scalar_test_bit_for_bit() {
        let mut rng = Pcg32::new(11, 1);
        let mut p = || Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - Vec3::ONE;
        for _ in 0..2000 {
            let tris: Vec<[Vec3; 3]> = (0..4).map(|_| [p(), p(), p()]).collect();
            let pack = TrianglePack::new(&tris);
            let ray = WatertightRay::new(p() * 3.0, p());
            let hits = intersect_pack(&ray, &pack, 3, 5.0);
            for (lane, t) in tris.iter().enumerate().take(3) {
                let scalar = ray.intersect(t[0], t[1], t[2], 5.0);
                assert_eq!(hits.mask >> lane & 1 == 1, scalar.is_some());
                if let Some(s) = scalar {
                    assert_eq!(hits.hit(lane), s);
                }
                assert_eq!(pack.triangle(lane), *t);
            }
            assert_eq!(hits.mask >> 3, 0, "lanes past the count never hit");
        }
    }
}
