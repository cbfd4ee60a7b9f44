//! The BVH as plain arrays, for a tracer outside this crate (penumbra's GPU `ray_traced`): the
//! very nodes and triangle packs the CPU traverses, so one builder serves both and the two
//! walk the same tree.
//!
//! Layout (what a GPU traversal reads, one invocation per ray):
//! - nodes: 4-wide, child boxes as structure-of-arrays rows in full f32 (no quantisation:
//!   the robust slab test's conservative bounds, Ize 2013, hold only for the exact boxes the
//!   CPU tests too), then the four child references: 112 bytes, seven 16-byte loads.
//! - triangles: packs of four, nine rows of four floats (v0.x, v0.y, … v2.z per lane), in
//!   leaf order; a leaf is one contiguous run of packs, tested with 4-wide vector arithmetic
//!   whose lanes are the CPU's lanes: 144 bytes per pack, 36 per triangle when packs are full.
//! - pack meshes: the scene mesh of each lane (u32::MAX in unused lanes), for rays that must
//!   ignore one mesh (an area light's own emitter): 16 bytes per pack.
//! - pack triangles: each lane's triangle within its mesh (u32::MAX in unused lanes), for
//!   rays that read a hit's texture coordinates (cut-out and translucent casters): 16 bytes
//!   per pack.

use super::{Bvh, LEAF_BIT, LEAF_COUNT_SHIFT, LEAF_START_MASK, NO_PRIM, NO_ROOT, PrimRef};

/// One 4-wide node: `bounds[row][lane]`, rows min x, min y, min z, max x, max y, max z (an
/// unused lane holds an inverted box no slab test passes), and the child references.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatNode {
    pub bounds: [[f32; 4]; 6],
    pub children: [u32; 4],
}

/// A BVH's arrays; see the module documentation for the layout.
#[derive(Clone, Debug, PartialEq)]
pub struct FlatBvh {
    pub nodes: Vec<FlatNode>,
    /// `packs[p][3 · vertex + axis][lane]`.
    pub packs: Vec<[[f32; 4]; 9]>,
    /// `pack_meshes[p][lane]`: the lane's scene mesh, u32::MAX where the lane is unused.
    pub pack_meshes: Vec<[u32; 4]>,
    /// `pack_triangles[p][lane]`: the lane's index into its mesh's triangles, u32::MAX where
    /// the lane is unused.
    pub pack_triangles: Vec<[u32; 4]>,
    /// The root's child reference ([`FlatBvh::NO_ROOT`] without triangles).
    pub root: u32,
    /// The most entries an any-hit walk that continues with one hit child and pushes the
    /// others can hold at once: over root-to-leaf paths, the largest sum of (children − 1).
    /// A stack this deep never overflows.
    pub stack_entries: u32,
    pub triangles: usize,
}

impl FlatBvh {
    /// Bit 31 of a child reference marks a leaf.
    pub const LEAF_BIT: u32 = LEAF_BIT;
    /// A leaf's triangle count − 1 sits in the bits from here up to bit 31.
    pub const LEAF_COUNT_SHIFT: u32 = LEAF_COUNT_SHIFT;
    /// A leaf's first pack sits in the bits below LEAF_COUNT_SHIFT.
    pub const LEAF_START_MASK: u32 = LEAF_START_MASK;
    /// The root reference of a BVH without triangles.
    pub const NO_ROOT: u32 = NO_ROOT;
    /// The slab test widens every far distance by this factor (1 + 2γ₃, Ize 2013), so a box
    /// never rejects a ray the watertight triangle test accepts.
    pub const ROBUST_FAR: f32 = super::traverse::ROBUST_FAR;

}

impl Bvh {
    /// The BVH's arrays (copies), for a tracer outside this crate.
    pub fn flatten(&self) -> FlatBvh {
        let nodes = self.nodes.iter().map(|n| FlatNode { bounds: n.bounds.map(|r| r.to_array()), children: n.children }).collect();
        let packs = self.packs.iter().map(|p| p.rows().map(|r| r.to_array())).collect();
        let lanes = |field: fn(&PrimRef) -> u32| -> Vec<[u32; 4]> {
            self.prim_refs.chunks(4).map(|c| [0, 1, 2, 3].map(|lane| c.get(lane).filter(|p| **p != NO_PRIM).map_or(u32::MAX, field))).collect()
        };
        let (pack_meshes, pack_triangles) = (lanes(|p| p.mesh), lanes(|p| p.triangle));
        FlatBvh { nodes, packs, pack_meshes, pack_triangles, root: self.root, stack_entries: self.stack_entries(), triangles: self.triangle_count }
    }

    /// See [`FlatBvh::stack_entries`].
    fn stack_entries(&self) -> u32 {
        if self.root == NO_ROOT || self.root & LEAF_BIT != 0 {
            return 0;
        }
        // Iterative over (node, entries pushed above it), so a deep tree cannot overflow ours.
        let mut most = 0;
        let mut todo = vec![(self.root, 0u32)];
        while let Some((node, above)) = todo.pop() {
            let node = &self.nodes[node as usize];
            let valid: Vec<u32> = (0..4).filter(|&l| node.bounds[0][l] <= node.bounds[3][l]).map(|l| node.children[l]).collect();
            let here = above + valid.len().saturating_sub(1) as u32;
            most = most.max(here);
            todo.extend(valid.into_iter().filter(|c| c & LEAF_BIT == 0).map(|c| (c, here)));
        }
        most
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Bvh, PrimRef};
    use glam::Vec3;

    /// Triangles spaced and sized in a geometric series along x: every binned SAH split
    /// peels the largest ones off, so the tree gets about one level per few triangles.
    pub fn chain(count: usize) -> Vec<[Vec3; 3]> {
        (0..count)
            .map(|i| {
                let s = 1.6f32.powi(i as i32);
                [Vec3::new(s, 0.0, 0.0), Vec3::new(1.3 * s, 0.0, 0.0), Vec3::new(s, 0.3 * s, 0.0)]
            })
            .collect()
    }

    #[test]
    fn flattening_keeps_every_triangle_and_bounds_the_stack() {
        let triangles = chain(120);
        let refs = (0..120).map(|i| PrimRef { mesh: i % 2, triangle: i }).collect();
        let bvh = Bvh::from_triangles(triangles, refs).unwrap();
        let flat = bvh.flatten();
        let lanes = flat.pack_meshes.iter().flatten().filter(|&&m| m != u32::MAX).count();
        assert_eq!((lanes, flat.triangles, flat.packs.len(), flat.nodes.len()), (120, 120, bvh.packs.len(), bvh.nodes.len()));
        let mut triangles: Vec<u32> = flat.pack_triangles.iter().flatten().copied().filter(|&t| t != u32::MAX).collect();
        triangles.sort();
        assert_eq!(triangles, (0..120).collect::<Vec<u32>>(), "every triangle once");
        let mut pairs = flat.pack_meshes.iter().flatten().zip(flat.pack_triangles.iter().flatten());
        assert!(pairs.all(|(&m, &t)| if t == u32::MAX { m == u32::MAX } else { m == t % 2 }), "each lane's mesh beside its triangle");
        let depth = bvh.stats().max_depth as u32;
        assert!(flat.stack_entries <= 3 * depth, "{} entries for {depth} levels", flat.stack_entries);
        assert!(flat.stack_entries > 24, "the chain should need a deep stack: {} entries, {depth} levels", flat.stack_entries);
        assert_eq!(super::super::Bvh::from_triangles(Vec::new(), Vec::new()).unwrap().flatten().stack_entries, 0);
    }
}
