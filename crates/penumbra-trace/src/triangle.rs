//! Watertight, two-sided ray/triangle intersection (Woop, Benthin & Wald 2013, "Watertight
//! Ray/Triangle Intersection", JCGT 2(1)).
//!
//! The ray is sheared into a frame where it runs along +z from the origin; the triangle's
//! vertices are translated and sheared once per test, and the three 2D edge functions U, V, W
//! decide the hit. Two triangles that share an edge evaluate that edge's function on the same
//! two sheared vertices, so the function has the same magnitude and opposite signs on both
//! sides: a ray through the edge hits at least one of them. Exact zeros are recomputed in f64,
//! which is exact for products of f32 values, so the tie-break is consistent too.
//! Back faces are not culled: a shadow ray is stopped by either side.
//!
//! "At least one" is what a blocker needs; a translucent surface needs "exactly one", or a ray
//! through the edge between two of its triangles would be attenuated twice. [`owns_ties`] is
//! that tie-break, for the queries that multiply (the BVH's transmittance).

use glam::{Vec2, Vec3};

/// A ray prepared for [`WatertightRay::intersect`]: its origin, the permutation that makes
/// the largest direction component z, and the shear constants.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    pub ws_origin: Vec3,
    pub(crate) kx: usize,
    pub(crate) ky: usize,
    pub(crate) kz: usize,
    pub(crate) sx: f32,
    pub(crate) sy: f32,
    pub(crate) sz: f32,
}

/// A ray/triangle hit: distance along the (unnormalised) direction, and the barycentric
/// weights of the second and third vertex (the first one's is `1 - b1 - b2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
}

impl WatertightRay {
    /// Prepares a ray; `ws_direction` must be finite and non-zero (it need not be unit).
    /// Cost: one division and a few comparisons.
    // Inlined into every traversal: called out of line (as LLVM chose for the transmittance
    // walk) it cost three times its inlined instructions, callgrind says.
    #[inline(always)]
    pub fn new(ws_origin: Vec3, ws_direction: Vec3) -> Self {
        let abs = ws_direction.abs();
        let kz = if abs.x > abs.y {
            if abs.x > abs.z { 0 } else { 2 }
        } else if abs.y > abs.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keeps the winding of the projected triangle, so det's sign still tells the facing.
        if ws_direction[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / ws_direction[kz];
        WatertightRay { ws_origin, kx, ky, kz, sx: ws_direction[kx] * sz, sy: ws_direction[ky] * sz, sz }
    }

    /// Intersects the triangle (v0, v1, v2) for t in (0, t_max]. About 30 flops; the f64
    /// fallback only runs when the ray passes exactly through an edge or a vertex.
    #[inline(always)]
    pub fn intersect(&self, v0: Vec3, v1: Vec3, v2: Vec3, t_max: f32) -> Option<TriangleHit> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = v0 - self.ws_origin;
        let b = v1 - self.ws_origin;
        let c = v2 - self.ws_origin;
        let (ax, ay) = (a[kx] - self.sx * a[kz], a[ky] - self.sy * a[kz]);
        let (bx, by) = (b[kx] - self.sx * b[kz], b[ky] - self.sy * b[kz]);
        let (cx, cy) = (c[kx] - self.sx * c[kz], c[ky] - self.sy * c[kz]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let f = |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
            u = f(cx, by, cy, bx);
            v = f(ax, cy, ay, cx);
            w = f(bx, ay, by, ax);
        }
        // Two-sided: all three edge functions must agree in sign (zero counts as either).
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = self.sz * (u * a[kz] + v * b[kz] + w * c[kz]);
        // Compare t = t_scaled / det against (0, t_max] without dividing: flip both by det's sign.
        let (t_signed, det_abs) = if det < 0.0 { (-t_scaled, -det) } else { (t_scaled, det) };
        if t_signed <= 0.0 || t_signed > t_max * det_abs {
            return None;
        }
        let inv_det = 1.0 / det;
        Some(TriangleHit { t: t_scaled * inv_det, b1: v * inv_det, b2: w * inv_det })
    }
}

/// The tie-break for a hit exactly on an edge or a vertex, which the two-sided test accepts on
/// every triangle there: does this triangle own each edge whose edge function is exactly 0? A
/// top-left rule in the ray's sheared frame, where the ray is the point (0, 0), `a`, `b`, `c`
/// are the triangle's sheared corners (x, y) and `u`, `v`, `w` its edge functions, which
/// belong to the edges b→c, c→a and a→b. Each zero edge is taken in the direction of that
/// cycle, reversed when the projected winding is the other one (det = u + v + w < 0, that is
/// no edge function positive), and is owned when that direction (dx, dy) has dy > 0, or dy = 0
/// and dx < 0. Two triangles beside one edge, projected to either side of it, see it in
/// opposite directions after the reversal, so exactly one owns it; around a vertex inside a
/// fan, exactly one triangle owns both its edges there (the directions turn once through the
/// owned half-plane). Only comparisons of the sheared coordinates, so it is exact, and the
/// sheared corners are the same bits in every triangle that shares them. Call it on a hit.
pub fn owns_ties(a: Vec2, b: Vec2, c: Vec2, u: f32, v: f32, w: f32) -> bool {
    let forward = u > 0.0 || v > 0.0 || w > 0.0;
    let owns = |p: Vec2, q: Vec2| {
        let (p, q) = if forward { (p, q) } else { (q, p) };
        q.y > p.y || (q.y == p.y && q.x < p.x)
    };
    (u != 0.0 || owns(b, c)) && (v != 0.0 || owns(c, a)) && (w != 0.0 || owns(a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: [Vec3; 3] = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];

    #[test]
    fn hits_both_faces_with_barycentrics_of_the_hit_point() {
        for (origin, direction) in [(Vec3::new(0.2, 0.3, 2.0), -Vec3::Z), (Vec3::new(0.2, 0.3, -2.0), Vec3::Z * 4.0)] {
            let hit = WatertightRay::new(origin, direction).intersect(TRI[0], TRI[1], TRI[2], f32::INFINITY).unwrap();
            let p = origin + direction * hit.t;
            let q = TRI[0] * (1.0 - hit.b1 - hit.b2) + TRI[1] * hit.b1 + TRI[2] * hit.b2;
            assert!((p - Vec3::new(0.2, 0.3, 0.0)).length() < 1e-6 && (p - q).length() < 1e-6, "{p} {q}");
        }
    }

    #[test]
    fn respects_the_interval_and_misses_outside() {
        let ray = WatertightRay::new(Vec3::new(0.2, 0.3, 2.0), -Vec3::Z);
        assert!(ray.intersect(TRI[0], TRI[1], TRI[2], 1.999).is_none(), "beyond t_max");
        assert!(ray.intersect(TRI[0], TRI[1], TRI[2], 2.0).is_some(), "t_max is inclusive");
        let behind = WatertightRay::new(Vec3::new(0.2, 0.3, 2.0), Vec3::Z);
        assert!(behind.intersect(TRI[0], TRI[1], TRI[2], f32::INFINITY).is_none(), "t must be positive");
        let outside = WatertightRay::new(Vec3::new(0.6, 0.6, 2.0), -Vec3::Z);
        assert!(outside.intersect(TRI[0], TRI[1], TRI[2], f32::INFINITY).is_none());
    }

    #[test]
    fn a_ray_through_a_shared_edge_hits_one_of_the_two_triangles() {
        // Two triangles sharing the diagonal of the unit square, rays exactly on the diagonal.
        let (p00, p10, p11, p01) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y);
        for i in 0..=64 {
            let s = i as f32 / 64.0;
            // Aimed at (s, s, 0) exactly (all values are dyadic), endpoints included.
            let ray = WatertightRay::new(Vec3::new(s + 0.25, s + 0.25, 1.0), Vec3::new(-0.25, -0.25, -1.0));
            let hits = [ray.intersect(p00, p10, p11, 10.0), ray.intersect(p00, p11, p01, 10.0)];
            assert!(hits.iter().any(Option::is_some), "ray {i} leaked through the diagonal");
        }
    }
}
