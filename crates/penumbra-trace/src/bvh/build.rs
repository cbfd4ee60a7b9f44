//! Top-down binned SAH construction of a binary BVH (Wald 2007, "On fast Construction of
//! SAH-based Bounding Volume Hierarchies"), parallel over subtrees and, near the root, over
//! the binning pass itself (rayon).
//!
//! Cost: O(n log n) with [`BINS`] bins per axis. Each level of the tree passes over the
//! primitives twice, binning and partitioning (the partition also bounds both children); boxes
//! are 4-lane vectors, so the three axes' bin indices are one vector operation.

use super::Aabb;
use glam::{UVec3, Vec3, Vec3A};
use rayon::prelude::*;

/// Bins per axis. 32 is within a percent of a full sweep's SAH cost on our scenes.
const BINS: usize = 32;
/// Largest leaf; also the largest count a wide node's child reference can encode.
pub(super) const MAX_LEAF: usize = 8;
/// SAH cost of one traversal step relative to one test of a pack of four triangles.
const TRAVERSAL_COST: f32 = 1.0;
/// Leaves are tested four triangles at a time, so the SAH counts packs, not triangles
/// (Embree's "block size"): one to four triangles cost the same, and leaves fill up.
fn packs(n: u32) -> f32 {
    n.div_ceil(4) as f32
}
/// Below this depth the split is SAH; deeper subtrees split at the object median, which caps
/// the depth at MAX_SAH_DEPTH + log2(n) and so bounds the traversal stack.
pub(super) const MAX_SAH_DEPTH: usize = 48;
/// Subtrees smaller than this are built on the current thread.
const PARALLEL_SUBTREE: usize = 2048;
/// Nodes with more primitives than this bin them in parallel chunks.
const PARALLEL_BINNING: usize = 65536;

/// A primitive as the builder sees it: bounds, centroid and index into the triangle list.
/// Boxes are 4-lane (`Vec3A`) so that a union or a bin index is one SIMD operation per bound.
#[derive(Clone, Copy, Debug)]
pub(super) struct PrimInfo {
    pub min: Vec3A,
    pub max: Vec3A,
    pub centroid: Vec3A,
    pub index: u32,
}

impl PrimInfo {
    pub fn new(bounds: &Aabb, index: u32) -> PrimInfo {
        let (min, max) = (Vec3A::from(bounds.min), Vec3A::from(bounds.max));
        PrimInfo { min, max, centroid: 0.5 * (min + max), index }
    }
}

/// [`Aabb`] in 4-lane vectors, the builder's working box.
#[derive(Clone, Copy, Debug)]
struct Box3A {
    min: Vec3A,
    max: Vec3A,
}

impl Box3A {
    const EMPTY: Box3A = Box3A { min: Vec3A::splat(f32::INFINITY), max: Vec3A::splat(f32::NEG_INFINITY) };

    fn grow(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    fn add(&mut self, p: &PrimInfo) {
        self.min = self.min.min(p.min);
        self.max = self.max.max(p.max);
    }

    fn union(&mut self, other: &Box3A) {
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    fn aabb(&self) -> Aabb {
        Aabb { min: self.min.into(), max: self.max.into() }
    }

    /// [`Aabb::half_area`], the same operations.
    fn half_area(&self) -> f32 {
        self.aabb().half_area()
    }
}

/// A node's primitive bounds and centroid bounds, gathered by the pass that made the node.
#[derive(Clone, Copy)]
struct NodeBounds {
    bounds: Box3A,
    centroids: Box3A,
}

impl NodeBounds {
    const EMPTY: NodeBounds = NodeBounds { bounds: Box3A::EMPTY, centroids: Box3A::EMPTY };

    fn add(&mut self, p: &PrimInfo) {
        self.bounds.add(p);
        self.centroids.grow(p.centroid);
    }

    fn merge(mut self, other: &NodeBounds) -> NodeBounds {
        self.bounds.union(&other.bounds);
        self.centroids.union(&other.centroids);
        self
    }
}

/// The binary tree, before it is collapsed into the wide layout.
pub(super) enum BuildNode {
    /// `count` primitives starting at `start` in the builder's (reordered) primitive array.
    Leaf {
        bounds: Aabb,
        start: u32,
        count: u32,
    },
    Inner {
        bounds: Aabb,
        children: Box<[BuildNode; 2]>,
    },
}

impl BuildNode {
    pub fn bounds(&self) -> &Aabb {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Inner { bounds, .. } => bounds,
        }
    }
}

/// Builds the tree, reordering `prims` so that every leaf is a contiguous range.
pub(super) fn build(prims: &mut [PrimInfo]) -> BuildNode {
    let bounds = bounds_of(prims);
    build_range(prims, bounds, 0, 0)
}

/// `bounds` are `prims`' own, from the partition that made this node (each pass over the
/// primitives does two jobs: binning here, partitioning and bounding the children).
fn build_range(prims: &mut [PrimInfo], node: NodeBounds, offset: usize, depth: usize) -> BuildNode {
    let bounds = node.bounds.aabb();
    let n = prims.len();
    let leaf = || BuildNode::Leaf { bounds, start: offset as u32, count: n as u32 };
    if n <= 1 {
        return leaf();
    }
    let split = if depth >= MAX_SAH_DEPTH {
        median_split(prims, &node.centroids.aabb())
    } else {
        match best_sah_split(prims, &node.centroids.aabb()) {
            // SAH: one traversal step plus both sides' tests against testing all n here.
            Some(split)
                if n > MAX_LEAF
                    || TRAVERSAL_COST * bounds.half_area() + split.cost < packs(n as u32) * bounds.half_area() =>
            {
                partition(prims, |p| split.bin_of(p.centroid) < split.bin)
            }
            Some(_) => return leaf(),
            // All centroids coincide: nothing to bin, so split by count.
            None if n > MAX_LEAF => {
                let (left, right) = prims.split_at(n / 2);
                (n / 2, bounds_of(left), bounds_of(right))
            }
            None => return leaf(),
        }
    };
    let (mid, left_bounds, right_bounds) = split;
    let (left, right) = prims.split_at_mut(mid);
    let (l, r) = if n > PARALLEL_SUBTREE {
        rayon::join(
            || build_range(left, left_bounds, offset, depth + 1),
            || build_range(right, right_bounds, offset + mid, depth + 1),
        )
    } else {
        (build_range(left, left_bounds, offset, depth + 1), build_range(right, right_bounds, offset + mid, depth + 1))
    };
    BuildNode::Inner { bounds, children: Box::new([l, r]) }
}

fn bounds_of(prims: &[PrimInfo]) -> NodeBounds {
    let fold = |mut b: NodeBounds, p: &PrimInfo| {
        b.add(p);
        b
    };
    if prims.len() > PARALLEL_BINNING {
        prims
            .par_chunks(PARALLEL_BINNING / 4)
            .map(|c| c.iter().fold(NodeBounds::EMPTY, fold))
            .reduce(|| NodeBounds::EMPTY, |a, b| a.merge(&b))
    } else {
        prims.iter().fold(NodeBounds::EMPTY, fold)
    }
}

/// A chosen plane: primitives whose centroid falls in a bin below `bin` on `axis` go left.
struct Split {
    axis: usize,
    bin: usize,
    origin: f32,
    scale: f32,
    /// Bins of this node (fewer than [`BINS`] for small nodes).
    bins: usize,
    /// Σ half-area × packs over both sides (the SAH cost without constants).
    cost: f32,
}

impl Split {
    fn bin_of(&self, c: Vec3A) -> usize {
        bin_index(c[self.axis], self.origin, self.scale, self.bins)
    }
}

fn bin_index(x: f32, origin: f32, scale: f32, bins: usize) -> usize {
    (((x - origin) * scale) as usize).min(bins - 1)
}

/// Bins for a node of `n` primitives: [`BINS`], or about one per primitive in small nodes,
/// where setting up and sweeping 32 bins per axis cost more than the binning itself.
fn bin_count(n: usize) -> usize {
    n.clamp(4, BINS)
}

#[derive(Clone, Copy)]
struct Bins {
    bounds: [[Box3A; BINS]; 3],
    counts: [[u32; BINS]; 3],
}

impl Bins {
    fn new() -> Self {
        Bins { bounds: [[Box3A::EMPTY; BINS]; 3], counts: [[0; BINS]; 3] }
    }

    /// The three axes' bins at once: [`bin_index`]'s operations, lane-wise.
    fn add(&mut self, p: &PrimInfo, origin: Vec3A, scale: Vec3A, bins: usize) {
        let b = ((p.centroid - origin) * scale).as_uvec3().min(UVec3::splat(bins as u32 - 1));
        for axis in 0..3 {
            let b = b[axis] as usize;
            self.bounds[axis][b].add(p);
            self.counts[axis][b] += 1;
        }
    }

    fn merge(mut self, other: &Bins) -> Bins {
        for axis in 0..3 {
            for b in 0..BINS {
                self.bounds[axis][b].union(&other.bounds[axis][b]);
                self.counts[axis][b] += other.counts[axis][b];
            }
        }
        self
    }
}

fn best_sah_split(prims: &[PrimInfo], centroids: &Aabb) -> Option<Split> {
    let extent = centroids.max - centroids.min;
    if extent.max_element() <= 0.0 {
        return None;
    }
    // A flat axis bins everything into bin 0, which the sweep then never splits.
    let nbins = bin_count(prims.len());
    let scale = Vec3::select(extent.cmpgt(Vec3::ZERO), nbins as f32 * (1.0 - 1e-6) / extent, Vec3::ZERO);
    let (origin, scale_a) = (Vec3A::from(centroids.min), Vec3A::from(scale));
    let bins = if prims.len() > PARALLEL_BINNING {
        prims
            .par_chunks(PARALLEL_BINNING / 4)
            .map(|chunk| {
                let mut bins = Bins::new();
                chunk.iter().for_each(|p| bins.add(p, origin, scale_a, nbins));
                bins
            })
            .reduce(Bins::new, |a, b| a.merge(&b))
    } else {
        let mut bins = Bins::new();
        prims.iter().for_each(|p| bins.add(p, origin, scale_a, nbins));
        bins
    };
    let mut best: Option<Split> = None;
    for axis in 0..3 {
        if scale[axis] == 0.0 {
            continue;
        }
        // right_cost[b]: half-area × packs of bins b.. (the right side of a plane before b).
        let mut right_cost = [0.0f32; BINS];
        let mut acc = Box3A::EMPTY;
        let mut count = 0u32;
        for b in (1..nbins).rev() {
            acc.union(&bins.bounds[axis][b]);
            count += bins.counts[axis][b];
            right_cost[b] = if count > 0 { acc.half_area() * packs(count) } else { 0.0 };
        }
        let mut acc = Box3A::EMPTY;
        let mut count = 0u32;
        for (b, right) in right_cost.iter().enumerate().take(nbins).skip(1) {
            acc.union(&bins.bounds[axis][b - 1]);
            count += bins.counts[axis][b - 1];
            if count == 0 || count as usize == prims.len() {
                continue;
            }
            let cost = acc.half_area() * packs(count) + right;
            if best.as_ref().is_none_or(|s| cost < s.cost) {
                best = Some(Split { axis, bin: b, origin: centroids.min[axis], scale: scale[axis], bins: nbins, cost });
            }
        }
    }
    best
}

/// Object-median split along the largest centroid extent.
fn median_split(prims: &mut [PrimInfo], centroids: &Aabb) -> (usize, NodeBounds, NodeBounds) {
    let extent = centroids.max - centroids.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = prims.len() / 2;
    prims.select_nth_unstable_by(mid, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    let (left, right) = prims.split_at(mid);
    (mid, bounds_of(left), bounds_of(right))
}

/// In-place two-pointer partition (Hoare): elements satisfying `left` first. Returns their
/// count and both sides' bounds, gathered on the way.
fn partition(prims: &mut [PrimInfo], left: impl Fn(&PrimInfo) -> bool) -> (usize, NodeBounds, NodeBounds) {
    let (mut i, mut j) = (0, prims.len());
    let (mut lb, mut rb) = (NodeBounds::EMPTY, NodeBounds::EMPTY);
    while i < j {
        if left(&prims[i]) {
            lb.add(&prims[i]);
            i += 1;
        } else {
            j -= 1;
            prims.swap(i, j);
            rb.add(&prims[j]);
        }
    }
    (i, lb, rb)
}
