//! Single-ray traversal of the 4-wide BVH: a stack walk that visits hit children nearest
//! first, for any-hit (shadow), transmittance (every hit, multiplied) and closest-hit queries.
//!
//! Robustness: the slab test computes (bound − origin) · (1/d) and widens every far distance
//! by 1 + 2γ₃ (Ize 2013, "Robust BVH Ray Traversal", JCGT 2(2)), so a box never rejects a ray
//! that the watertight triangle test would accept; together they do not leak.

use super::packs::{PackHits, intersect_pack};
use super::{Bvh, Crossing, LEAF_BIT, LEAF_COUNT_SHIFT, LEAF_START_MASK, Node4, PrimRef, Ray};
use crate::triangle::{TriangleHit, WatertightRay};
use glam::{Vec3, Vec4};
use std::ops::ControlFlow;

/// 1 + 2γ₃ rounded up, γₙ = nε/(1 − nε) with ε = 2⁻²⁴ (Ize 2013, eq. 5).
pub(super) const ROBUST_FAR: f32 = 1.0 + 4.0 * f32::EPSILON;
/// A wide node pushes at most 3 children, so a BVH `d` levels deep needs 3 · d entries. Depth
/// is at most build::MAX_SAH_DEPTH + log2(MAX_TRIANGLES) = 75 levels: 256 entries always
/// suffice. Typical BVHs are under 21 levels and use a 64-entry stack, which is cheaper to set
/// up per ray.
pub(super) const DEEP_STACK: usize = 256;
pub(super) const SHALLOW_STACK: usize = 64;

/// The ray as the slab test uses it: origin, reciprocal direction, and for each axis which
/// bound (min row or max row of [`Node4::bounds`]) is entered first.
struct BoxRay {
    ws_origin: [Vec4; 3],
    inv_direction: [Vec4; 3],
    near_row: [usize; 3],
    far_row: [usize; 3],
}

impl BoxRay {
    // As WatertightRay::new: out of line it costs several times its inlined instructions.
    #[inline(always)]
    fn new(ws_origin: Vec3, ws_direction: Vec3) -> Self {
        let mut inv_direction = [Vec4::ZERO; 3];
        let mut near_row = [0; 3];
        let mut far_row = [0; 3];
        for axis in 0..3 {
            let inv = 1.0 / ws_direction[axis];
            // A zero component gives ±inf, and 0 · inf = NaN on a box face through the origin;
            // the largest finite value keeps the product 0 there (inside the slab).
            let inv = if inv.is_finite() { inv } else { f32::MAX.copysign(inv) };
            inv_direction[axis] = Vec4::splat(inv);
            near_row[axis] = if inv >= 0.0 { axis } else { axis + 3 };
            far_row[axis] = if inv >= 0.0 { axis + 3 } else { axis };
        }
        BoxRay { ws_origin: [0, 1, 2].map(|a| Vec4::splat(ws_origin[a])), inv_direction, near_row, far_row }
    }

    /// Entry distance of each of the four child boxes, and the mask of those the ray meets
    /// in [0, t_max]: 4-wide (SSE2 on x86-64).
    #[inline(always)]
    fn slab4(&self, node: &Node4, t_max: f32) -> (Vec4, u32) {
        let b = &node.bounds;
        let mut t_near = Vec4::ZERO;
        let mut t_far = Vec4::splat(t_max);
        for axis in 0..3 {
            let t0 = (b[self.near_row[axis]] - self.ws_origin[axis]) * self.inv_direction[axis];
            let t1 = (b[self.far_row[axis]] - self.ws_origin[axis]) * self.inv_direction[axis];
            t_near = t_near.max(t0);
            t_far = t_far.min(t1 * Vec4::splat(ROBUST_FAR));
        }
        (t_near, t_near.cmple(t_far).bitmask())
    }
}

/// The leaf's packs, each with its number of used lanes.
#[inline(always)]
pub(super) fn leaf_packs(child: u32) -> impl Iterator<Item = (usize, usize)> {
    let first = (child & LEAF_START_MASK) as usize;
    let count = ((child & !LEAF_BIT) >> LEAF_COUNT_SHIFT) as usize + 1;
    (0..count.div_ceil(4)).map(move |p| (first + p, (count - 4 * p).min(4)))
}

/// Hit children of `node`, nearest first, into `out`; returns how many.
#[inline(always)]
fn ordered_hits(node: &Node4, ray: &BoxRay, t_max: f32, out: &mut [(f32, u32); 4]) -> usize {
    let (t_near, mut mask) = ray.slab4(node, t_max);
    let mut count = 0;
    while mask != 0 {
        let lane = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        // Insertion into the sorted prefix: at most 3 moves.
        let mut j = count;
        while j > 0 && out[j - 1].0 > t_near[lane] {
            out[j] = out[j - 1];
            j -= 1;
        }
        out[j] = (t_near[lane], node.children[lane]);
        count += 1;
    }
    count
}

/// Any accepted hit in (0, t_max]; early out on the first.
pub(super) fn occluded<const STACK: usize>(
    bvh: &Bvh,
    ws_origin: Vec3,
    ws_direction: Vec3,
    t_max: f32,
    mut blocks: impl FnMut(PrimRef) -> bool,
) -> bool {
    any_hit::<STACK>(bvh, ws_origin, ws_direction, t_max, |slot, _, _, _| {
        if blocks(bvh.prim_refs[slot]) { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    })
}

/// The product of `factor` over the hits in (0, t_max], in [`any_hit`]'s order; 0 as soon as a
/// factor is (a factor ≤ 0 or NaN blocks). A hit on an edge its triangle does not own
/// multiplies nothing unless it blocks.
pub(super) fn transmittance<const STACK: usize>(
    bvh: &Bvh,
    ws_origin: Vec3,
    ws_direction: Vec3,
    t_max: f32,
    mut factor: impl FnMut(Crossing<'_>) -> f32,
) -> f32 {
    let mut product = 1.0f32;
    let blocked = any_hit::<STACK>(bvh, ws_origin, ws_direction, t_max, |slot, hits, lane, tri_ray| {
        let f = factor(Crossing { prim: bvh.prim_refs[slot], hits, lane });
        if f.is_nan() || f <= 0.0 {
            return ControlFlow::Break(());
        }
        if hits.owns(tri_ray, &bvh.packs[slot / 4], lane) {
            product *= f;
        }
        ControlFlow::Continue(())
    });
    if blocked { 0.0 } else { product }
}

/// Calls `visit(slot, hits, lane, ray)` for every triangle hit in (0, t_max] until it breaks (then
/// true). Order: from each node, the nearest hit child next and the others pushed in lane
/// order (so popped in reverse lane order); in a leaf, its packs in order and each pack's hit
/// lanes in ascending order.
#[inline(always)]
fn any_hit<const STACK: usize>(
    bvh: &Bvh,
    ws_origin: Vec3,
    ws_direction: Vec3,
    t_max: f32,
    mut visit: impl FnMut(usize, &PackHits, usize, &WatertightRay) -> ControlFlow<()>,
) -> bool {
    let tri_ray = WatertightRay::new(ws_origin, ws_direction);
    let box_ray = BoxRay::new(ws_origin, ws_direction);
    let mut stack = [0u32; STACK];
    let mut sp = 0;
    let mut current = bvh.root;
    loop {
        if current & LEAF_BIT != 0 {
            for (pack, lanes) in leaf_packs(current) {
                let hits = intersect_pack(&tri_ray, &bvh.packs[pack], lanes, t_max);
                let mut mask = hits.mask;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    if visit(4 * pack + lane, &hits, lane, &tri_ray).is_break() {
                        return true;
                    }
                    mask &= mask - 1;
                }
            }
        } else {
            let node = &bvh.nodes[current as usize];
            let (t_near, mask) = box_ray.slab4(node, t_max);
            if mask != 0 {
                // Nearest child next, the others in lane order: any hit ends the query, so a
                // full sort buys little over starting where a blocker is likeliest.
                let mut nearest = mask.trailing_zeros() as usize;
                let mut rest = mask & (mask - 1);
                while rest != 0 {
                    let lane = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    if t_near[lane] < t_near[nearest] {
                        nearest = lane;
                    }
                }
                let mut others = mask & !(1 << nearest);
                while others != 0 {
                    stack[sp] = node.children[others.trailing_zeros() as usize];
                    sp += 1;
                    others &= others - 1;
                }
                current = node.children[nearest];
                continue;
            }
        }
        if sp == 0 {
            return false;
        }
        sp -= 1;
        current = stack[sp];
    }
}

/// The closest accepted hit in (0, t_max] and its triangle slot.
pub(super) fn closest<const STACK: usize>(
    bvh: &Bvh,
    ray: &Ray,
    mut accept: impl FnMut(PrimRef, bool, TriangleHit) -> bool,
) -> Option<(u32, TriangleHit)> {
    let tri_ray = WatertightRay::new(ray.ws_origin, ray.ws_direction);
    let box_ray = BoxRay::new(ray.ws_origin, ray.ws_direction);
    let mut stack = [(0.0f32, 0u32); STACK];
    let mut sp = 0;
    let mut current = bvh.root;
    let mut t_max = ray.t_max;
    let mut best = None;
    let mut hits = [(0.0, 0); 4];
    loop {
        if current & LEAF_BIT != 0 {
            for (pack, lanes) in leaf_packs(current) {
                let hits = intersect_pack(&tri_ray, &bvh.packs[pack], lanes, t_max);
                let mut mask = hits.mask;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let hit = hits.hit(lane);
                    // Lanes were tested against the t_max from before this pack.
                    if hit.t > t_max {
                        continue;
                    }
                    let [v0, v1, v2] = bvh.packs[pack].triangle(lane);
                    let front_facing = (v1 - v0).cross(v2 - v0).dot(ray.ws_direction) < 0.0;
                    if accept(bvh.prim_refs[4 * pack + lane], front_facing, hit) {
                        t_max = hit.t;
                        best = Some(((4 * pack + lane) as u32, hit));
                    }
                }
            }
        } else {
            let count = ordered_hits(&bvh.nodes[current as usize], &box_ray, t_max, &mut hits);
            if count > 0 {
                for &entry in hits[1..count].iter().rev() {
                    stack[sp] = entry;
                    sp += 1;
                }
                current = hits[0].1;
                continue;
            }
        }
        // Pop the next subtree that may still hold something nearer than the best hit.
        loop {
            if sp == 0 {
                return best;
            }
            sp -= 1;
            let (t_near, child) = stack[sp];
            if t_near <= t_max {
                current = child;
                break;
            }
        }
    }
}
