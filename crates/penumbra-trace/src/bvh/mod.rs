//! A 4-wide bounding volume hierarchy over every triangle of a scene, and the ray queries on it.
//!
//! Built as a binary binned-SAH tree (`build.rs`), then collapsed into 4-wide nodes whose child
//! boxes are stored as structure-of-arrays, so one slab test (Kay & Kajiya 86) checks four
//! boxes with 4-lane arithmetic (the layout of Embree's BVH4, Wald et al. 2014). Leaf triangles
//! are copied into packs of four (`packs.rs`) in leaf order, so a leaf is one contiguous run of
//! memory tested four triangles at a time.
//!
//! Transmittance ([`Bvh::transmittance`]) is an any-hit walk that does not stop at the first
//! hit: it multiplies a factor per hit triangle, T = ((1 · f₁) · f₂) · …, in the walk's order,
//! which a tracer that must reproduce T bit for bit (the GPU's `ray_traced`) follows:
//! - from an inner node, the hit child with the smallest entry distance next (the lowest lane
//!   among equal ones), the other hit children pushed in ascending lane order, so that they
//!   are popped in descending lane order;
//! - in a leaf, its packs in order and in each pack the hit lanes in ascending order.
//!
//! A factor ≤ 0 ends the walk with 0 (a blocker, as in [`Bvh::occluded`]). Two factors
//! multiply to the same bits in either order, so only rays that cross three or more surfaces
//! with factors other than 1 depend on the order; where the walk's boxes differ (the GPU's are
//! quantised), such rays may differ in the last bits.
//!
//! Each triangle is in exactly one leaf (the build partitions triangles; it never splits or
//! copies them), so it is multiplied at most once. A ray exactly through an edge or vertex
//! hits every triangle there (the watertight test's zero counts as either side): a blocker
//! blocks either way, but a translucent surface would be counted twice along the edge between
//! two of its triangles. So a hit on an edge or vertex that the tie-break
//! ([`crate::triangle::owns_ties`], a top-left rule in the ray's sheared frame) gives to
//! another triangle multiplies nothing, unless its factor is 0: an edge between two
//! triangles counts once, a vertex inside a fan once. Such rays are rare (an edge is
//! measure-zero) but not negligible in tests: a sun straight down on a quad's diagonal with
//! receivers on a dyadic grid crosses it exactly.

mod build;
mod flat;
mod packs;
mod traverse;

use crate::reference::TraceError;
pub use flat::{FlatBvh, FlatNode};
use build::{BuildNode, PrimInfo};
use glam::{Vec2, Vec3, Vec4};
use packs::TrianglePack;
use penumbra_scene::Scene;
use rayon::prelude::*;

/// Axis-aligned box; empty when `min > max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(&mut self, other: &Aabb) {
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Half the surface area (the SAH's measure); 0 for an empty box.
    pub fn half_area(&self) -> f32 {
        let e = (self.max - self.min).max(Vec3::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

/// Which scene triangle a BVH triangle is: indices into `Scene::meshes` and `Mesh::triangles`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PrimRef {
    pub mesh: u32,
    pub triangle: u32,
}

/// A ray segment: points `ws_origin + t · ws_direction` for t in (0, t_max].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub ws_origin: Vec3,
    /// Need not be unit; t is measured in its length.
    pub ws_direction: Vec3,
    pub t_max: f32,
}

/// The closest hit along a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub mesh: u32,
    pub triangle: u32,
    pub t: f32,
    /// Barycentric weights of the triangle's second and third vertex.
    pub barycentrics: Vec2,
    /// Unit normal of the triangle's front face (counter-clockwise seen from it).
    pub ws_geometric_normal: Vec3,
}

/// One triangle a [`Bvh::transmittance`] walk crosses, as its factor sees it.
pub struct Crossing<'a> {
    pub prim: PrimRef,
    hits: &'a packs::PackHits,
    lane: usize,
}

impl Crossing<'_> {
    /// The barycentric weights (b1, b2) of the triangle's second and third vertex where the
    /// ray crosses it: the bits [`Hit::barycentrics`] holds for the same ray and triangle.
    /// Cost: one division.
    pub fn barycentrics(&self) -> Vec2 {
        let hit = self.hits.hit(self.lane);
        Vec2::new(hit.b1, hit.b2)
    }
}

/// Four children per node; child boxes as [min x, min y, min z, max x, max y, max z] × lane.
/// Unused lanes hold an inverted box that no slab test passes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node4 {
    bounds: [Vec4; 6],
    children: [u32; 4],
}

impl Node4 {
    const EMPTY: Node4 = Node4 {
        bounds: [
            Vec4::INFINITY,
            Vec4::INFINITY,
            Vec4::INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::NEG_INFINITY,
            Vec4::NEG_INFINITY,
        ],
        children: [0; 4],
    };
}

/// Child references: bit 31 marks a leaf, bits 27..31 hold its triangle count − 1, bits 0..27
/// its first triangle pack. Otherwise the value is a node index.
const LEAF_BIT: u32 = 1 << 31;
const LEAF_COUNT_SHIFT: u32 = 27;
const LEAF_START_MASK: u32 = (1 << LEAF_COUNT_SHIFT) - 1;
/// The root reference of a BVH without triangles.
const NO_ROOT: u32 = u32::MAX;

fn leaf_ref(start: u32, count: u32) -> u32 {
    debug_assert!(count >= 1 && count as usize <= build::MAX_LEAF && start <= LEAF_START_MASK);
    LEAF_BIT | ((count - 1) << LEAF_COUNT_SHIFT) | start
}

/// A BVH over a scene's triangles. Immutable after [`Bvh::build`]; queries take `&self` and
/// run from any number of threads.
pub struct Bvh {
    nodes: Vec<Node4>,
    root: u32,
    /// Triangles in leaf order, four to a pack; a leaf's last pack may have unused lanes.
    packs: Vec<TrianglePack>,
    /// `prim_refs[4 · pack + lane]` names the scene triangle in that lane.
    prim_refs: Vec<PrimRef>,
    triangle_count: usize,
    ws_bounds: Aabb,
    /// Levels of wide nodes on the longest root-to-leaf path (sizes the traversal stack).
    max_depth: usize,
}

/// The reference stored in unused pack lanes (never reported: those lanes are masked).
const NO_PRIM: PrimRef = PrimRef { mesh: u32::MAX, triangle: u32::MAX };

/// Sizes of a built BVH, for benchmarks and logs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BvhStats {
    pub triangles: usize,
    pub nodes: usize,
    pub leaves: usize,
    pub max_depth: usize,
}

/// Scenes larger than this do not fit the child reference encoding.
pub const MAX_TRIANGLES: usize = LEAF_START_MASK as usize + 1;

impl Bvh {
    /// Builds the BVH over every finite triangle of every mesh of `scene` (rayon-parallel;
    /// about 80 ms for 235k triangles on 2 cores). Fails past [`MAX_TRIANGLES`].
    pub fn build(scene: &Scene) -> Result<Bvh, TraceError> {
        let mut triangles = Vec::with_capacity(scene.triangle_count());
        let mut prim_refs = Vec::with_capacity(scene.triangle_count());
        for (m, mesh) in scene.meshes.iter().enumerate() {
            for (t, tri) in mesh.triangles.iter().enumerate() {
                let v = tri.map(|i| mesh.ws_positions[i as usize]);
                if v.iter().all(|p| p.is_finite()) {
                    triangles.push(v);
                    prim_refs.push(PrimRef { mesh: m as u32, triangle: t as u32 });
                }
            }
        }
        Bvh::from_triangles(triangles, prim_refs)
    }

    /// Builds the BVH over explicit triangles; `prim_refs[i]` names triangle `i` in hits.
    pub fn from_triangles(triangles: Vec<[Vec3; 3]>, prim_refs: Vec<PrimRef>) -> Result<Bvh, TraceError> {
        if triangles.len() != prim_refs.len() {
            return Err(TraceError::Invalid(format!("{} triangles but {} PrimRefs", triangles.len(), prim_refs.len())));
        }
        if triangles.len() > MAX_TRIANGLES {
            return Err(TraceError::Invalid(format!("{} triangles exceed the BVH's {MAX_TRIANGLES}", triangles.len())));
        }
        let mut prims: Vec<PrimInfo> = triangles
            .par_iter()
            .enumerate()
            .map(|(i, v)| {
                let mut bounds = Aabb::EMPTY;
                v.iter().for_each(|&p| bounds.grow(p));
                PrimInfo::new(&bounds, i as u32)
            })
            .collect();
        let mut bvh = Bvh {
            nodes: Vec::new(),
            root: NO_ROOT,
            packs: Vec::new(),
            prim_refs: Vec::new(),
            triangle_count: triangles.len(),
            ws_bounds: Aabb::EMPTY,
            max_depth: 0,
        };
        if prims.is_empty() {
            return Ok(bvh);
        }
        let tree = build::build(&mut prims);
        bvh.ws_bounds = *tree.bounds();
        bvh.nodes.reserve(2 * prims.len() / build::MAX_LEAF + 1);
        bvh.packs.reserve(prims.len() / 2);
        let mut flatten = Flatten { prims: &prims, triangles: &triangles, prim_refs: &prim_refs, bvh: &mut bvh };
        let root = flatten.collapse(&tree);
        bvh.root = root;
        bvh.max_depth = bvh.stats().max_depth;
        Ok(bvh)
    }

    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    /// Bounds of all triangles.
    pub fn ws_bounds(&self) -> Aabb {
        self.ws_bounds
    }

    /// The triangles' vertices, in leaf order.
    pub fn triangles(&self) -> Vec<[Vec3; 3]> {
        (0..self.prim_refs.len())
            .filter(|&s| self.prim_refs[s] != NO_PRIM)
            .map(|s| self.packs[s / 4].triangle(s % 4))
            .collect()
    }

    /// The bytes the BVH holds: its nodes, its triangle packs and their references (what it
    /// adds to the scene's own meshes).
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        self.nodes.capacity() * size_of::<Node4>() + self.packs.capacity() * size_of::<TrianglePack>() + self.prim_refs.capacity() * size_of::<PrimRef>()
    }

    pub fn stats(&self) -> BvhStats {
        let mut stats = BvhStats { triangles: self.triangle_count, nodes: self.nodes.len(), leaves: 0, max_depth: 0 };
        if self.root != NO_ROOT {
            self.visit_depth(self.root, 1, &mut stats);
        }
        stats
    }

    fn visit_depth(&self, child: u32, depth: usize, stats: &mut BvhStats) {
        stats.max_depth = stats.max_depth.max(depth);
        if child & LEAF_BIT != 0 {
            stats.leaves += 1;
            return;
        }
        let node = &self.nodes[child as usize];
        for lane in 0..4 {
            if node.bounds[0][lane] <= node.bounds[3][lane] {
                self.visit_depth(node.children[lane], depth + 1, stats);
            }
        }
    }

    /// Any hit in (0, t_max] along `ws_origin + t · ws_direction`: the shadow-ray query. Stops
    /// at the first triangle found; both faces block.
    pub fn occluded(&self, ws_origin: Vec3, ws_direction: Vec3, t_max: f32) -> bool {
        self.occluded_where(ws_origin, ws_direction, t_max, |_| true)
    }

    /// [`Bvh::occluded`] counting only the triangles `blocks` accepts (for example, not the
    /// emitter the ray aims at).
    pub fn occluded_where(
        &self,
        ws_origin: Vec3,
        ws_direction: Vec3,
        t_max: f32,
        blocks: impl FnMut(PrimRef) -> bool,
    ) -> bool {
        // `t_max > 0` is false for NaN too: a NaN segment hits nothing.
        if self.root == NO_ROOT || t_max.is_nan() || t_max <= 0.0 {
            return false;
        }
        if self.shallow() {
            traverse::occluded::<{ traverse::SHALLOW_STACK }>(self, ws_origin, ws_direction, t_max, blocks)
        } else {
            traverse::occluded::<{ traverse::DEEP_STACK }>(self, ws_origin, ws_direction, t_max, blocks)
        }
    }

    /// The product of `factor(crossing)` over every triangle hit in (0, t_max] along
    /// `ws_origin + t · ws_direction`, each once, in the order of the module documentation:
    /// the transmittance of a shadow segment through translucent and cut-out surfaces. 1 where
    /// nothing is hit; 0 as soon as a factor is ≤ 0 (or NaN), which ends the walk as
    /// [`Bvh::occluded`] would. `factor` returns values in [0, 1]; it asks for the crossing's
    /// barycentrics only where it needs them. A hit on an edge or vertex that the tie-break
    /// gives to another triangle multiplies nothing unless its factor is 0. Cost: an any-hit
    /// walk that goes on past every hit whose factor is positive.
    pub fn transmittance(&self, ws_origin: Vec3, ws_direction: Vec3, t_max: f32, factor: impl FnMut(Crossing<'_>) -> f32) -> f32 {
        if self.root == NO_ROOT || t_max.is_nan() || t_max <= 0.0 {
            return 1.0;
        }
        if self.shallow() {
            traverse::transmittance::<{ traverse::SHALLOW_STACK }>(self, ws_origin, ws_direction, t_max, factor)
        } else {
            traverse::transmittance::<{ traverse::DEEP_STACK }>(self, ws_origin, ws_direction, t_max, factor)
        }
    }

    /// The closest hit in (0, t_max], front or back face.
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.intersect_where(ray, |_, _| true)
    }

    /// The closest hit that `accept(prim, front_facing)` accepts; rejected triangles are
    /// transparent (for example, back faces of single-sided materials for camera rays).
    pub fn intersect_where(&self, ray: &Ray, mut accept: impl FnMut(PrimRef, bool) -> bool) -> Option<Hit> {
        self.intersect_where_at(ray, |prim, front_facing, _| accept(prim, front_facing))
    }

    /// The closest hit that `accept(prim, front_facing, barycentrics)` accepts, the
    /// barycentrics being the candidate's [`Hit::barycentrics`]: a cut-out's alpha test.
    pub fn intersect_where_at(&self, ray: &Ray, mut accept: impl FnMut(PrimRef, bool, Vec2) -> bool) -> Option<Hit> {
        if self.root == NO_ROOT || ray.t_max.is_nan() || ray.t_max <= 0.0 {
            return None;
        }
        let accept = |prim, front_facing, hit: crate::triangle::TriangleHit| accept(prim, front_facing, Vec2::new(hit.b1, hit.b2));
        let (slot, hit) = if self.shallow() {
            traverse::closest::<{ traverse::SHALLOW_STACK }>(self, ray, accept)
        } else {
            traverse::closest::<{ traverse::DEEP_STACK }>(self, ray, accept)
        }?;
        let [v0, v1, v2] = self.packs[slot as usize / 4].triangle(slot as usize % 4);
        let prim = self.prim_refs[slot as usize];
        Some(Hit {
            mesh: prim.mesh,
            triangle: prim.triangle,
            t: hit.t,
            barycentrics: Vec2::new(hit.b1, hit.b2),
            ws_geometric_normal: (v1 - v0).cross(v2 - v0).normalize_or_zero(),
        })
    }

    /// Does the short traversal stack suffice?
    fn shallow(&self) -> bool {
        3 * self.max_depth < traverse::SHALLOW_STACK
    }

    /// Calls `visit` with every triangle whose bounds overlap `query` (touching counts), and
    /// its vertices: the candidates an object-space algorithm tests exactly. Cost: the nodes
    /// whose boxes overlap.
    pub fn for_each_overlapping(&self, query: &Aabb, mut visit: impl FnMut(PrimRef, [Vec3; 3])) {
        self.for_each_where(
            |min, max| min.cmple(query.max).all() && max.cmpge(query.min).all(),
            |prim, v| {
                visit(prim, v);
                std::ops::ControlFlow::Continue(())
            },
        );
    }

    /// Calls `visit` with every triangle whose bounds `keep(min, max)` accepts, opening only
    /// the nodes whose boxes it accepts: `keep` must accept every box that contains an accepted
    /// one (a conservative region test, such as a frustum's planes against a box). `visit`
    /// breaks the walk off when it has what it needs.
    pub fn for_each_where(&self, keep: impl Fn(Vec3, Vec3) -> bool, mut visit: impl FnMut(PrimRef, [Vec3; 3]) -> std::ops::ControlFlow<()>) {
        if self.root == NO_ROOT {
            return;
        }
        let mut todo = vec![self.root];
        while let Some(child) = todo.pop() {
            if child & LEAF_BIT != 0 {
                for (pack, lanes) in traverse::leaf_packs(child) {
                    for lane in 0..lanes {
                        let v = self.packs[pack].triangle(lane);
                        if keep(v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2])) && visit(self.prim_refs[4 * pack + lane], v).is_break() {
                            return;
                        }
                    }
                }
                continue;
            }
            let node = &self.nodes[child as usize];
            for lane in 0..4 {
                let b = &node.bounds;
                let (min, max) = (Vec3::new(b[0][lane], b[1][lane], b[2][lane]), Vec3::new(b[3][lane], b[4][lane], b[5][lane]));
                if min.cmple(max).all() && keep(min, max) {
                    todo.push(node.children[lane]);
                }
            }
        }
    }

    /// [`Bvh::occluded`] for many rays, in parallel (rayon); results in input order.
    pub fn occluded_batch(&self, rays: &[Ray]) -> Vec<bool> {
        rays.par_iter().with_min_len(256).map(|r| self.occluded(r.ws_origin, r.ws_direction, r.t_max)).collect()
    }

    /// [`Bvh::intersect`] for many rays, in parallel (rayon); results in input order.
    pub fn intersect_batch(&self, rays: &[Ray]) -> Vec<Option<Hit>> {
        rays.par_iter().with_min_len(256).map(|r| self.intersect(r)).collect()
    }
}

/// The state of turning the binary build tree into wide nodes and triangle packs.
struct Flatten<'a> {
    prims: &'a [PrimInfo],
    triangles: &'a [[Vec3; 3]],
    prim_refs: &'a [PrimRef],
    bvh: &'a mut Bvh,
}

impl Flatten<'_> {
    /// Emits `node`: a leaf as packs of its triangles, an inner node with its largest-area
    /// descendants until it has four children (the usual BVH2 → BVH4 collapse). Returns the
    /// child reference.
    fn collapse(&mut self, node: &BuildNode) -> u32 {
        let children = match node {
            BuildNode::Leaf { start, count, .. } => return self.emit_leaf(*start as usize, *count as usize),
            BuildNode::Inner { children, .. } => children,
        };
        let mut slots: [&BuildNode; 4] = [&children[0], &children[1], &children[1], &children[1]];
        let mut used = 2;
        while used < 4 {
            let widest = slots[..used]
                .iter()
                .enumerate()
                .filter(|(_, n)| matches!(n, BuildNode::Inner { .. }))
                .max_by(|a, b| a.1.bounds().half_area().total_cmp(&b.1.bounds().half_area()));
            let Some((i, BuildNode::Inner { children: grand, .. })) = widest.map(|(i, n)| (i, *n)) else { break };
            slots[i] = &grand[0];
            slots[used] = &grand[1];
            used += 1;
        }
        let index = self.bvh.nodes.len();
        self.bvh.nodes.push(Node4::EMPTY);
        let mut wide = Node4::EMPTY;
        for (lane, child) in slots.into_iter().take(used).enumerate() {
            let b = child.bounds();
            for axis in 0..3 {
                wide.bounds[axis][lane] = b.min[axis];
                wide.bounds[axis + 3][lane] = b.max[axis];
            }
            wide.children[lane] = self.collapse(child);
        }
        self.bvh.nodes[index] = wide;
        index as u32
    }

    fn emit_leaf(&mut self, start: usize, count: usize) -> u32 {
        let first_pack = self.bvh.packs.len() as u32;
        for chunk in self.prims[start..start + count].chunks(4) {
            let mut tris = [[Vec3::ZERO; 3]; 4];
            chunk.iter().zip(&mut tris).for_each(|(p, t)| *t = self.triangles[p.index as usize]);
            self.bvh.packs.push(TrianglePack::new(&tris[..chunk.len()]));
            let refs = chunk.iter().map(|p| self.prim_refs[p.index as usize]);
            self.bvh.prim_refs.extend(refs.chain(std::iter::repeat(NO_PRIM)).take(4));
        }
        leaf_ref(first_pack, count as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;
    use crate::triangle::WatertightRay;

    fn soup(count: usize, rng: &mut Pcg32) -> Vec<[Vec3; 3]> {
        let mut p = || Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - Vec3::splat(2.0);
        (0..count)
            .map(|_| {
                let c = p();
                [c, c + 0.3 * p(), c + 0.3 * p()]
            })
            .collect()
    }

    fn refs(n: usize) -> Vec<PrimRef> {
        (0..n as u32).map(|i| PrimRef { mesh: i % 3, triangle: i }).collect()
    }

    #[test]
    fn queries_equal_brute_force_over_a_triangle_soup() {
        let mut rng = Pcg32::new(1, 2);
        let triangles = soup(700, &mut rng);
        let bvh = Bvh::from_triangles(triangles.clone(), refs(triangles.len())).unwrap();
        assert_eq!((bvh.triangle_count(), bvh.triangles().len()), (700, 700));
        for _ in 0..3000 {
            let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 6.0 - Vec3::splat(3.0);
            let d = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - Vec3::splat(0.5);
            let t_max = 8.0 * rng.next_f32();
            let ray = WatertightRay::new(o, d);
            let brute = triangles
                .iter()
                .enumerate()
                .filter_map(|(i, t)| ray.intersect(t[0], t[1], t[2], t_max).map(|h| (h.t, i)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let hit = bvh.intersect(&Ray { ws_origin: o, ws_direction: d, t_max });
            assert_eq!(hit.map(|h| (h.t, h.triangle as usize)), brute);
            assert_eq!(bvh.occluded(o, d, t_max), brute.is_some());
            // Filters: only mesh 1 blocks, only front faces are accepted.
            let mesh1 = triangles
                .iter()
                .enumerate()
                .any(|(i, t)| i % 3 == 1 && ray.intersect(t[0], t[1], t[2], t_max).is_some());
            assert_eq!(bvh.occluded_where(o, d, t_max, |p| p.mesh == 1), mesh1);
            let front = |t: &[Vec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).dot(d) < 0.0;
            let brute_front = triangles
                .iter()
                .enumerate()
                .filter(|(_, t)| front(t))
                .filter_map(|(i, t)| ray.intersect(t[0], t[1], t[2], t_max).map(|h| (h.t, i)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let hit = bvh.intersect_where(&Ray { ws_origin: o, ws_direction: d, t_max }, |_, is_front| is_front);
            assert_eq!(hit.map(|h| (h.t, h.triangle as usize)), brute_front);
        }
    }

    /// Transmittance visits every hit triangle once: with blocking factors it answers as
    /// `occluded` does, bit for bit; with partial ones it is the product over the hits.
    #[test]
    fn transmittance_is_occluded_for_blockers_and_the_product_over_hits_otherwise() {
        let mut rng = Pcg32::new(3, 8);
        let triangles = soup(700, &mut rng);
        let bvh = Bvh::from_triangles(triangles.clone(), refs(triangles.len())).unwrap();
        let mut slots: Vec<PrimRef> = bvh.prim_refs.iter().copied().filter(|&p| p != NO_PRIM).collect();
        slots.sort_by_key(|p| p.triangle);
        slots.dedup();
        assert_eq!(slots.len(), 700, "every triangle in exactly one leaf lane");
        let factor = |p: PrimRef| [0.5, 0.8, 0.9][p.mesh as usize];
        let mut partial = 0;
        for _ in 0..3000 {
            let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 6.0 - Vec3::splat(3.0);
            let d = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - Vec3::splat(0.5);
            let t_max = 8.0 * rng.next_f32();
            let occluded = bvh.occluded(o, d, t_max);
            assert_eq!(bvh.transmittance(o, d, t_max, |_| 0.0), if occluded { 0.0 } else { 1.0 });
            let only_mesh1 = bvh.transmittance(o, d, t_max, |c| if c.prim.mesh == 1 { 0.0 } else { 1.0 });
            assert_eq!(only_mesh1 == 0.0, bvh.occluded_where(o, d, t_max, |p| p.mesh == 1));
            let ray = WatertightRay::new(o, d);
            let hits: Vec<usize> = (0..triangles.len()).filter(|&i| ray.intersect(triangles[i][0], triangles[i][1], triangles[i][2], t_max).is_some()).collect();
            let brute: f64 = hits.iter().map(|&i| factor(refs(700)[i]) as f64).product();
            let mut visited = Vec::new();
            let t = bvh.transmittance(o, d, t_max, |c| {
                visited.push(c.prim.triangle as usize);
                factor(c.prim)
            });
            visited.sort();
            assert_eq!(visited, hits, "each hit triangle visited once");
            assert!((t as f64 - brute).abs() <= 1e-6 * brute, "{t} against {brute}");
            partial += (hits.len() >= 2) as usize;
        }
        assert!(partial > 100, "{partial} rays cross two or more triangles");
    }

    #[test]
    fn box_queries_find_exactly_the_overlapping_triangles() {
        let mut rng = Pcg32::new(4, 4);
        let triangles = soup(500, &mut rng);
        let bvh = Bvh::from_triangles(triangles.clone(), refs(triangles.len())).unwrap();
        for _ in 0..200 {
            let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - Vec3::splat(2.0);
            let query = Aabb { min: c, max: c + Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) };
            let mut found: Vec<u32> = Vec::new();
            bvh.for_each_overlapping(&query, |prim, _| found.push(prim.triangle));
            found.sort();
            let brute: Vec<u32> = (0..triangles.len() as u32)
                .filter(|&i| {
                    let v = triangles[i as usize];
                    let (min, max) = (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]));
                    min.cmple(query.max).all() && max.cmpge(query.min).all()
                })
                .collect();
            assert_eq!(found, brute);
        }
    }

    #[test]
    fn coincident_triangles_and_empty_scenes_are_handled() {
        let same = vec![[Vec3::ZERO, Vec3::X, Vec3::Y]; 5000];
        let bvh = Bvh::from_triangles(same, refs(5000)).unwrap();
        assert!(bvh.stats().max_depth < 20, "{:?}", bvh.stats());
        assert!(bvh.occluded(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, 2.0));
        let empty = Bvh::from_triangles(Vec::new(), Vec::new()).unwrap();
        assert!(!empty.occluded(Vec3::ZERO, Vec3::X, f32::INFINITY));
        assert!(empty.intersect(&Ray { ws_origin: Vec3::ZERO, ws_direction: Vec3::X, t_max: 1.0 }).is_none());
        assert!(Bvh::from_triangles(vec![[Vec3::ZERO; 3]], Vec::new()).is_err());
    }
}
