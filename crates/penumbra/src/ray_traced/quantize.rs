//! Wide nodes with 8-bit child boxes for the GPU (Ylitie, Karras & Laine 2017, "Efficient
//! Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs"): per node and axis a grid
//! origin o (the children's smallest minimum) and a power-of-two step 2^e, and each child's
//! planes as 8-bit steps from o, the minimum rounded down and the maximum up.
//!
//! Why: llvmpipe loads a storage buffer one lane at a time, and a node's six rows of exact
//! boxes were half of a shadow ray's time; quantised, a node is three 16-byte loads (and its
//! child references a fourth) instead of seven.
//!
//! Why it stays exact: the decoded plane o + q · 2^e is computed in f32 with one rounding
//! (q · 2^e is exact), the encoder picks q with o + q · 2^e ≤ min (or ≥ max) in exact
//! arithmetic, and rounding to nearest is monotonic, so every decoded box contains its exact
//! box: the traversal may open a few more nodes than the CPU's, never fewer, and the leaves'
//! triangles (full precision, the CPU's packs) decide every answer.

use bytemuck::{Pod, Zeroable};
use penumbra_trace::FlatNode;

/// One node as traverse.wgsl reads it: four 16-byte words.
///
/// - `origin`: the grid origin per axis; `exponents`: bits 8a..8a + 8 hold axis a's step as
///   an f32 exponent field (2^e is that field shifted into place), bits 24..28 the lanes with
///   a child.
/// - `planes[row]`: row min x, min y, min z, max x, max y, max z; byte `lane` is that child's
///   plane in steps from the origin.
/// - `children`: the child references ([`penumbra_trace::FlatBvh`]'s encoding).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct QuantizedNode {
    pub origin: [f32; 3],
    pub exponents: u32,
    pub planes: [u32; 6],
    pub _pad: [u32; 2],
    pub children: [u32; 4],
}

/// The smallest and largest f32 exponents whose powers of two are normal (2^e with e in
/// these bounds is exact, and flushing subnormals to zero, as llvmpipe does, cannot touch it).
const MIN_EXPONENT: i32 = -126;
const MAX_EXPONENT: i32 = 127;

/// 2^e as an f32.
fn step(e: i32) -> f32 {
    f32::from_bits(((e + 127) as u32) << 23)
}

/// The plane o + q · 2^e exactly as the GPU decodes it (traverse.wgsl's `plane_row`).
#[cfg(test)]
fn decode(origin: f32, q: u32, e: i32) -> f32 {
    origin + q as f32 * step(e)
}

/// Quantises one node.
pub fn quantize(node: &FlatNode) -> QuantizedNode {
    let b = &node.bounds;
    let valid: Vec<usize> = (0..4).filter(|&l| b[0][l] <= b[3][l]).collect();
    let mut out = QuantizedNode { children: node.children, ..Zeroable::zeroed() };
    for axis in 0..3 {
        let lo = valid.iter().map(|&l| b[axis][l]).fold(f32::INFINITY, f32::min);
        let hi = valid.iter().map(|&l| b[axis + 3][l]).fold(f32::NEG_INFINITY, f32::max);
        if valid.is_empty() {
            continue;
        }
        // A subnormal origin could be flushed to zero on the GPU: use a normal one below it.
        let origin = if lo.abs() < f32::MIN_POSITIVE && lo != 0.0 { if lo > 0.0 { 0.0 } else { -f32::MIN_POSITIVE } } else { lo };
        let extent = hi as f64 - origin as f64;
        // The smallest step that spans the extent in 255 of them.
        let mut e = if extent > 0.0 { (extent / 255.0).log2().ceil() as i32 } else { MIN_EXPONENT };
        e = e.clamp(MIN_EXPONENT, MAX_EXPONENT);
        while ((extent / step(e) as f64).ceil() as i64) > 255 {
            e += 1;
        }
        let unit = step(e) as f64;
        out.origin[axis] = origin;
        out.exponents |= ((e + 127) as u32) << (8 * axis);
        for &l in &valid {
            let q_min = ((b[axis][l] as f64 - origin as f64) / unit).floor().clamp(0.0, 255.0) as u32;
            let q_max = ((b[axis + 3][l] as f64 - origin as f64) / unit).ceil().clamp(0.0, 255.0) as u32;
            out.planes[axis] |= q_min << (8 * l);
            out.planes[axis + 3] |= q_max << (8 * l);
        }
    }
    for &l in &valid {
        out.exponents |= 1 << (24 + l);
    }
    out
}

/// The box of lane `lane` as the GPU decodes it: [min, max] per axis, `None` for an unused lane.
#[cfg(test)]
fn decoded_box(node: &QuantizedNode, lane: usize) -> Option<([f32; 3], [f32; 3])> {
    if node.exponents >> (24 + lane) & 1 == 0 {
        return None;
    }
    let q = |row: usize| node.planes[row] >> (8 * lane) & 0xff;
    let e = |axis: usize| ((node.exponents >> (8 * axis)) & 0xff) as i32 - 127;
    let min = [0, 1, 2].map(|a| decode(node.origin[a], q(a), e(a)));
    let max = [0, 1, 2].map(|a| decode(node.origin[a], q(a + 3), e(a)));
    Some((min, max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use penumbra_trace::rng::Pcg32;

    fn contains(node: &FlatNode, q: &QuantizedNode) -> Result<(), String> {
        for lane in 0..4 {
            let valid = node.bounds[0][lane] <= node.bounds[3][lane];
            match decoded_box(q, lane) {
                None if !valid => {}
                None => return Err(format!("lane {lane} lost")),
                Some(_) if !valid => return Err(format!("empty lane {lane} decoded")),
                Some((min, max)) => {
                    for a in 0..3 {
                        let (lo, hi) = (node.bounds[a][lane], node.bounds[a + 3][lane]);
                        if min[a] > lo || max[a] < hi {
                            return Err(format!("lane {lane} axis {a}: [{lo}, {hi}] decoded as [{}, {}]", min[a], max[a]));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    #[test]
    fn every_decoded_box_contains_its_exact_box() {
        let mut rng = Pcg32::new(3, 7);
        for case in 0..20_000 {
            // Scales from 1e-30 to 1e20, offsets up to 10^8 scales from the origin, flat boxes.
            let scale = 10f32.powf(50.0 * rng.next_f32() - 30.0);
            let offset = 10f32.powf(6.0 * rng.next_f32()) * (rng.next_f32() - 0.5) * scale * 100.0;
            let mut node = FlatNode { bounds: [[f32::INFINITY; 4], [f32::INFINITY; 4], [f32::INFINITY; 4], [f32::NEG_INFINITY; 4], [f32::NEG_INFINITY; 4], [f32::NEG_INFINITY; 4]], children: [1, 2, 3, 4] };
            let lanes = 1 + case % 4;
            for lane in 0..lanes {
                for a in 0..3 {
                    let x = offset + scale * (rng.next_f32() - 0.5);
                    let w = if case % 7 == 0 { 0.0 } else { scale * rng.next_f32() * rng.next_f32() };
                    node.bounds[a][lane] = x;
                    node.bounds[a + 3][lane] = x + w;
                }
            }
            let q = quantize(&node);
            contains(&node, &q).unwrap_or_else(|e| panic!("case {case} (scale {scale}, offset {offset}): {e}"));
            // Outward by less than one step per plane (two for the decode's own rounding).
            for lane in 0..lanes {
                let (min, max) = decoded_box(&q, lane).unwrap();
                for a in 0..3 {
                    let unit = step(((q.exponents >> (8 * a)) & 0xff) as i32 - 127) as f64;
                    let slack = (node.bounds[a][lane] - min[a]) as f64 + (max[a] - node.bounds[a + 3][lane]) as f64;
                    let rounding = 2.0 * f32::EPSILON as f64 * (max[a].abs().max(min[a].abs()) as f64);
                    assert!(slack <= 2.0 * unit + rounding, "case {case} lane {lane} axis {a}: {slack} over 2 steps of {unit}");
                }
            }
            assert_eq!(q.children, node.children);
        }
    }

    #[test]
    fn subnormal_and_signed_zero_origins_stay_conservative() {
        for lo in [1e-40f32, -1e-40, 0.0, -0.0, f32::MIN_POSITIVE] {
            let node = FlatNode {
                bounds: [[lo; 4], [lo; 4], [lo; 4], [lo + 1e-39; 4], [lo + 1e-39; 4], [1.0; 4]],
                children: [0; 4],
            };
            contains(&node, &quantize(&node)).unwrap_or_else(|e| panic!("{lo}: {e}"));
        }
    }
}
