//! Shadow-volume geometry for one light on the CPU: which faces face the light, each edge's
//! multiplicity, and the triangles of the volume, extruded to infinity (w = 0; see
//! [`Extrusion`] for orthographic cameras). The compute shader `extract.wgsl` is the same
//! algorithm line for line, so both emit the same triangles.
//!
//! Every volume triangle is wound so that its front face looks out of the volume; two-sided
//! stencil counts +1 per volume a pixel's surface lies in. Per triangle T facing the light:
//! the light cap is T, the dark cap T projected to infinity, and for its edge a → b the side
//! quad (b, a, a∞, b∞). Sides shared by two light-facing triangles cancel, so only edges with
//! a non-zero *multiplicity* m = Σ over the edge's faces of w_f · (±1 by the direction the face
//! walks it) are drawn, |m| times (Bergeron 86; Aldridge & Woods 04; McGuire's GPU Gems 3 ch. 11):
//! - closed 2-manifold: w_f = 1 for light-facing faces, 0 otherwise (the classic silhouette,
//!   |m| ≤ 1).
//! - anything else: w_f = −1 for light-averted faces as well, which casts them reversed. The
//!   reference tracer's triangles are opaque from both sides, so an open box lets no light
//!   through its inside walls either; a closed mesh so treated would count 2 in its shadow.

use super::adjacency::{CasterMesh, REVERSED};
use glam::{Vec3, Vec4};

/// A face whose plane passes closer to the light than this (relative to the magnitudes that
/// enter the facing test) is edge-on: it casts nothing. The margin is far above rounding, so
/// the CPU and the GPU (which may fuse multiply-adds) classify every face alike.
pub const EDGE_ON_RELATIVE: f32 = 1.0 / 65536.0;

/// What one caster does for one light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct CasterFlags {
    /// Counted with z-fail (caps at both ends); z-pass otherwise.
    pub zfail: bool,
    /// Not a closed 2-manifold: edge multiplicity with light-averted faces cast reversed.
    pub two_sided: bool,
    /// False for the emitter of an area light taken as a point at its centre.
    pub casts: bool,
}

impl CasterFlags {
    /// The bits `extract.wgsl` reads.
    /// The bits of `to_gpu` (ZFAIL, TWO_SIDED and CASTS in extract.wgsl).
    pub const ZFAIL: u32 = 1;
    pub const TWO_SIDED: u32 = 2;
    pub const CASTS: u32 = 4;

    pub fn to_gpu(self) -> u32 {
        let bit = |on: bool, bit: u32| if on { bit } else { 0 };
        bit(self.zfail, Self::ZFAIL) | bit(self.two_sided, Self::TWO_SIDED) | bit(self.casts, Self::CASTS)
    }
}

/// +1 if triangle (a, b, c) faces the homogeneous light `ws_light` ((L, 1) for a point,
/// (−direction, 0) for a directional light), −1 if it faces away, 0 if edge-on.
pub fn facing(a: Vec3, b: Vec3, c: Vec3, ws_light: Vec4) -> i32 {
    let (e1, e2) = (b - a, c - a);
    let to_light = ws_light.truncate() - a * ws_light.w;
    let d = e1.cross(e2).dot(to_light);
    let margin = EDGE_ON_RELATIVE * e1.abs().max_element() * e2.abs().max_element() * to_light.abs().max_element();
    if d > margin {
        1
    } else if d < -margin {
        -1
    } else {
        0
    }
}

/// How far volumes are extruded from one light.
///
/// Through a perspective camera a point at infinity projects onto the screen, so volumes go
/// to infinity (w = 0; Everitt & Kilgard 02). Through an orthographic one every point at
/// infinity lies off the screen (w_clip = 0) and a dark cap there could never be drawn, so
/// volumes stop at a finite distance beyond the scene instead, kept unclipped by depth
/// clamping: the homogeneous point (p − L + ε L, ε) = L + (p − L)/ε, or (d + ε p, ε) = p + d/ε
/// for a directional light. ε is a power of two, so ε L is exact and the CPU and the GPU
/// round the sum alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extrusion {
    /// (L, 1) for a point light, (−direction, 0) for a directional one.
    pub ws_light: Vec4,
    /// 0: to infinity; else ε as above.
    pub far_epsilon: f32,
}

impl Extrusion {
    /// Where `p` goes: away from the light to infinity, or to 1/ε of its distance.
    pub fn extrude(&self, p: Vec3) -> Vec4 {
        let direction = p * self.ws_light.w - self.ws_light.truncate();
        if self.far_epsilon == 0.0 {
            return direction.extend(0.0);
        }
        let anchor = if self.ws_light.w != 0.0 { self.ws_light.truncate() } else { p };
        (direction + anchor * self.far_epsilon).extend(self.far_epsilon)
    }

    /// A directional light's points at infinity are all one point: its sides are triangles
    /// and it has no dark cap.
    fn apex(&self) -> bool {
        self.ws_light.w == 0.0 && self.far_epsilon == 0.0
    }

    /// The largest power-of-two ε that still carries every caster vertex (`ws_vertices`)
    /// beyond the scene (`ws_scene_min`, `ws_scene_max`), with a factor of two to spare.
    pub fn finite(ws_light: Vec4, ws_vertices: impl Iterator<Item = Vec3>, ws_scene_min: Vec3, ws_scene_max: Vec3) -> Extrusion {
        let diagonal = (ws_scene_max - ws_scene_min).length().max(f32::MIN_POSITIVE);
        let stretch = if ws_light.w == 0.0 {
            2.0 * diagonal / ws_light.truncate().length().max(f32::MIN_POSITIVE)
        } else {
            let light = ws_light.truncate();
            let reach = light.distance(0.5 * (ws_scene_min + ws_scene_max)) + diagonal;
            let nearest = ws_vertices.map(|p| p.distance(light)).filter(|d| *d > 0.0).fold(f32::INFINITY, f32::min);
            2.0 * reach / nearest.min(reach)
        };
        let doublings = stretch.log2().ceil().clamp(1.0, 100.0) as u32;
        Extrusion { ws_light, far_epsilon: f32::from_bits((127 - doublings) << 23) }
    }
}

/// The volume triangles of one light, three vertices each, split by counting method.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VolumeStream {
    pub zpass: Vec<Vec4>,
    pub zfail: Vec<Vec4>,
}

impl VolumeStream {
    pub fn clear(&mut self) {
        self.zpass.clear();
        self.zfail.clear();
    }
}

/// The most vertices `mesh`'s volume can have for any light: caps at both ends of every
/// face, and |m| ≤ (the face count if cast two-sided, else 1) sides of six vertices per edge.
pub fn worst_case_vertices(mesh: &CasterMesh, two_sided: bool) -> usize {
    6 * mesh.triangles.len() + mesh.edges.iter().map(|e| worst_case_edge_vertices(two_sided, e.count) as usize).sum::<usize>()
}

/// The most vertices one edge's sides can have: |m| ≤ 1 on a closed mesh cast one-sided, else
/// ≤ its face count, six vertices a side.
pub fn worst_case_edge_vertices(two_sided: bool, faces: u32) -> u32 {
    6 * if two_sided { faces } else { 1 }
}

/// w_f: how face `f` enters the multiplicities and the caps.
fn face_weight(facing: i32, flags: CasterFlags) -> i32 {
    match facing {
        1 => 1,
        -1 if flags.two_sided => -1,
        _ => 0,
    }
}

/// Appends `mesh`'s shadow volume to `out`. `ws_positions` are the mesh's own vertex
/// positions; `facings` is scratch space. Cost: O(triangles + edges).
pub fn extract(
    mesh: &CasterMesh,
    ws_positions: &[Vec3],
    extrusion: Extrusion,
    flags: CasterFlags,
    facings: &mut Vec<i32>,
    out: &mut VolumeStream,
) {
    if !flags.casts {
        return;
    }
    let at = |i: u32| ws_positions[i as usize];
    let target = if flags.zfail { &mut out.zfail } else { &mut out.zpass };
    facings.clear();
    for (t, w) in mesh.triangles.iter().zip(&mesh.welded) {
        let weight = face_weight(facing(at(w[0]), at(w[1]), at(w[2]), extrusion.ws_light), flags);
        facings.push(weight);
        // z-pass needs no caps on a closed mesh: an eye ray enters through a light cap only
        // after crossing the caster itself, which the depth buffer holds.
        if weight == 0 || !(flags.zfail || flags.two_sided) {
            continue;
        }
        let order = if weight > 0 { [0, 1, 2] } else { [0, 2, 1] };
        target.extend(order.map(|k| at(t[k]).extend(1.0)));
        if flags.zfail && !extrusion.apex() {
            target.extend(order.map(|k| extrusion.extrude(at(w[k]))).into_iter().rev());
        }
    }
    for edge in &mesh.edges {
        let entries = &mesh.adjacency[edge.first as usize..(edge.first + edge.count) as usize];
        let m: i32 = entries
            .iter()
            .map(|&entry| {
                let weight = facings[(entry & !REVERSED) as usize];
                if entry & REVERSED != 0 { -weight } else { weight }
            })
            .sum();
        let (a, b) = if m > 0 { (at(edge.v[0]), at(edge.v[1])) } else { (at(edge.v[1]), at(edge.v[0])) };
        for _ in 0..m.unsigned_abs() {
            push_side(target, a, b, extrusion);
        }
    }
}

/// The side of edge a → b (as a light-facing face walks it). A quad (b, a, a∞, b∞) as two
/// triangles whose shared diagonal is opposite their first vertex (the wireframe AOV hides
/// it); one triangle where a∞ = b∞ (a directional light at infinity).
pub fn push_side(out: &mut Vec<Vec4>, a: Vec3, b: Vec3, extrusion: Extrusion) {
    let (a1, b1, a_far) = (a.extend(1.0), b.extend(1.0), extrusion.extrude(a));
    if extrusion.apex() {
        out.extend([b1, a1, a_far]);
    } else {
        let b_far = extrusion.extrude(b);
        out.extend([a1, a_far, b1, b_far, b1, a_far]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use penumbra_scene::shapes;
    use std::collections::HashMap;

    fn volume(mesh: &CasterMesh, p: &[Vec3], extrusion: Extrusion, flags: CasterFlags) -> Vec<Vec4> {
        let mut out = VolumeStream::default();
        extract(mesh, p, extrusion, flags, &mut Vec::new(), &mut out);
        [out.zpass, out.zfail].concat()
    }

    fn infinite(ws_light: Vec4) -> Extrusion {
        Extrusion { ws_light, far_epsilon: 0.0 }
    }

    /// Σ over triangles of the signed volume (divergence theorem) and whether every directed
    /// edge is matched by its reverse (a closed, consistently wound surface).
    fn signed_volume_and_closed(triangles: &[Vec4], origin: Vec3, light: Vec4) -> (f32, bool) {
        let key = |v: Vec4| v.to_array().map(f32::to_bits);
        let mut directed: HashMap<([u32; 4], [u32; 4]), i32> = HashMap::new();
        let mut volume = 0.0;
        for t in triangles.chunks_exact(3) {
            // Points at infinity sit 100 m out along their direction (from the light, for a
            // point light), which makes the volume a polyhedron.
            let place = |v: Vec4| if v.w == 0.0 { light.truncate() * light.w + 100.0 * v.truncate().normalize() } else { v.truncate() / v.w };
            let [a, b, c] = [place(t[0]), place(t[1]), place(t[2])].map(|p| p - origin);
            volume += a.dot(b.cross(c)) / 6.0;
            for k in 0..3 {
                let (from, to) = (key(t[k]), key(t[(k + 1) % 3]));
                *directed.entry((from, to)).or_default() += 1;
                *directed.entry((to, from)).or_default() -= 1;
            }
        }
        (volume, directed.values().all(|&n| n == 0))
    }

    #[test]
    fn a_closed_box_casts_a_closed_outward_volume_under_every_light_kind() {
        let g = shapes::cuboid(Vec3::new(0.0, 1.0, 0.0), Vec3::splat(0.5), Quat::from_rotation_y(0.3));
        let mesh = CasterMesh::new(&g.ws_positions, &g.triangles);
        for light in [Vec4::new(0.3, 4.0, 0.2, 1.0), Vec4::new(0.4, 1.0, 0.3, 0.0).normalize()] {
            let flags = CasterFlags { zfail: true, two_sided: false, casts: true };
            let finite = Extrusion::finite(light, g.ws_positions.iter().copied(), Vec3::splat(-5.0), Vec3::splat(5.0));
            assert!(finite.far_epsilon > 0.0 && finite.far_epsilon.to_bits() & 0x7f_ffff == 0, "ε is a power of two");
            for extrusion in [infinite(light), finite] {
                let tris = volume(&mesh, &g.ws_positions, extrusion, flags);
                let (v, closed) = signed_volume_and_closed(&tris, Vec3::new(0.0, 1.0, 0.0), light);
                assert!(closed, "{extrusion:?}: the volume has holes");
                assert!(v > 0.0, "{extrusion:?}: the volume is inside out ({v})");
            }
            let far = finite.extrude(g.ws_positions[0]);
            assert!((far.truncate() / far.w).distance(light.truncate() * light.w) > 10.0, "finite extrusion leaves the scene");
        }
    }

    #[test]
    fn a_point_light_in_a_box_face_plane_sees_that_face_edge_on() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Z);
        assert_eq!(facing(a, b, c, Vec4::new(0.3, 0.0, 0.3, 1.0)), 0);
        assert_eq!(facing(a, b, c, Vec4::new(0.3, -1.0, 0.3, 1.0)), 1, "x × z = -y faces down");
        assert_eq!(facing(a, b, c, Vec4::new(0.0, 1.0, 0.0, 0.0)), -1);
    }

    #[test]
    fn the_silhouette_of_a_closed_mesh_has_multiplicity_one_and_two_when_cast_two_sided() {
        let g = shapes::uv_sphere(Vec3::ZERO, 1.0, 16, 8);
        let mesh = CasterMesh::new(&g.ws_positions, &g.triangles);
        let light = Vec4::new(3.0, 2.0, 1.0, 1.0);
        let zpass = |two_sided| {
            let flags = CasterFlags { zfail: false, two_sided, casts: true };
            let mut out = VolumeStream::default();
            extract(&mesh, &g.ws_positions, infinite(light), flags, &mut Vec::new(), &mut out);
            out.zpass
        };
        let one_sided = zpass(false);
        let two_sided = zpass(true);
        let caps = 3 * mesh.triangles.len();
        assert!(!one_sided.is_empty() && one_sided.len() % 6 == 0);
        assert_eq!(two_sided.len() - caps, 2 * one_sided.len(), "every silhouette edge twice, plus every face as a cap");
    }

    #[test]
    fn open_and_non_manifold_casters_still_give_closed_volumes() {
        let open_box = {
            let mut g = shapes::cuboid(Vec3::ZERO, Vec3::splat(0.5), Quat::IDENTITY);
            g.triangles.truncate(10);
            g
        };
        let two_boxes = {
            let a = shapes::cuboid(Vec3::ZERO, Vec3::splat(0.5), Quat::IDENTITY);
            let b = shapes::cuboid(Vec3::X, Vec3::splat(0.5), Quat::IDENTITY);
            let base = a.ws_positions.len() as u32;
            let positions = [a.ws_positions, b.ws_positions].concat();
            let triangles = a.triangles.iter().copied().chain(b.triangles.iter().map(|t| t.map(|i| i + base))).collect();
            shapes::Geometry { ws_positions: positions, ws_normals: Vec::new(), triangles }
        };
        for (name, g) in [("open box", open_box), ("two boxes", two_boxes)] {
            let mesh = CasterMesh::new(&g.ws_positions, &g.triangles);
            assert!(!mesh.is_closed_manifold(), "{name}");
            for light in [Vec4::new(0.2, 3.0, 0.7, 1.0), Vec4::new(-0.3, 1.0, 0.2, 0.0).normalize()] {
                let flags = CasterFlags { zfail: true, two_sided: true, casts: true };
                let tris = volume(&mesh, &g.ws_positions, infinite(light), flags);
                let (v, closed) = signed_volume_and_closed(&tris, Vec3::ZERO, light);
                assert!(closed && v > 0.0, "{name}, light {light}: closed {closed}, volume {v}");
            }
        }
    }
}
