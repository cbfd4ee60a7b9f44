//! The object-space shadow of one light on every receiving triangle (Atherton, Weiler &
//! Greenberg 78), in f64.
//!
//! For a receiver triangle T, lit from the side of its plane the light is on:
//!
//! 1. Candidates: the triangles whose bounds overlap the bounds of everything between T and
//!    the light (T and the light's position; for a sun, T swept toward it to the scene's
//!    edge), from penumbra-trace's BVH, so the cost follows what lies near the light's paths,
//!    not the scene's size squared.
//! 2. Each candidate is clipped (a convex polygon cut by planes) to the *shadow frustum* of T:
//!    the three planes through the light and T's edges (through T's edges along the light's
//!    direction for a sun), and the slab between ε above T's plane and ε short of the light,
//!    the reference's ray offsets (penumbra_trace::offset): what lies within ε of the plane,
//!    a coplanar or touching triangle, stops no ray, as in the reference. Clipping to the
//!    frustum first keeps every projection inside T, however close to the light a piece is.
//! 3. The clipped piece is projected from the light onto T's plane (along the light's
//!    direction for a sun): the shadow polygon, in T's own 2D frame.
//! 4. T minus the union of the shadow polygons is lit, T intersected with it is shadowed:
//!    i_overlay's boolean operations (non-zero fill, so overlapping shadows union), and
//!    i_triangle triangulates both for rendering.
//! 5. A translucent candidate's shadow polygon is kept apart, with its transmittance: drawn
//!    over T it multiplies S_l, so where several overlap their factors multiply, as the
//!    reference's shadow ray multiplies the surfaces it crosses (a closed translucent mesh is
//!    a candidate with every face, both of which a ray through it crosses).

use glam::{DVec2, DVec3, Vec3};
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::single::SingleFloatOverlay;
use i_triangle::float::triangulatable::Triangulatable;
use penumbra_trace::bvh::Aabb;
use penumbra_trace::offset::RayOffset;
use penumbra_trace::{Bvh, PrimRef};

/// Where the light comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// A point (or spot) light, or an area light's centre standing in for it.
    Point(DVec3),
    /// Light arriving from this unit direction (toward the light: minus the way it travels).
    Directional(DVec3),
}

/// How much of a receiver the light reaches.
#[derive(Clone, Debug, PartialEq)]
pub enum Coverage {
    Lit,
    Shadowed,
    /// Both: the lit and shadowed parts as world-space triangles, and the outlines of the
    /// shadowed part (its contours' edges).
    Split { lit: Vec<[DVec3; 3]>, shadowed: Vec<[DVec3; 3]>, outline: Vec<[DVec3; 2]>, polygons: usize },
}

/// One receiver triangle's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Receiver {
    pub prim: PrimRef,
    pub triangle: [DVec3; 3],
    /// Unit normal of T's plane on the light's side (the side the coverage is for).
    pub ws_normal: DVec3,
    /// What the opaque casters leave lit.
    pub coverage: Coverage,
    /// The translucent casters' shadows on T (empty where T is wholly shadowed): world-space
    /// triangles, each with the fraction of light it lets through.
    pub translucent: Vec<([DVec3; 3], f32)>,
}

/// What one receiver needs to know about the scene and the light.
pub struct Setup<'a> {
    pub bvh: &'a Bvh,
    pub offset: &'a RayOffset,
    pub source: Source,
    /// An area light's own emitter, which casts nothing onto what its light reaches.
    pub skip_mesh: Option<u32>,
    /// Per mesh: +1 for a closed manifold wound outward, −1 wound inward, 0 for any other.
    /// A segment that a closed mesh blocks leaves it through a face turned toward the light,
    /// so of a closed mesh only those faces are candidates: half the polygons to union. (0 for
    /// a translucent mesh, whose every face a ray crosses counts.)
    pub closed: &'a [i8],
    /// Per mesh: 0 for an opaque caster, else the fraction of light its surfaces let through.
    pub transmittance: &'a [f32],
}

fn to_d(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

/// Keeps the part of the convex polygon `poly` where `f(x) ≥ 0` (f affine). An edge's crossing
/// is interpolated from its lexicographically smaller end, so two occluders sharing that edge
/// get the very same point: their projections abut with no sliver of light between them.
fn clip(poly: &[DVec3], f: impl Fn(DVec3) -> f64) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (fa, fb) = (f(a), f(b));
        if fa >= 0.0 {
            out.push(a);
        }
        if (fa >= 0.0) != (fb >= 0.0) {
            let ((p, fp), (q, fq)) = if a.to_array() < b.to_array() { ((a, fa), (b, fb)) } else { ((b, fb), (a, fa)) };
            out.push(p + (q - p) * (fp / (fp - fq)));
        }
    }
    out
}

/// Lit or shadowed parts smaller than this fraction of their triangle are rounding, not light.
const SLIVER: f64 = 1e-9;

/// The area of an i_overlay shape: its outer contour minus its holes (signed sums; i_overlay
/// writes outer contours counter-clockwise and holes clockwise).
fn shape_area(shape: &[Vec<[f64; 2]>]) -> f64 {
    shape.iter().map(|c| signed_area(&c.iter().map(|p| DVec2::from_array(*p)).collect::<Vec<_>>())).sum::<f64>().abs()
}

fn signed_area(poly: &[DVec2]) -> f64 {
    (0..poly.len()).map(|i| poly[i].perp_dot(poly[(i + 1) % poly.len()])).sum::<f64>() * 0.5
}

/// The shadow of `setup`'s light on receiver `prim` (vertices `tri`).
pub fn subdivide(setup: &Setup<'_>, prim: PrimRef, tri: [Vec3; 3]) -> Receiver {
    let t = tri.map(to_d);
    let [a, b, c] = t;
    let cross = (b - a).cross(c - a);
    let mut n = cross.normalize_or_zero();
    let receiver = |coverage, n| Receiver { prim, triangle: t, ws_normal: n, coverage, translucent: Vec::new() };
    if n == DVec3::ZERO {
        return receiver(Coverage::Lit, n);
    }
    // The light's height over the plane, on its own side.
    let height = |n: DVec3| match setup.source {
        Source::Point(l) => n.dot(l - a),
        Source::Directional(w) => n.dot(w),
    };
    if height(n) < 0.0 {
        n = -n;
    }
    let h_light = height(n);
    if !(h_light > 0.0) {
        // The light in the receiver's plane: nothing can stand between them, and whether the
        // light reaches the surface is the frame's facing term (N·L, as the reference's first
        // test), decided per pixel at rounding's mercy either way.
        return receiver(Coverage::Lit, n);
    }
    let centroid = (a + b + c) / 3.0;
    let eps_plane = setup.offset.epsilon(centroid.as_vec3()) as f64;
    let h = |x: DVec3| n.dot(x - a);

    // The shadow frustum's side planes, each as (point on it, inward normal).
    let mut sides = Vec::with_capacity(3);
    for (p, q, r) in [(a, b, c), (b, c, a), (c, a, b)] {
        let m = match setup.source {
            Source::Point(l) => (p - l).cross(q - l),
            Source::Directional(w) => (q - p).cross(w),
        };
        let origin = match setup.source {
            Source::Point(l) => l,
            Source::Directional(_) => p,
        };
        let m = if m.dot(r - origin) < 0.0 { -m } else { m };
        sides.push((origin, m));
    }
    let eps_light = match setup.source {
        Source::Point(l) => setup.offset.epsilon(l.as_vec3()) as f64,
        Source::Directional(_) => 0.0,
    };

    // Candidates: what can lie between T and the light, the shadow frustum's planes and the
    // bounds of T and the light tested against each BVH box (a box wholly outside one plane
    // holds nothing that can shadow T), so a small receiver opens only the nodes along its
    // frustum.
    let mut query = Aabb::EMPTY;
    tri.iter().for_each(|&p| query.grow(p));
    match setup.source {
        Source::Point(l) => query.grow(l.as_vec3()),
        Source::Directional(w) => {
            let bounds = setup.bvh.ws_bounds();
            let reach = (bounds.max - bounds.min).length() as f64;
            tri.iter().for_each(|&p| query.grow((to_d(p) + w * reach).as_vec3()));
        }
    }
    let mut planes: Vec<(DVec3, DVec3)> = sides.clone();
    planes.push((a, n));
    let outside = |min: Vec3, max: Vec3| {
        let (min, max) = (to_d(min), to_d(max));
        planes.iter().any(|&(origin, m)| {
            // The box corner farthest along m, and a margin for the rounding of both sides.
            let corner = DVec3::select(m.cmpge(DVec3::ZERO), max, min);
            let margin = 1e-9 * (corner.abs().max_element() + origin.abs().max_element()) * m.length();
            m.dot(corner - origin) < -margin
        })
    };
    let keep = |min: Vec3, max: Vec3| min.cmple(query.max).all() && max.cmpge(query.min).all() && !outside(min, max);
    // The 2D frame of T's plane.
    let e1 = (b - a).normalize();
    let e2 = n.cross(e1);
    let to_2d = |p: DVec3| DVec2::new((p - a).dot(e1), (p - a).dot(e2));
    let from_2d = |q: [f64; 2]| a + e1 * q[0] + e2 * q[1];
    let area_t = 0.5 * cross.length();

    // One shadow (convex: a clipped triangle's projection) covering T decides it without
    // booleans, and ends the search: the inside of a closed mesh, most of the bunny's far side.
    let corners = [a, b, c].map(to_2d);
    let covers = |poly: &[[f64; 2]]| {
        (0..poly.len()).all(|i| {
            let (p, q) = (DVec2::from_array(poly[i]), DVec2::from_array(poly[(i + 1) % poly.len()]));
            corners.iter().all(|&x| (q - p).perp_dot(x - p) >= 0.0)
        })
    };
    let mut covered = false;
    let mut shadows: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut translucent: Vec<([DVec3; 3], f32)> = Vec::new();
    setup.bvh.for_each_where(keep, |other, verts| {
        use std::ops::ControlFlow::{Break, Continue};
        if other == prim || Some(other.mesh) == setup.skip_mesh {
            return Continue(());
        }
        let winding = setup.closed.get(other.mesh as usize).copied().unwrap_or(0);
        if winding != 0 {
            let [v0, v1, v2] = verts.map(to_d);
            let toward = match setup.source {
                Source::Point(l) => l - (v0 + v1 + v2) / 3.0,
                Source::Directional(w) => w,
            };
            if winding as f64 * (v1 - v0).cross(v2 - v0).dot(toward) <= 0.0 {
                return Continue(());
            }
        }
        let mut poly: Vec<DVec3> = verts.iter().map(|&v| to_d(v)).collect();
        for &(origin, m) in &sides {
            poly = clip(&poly, |x| m.dot(x - origin));
            if poly.len() < 3 {
                return Continue(());
            }
        }
        poly = clip(&poly, |x| h(x) - eps_plane);
        if let Source::Point(_) = setup.source {
            poly = clip(&poly, |x| h_light - eps_light - h(x));
        }
        if poly.len() < 3 {
            return Continue(());
        }
        let projected: Vec<DVec2> = poly
            .iter()
            .map(|&x| match setup.source {
                Source::Point(l) => to_2d(l + (x - l) * (h_light / (h_light - h(x)))),
                Source::Directional(w) => to_2d(x - w * (h(x) / h_light)),
            })
            .collect();
        let area = signed_area(&projected);
        if !(area.abs() > 1e-12 * area_t) {
            return Continue(());
        }
        let ordered: Vec<[f64; 2]> = if area > 0.0 { projected.iter().map(|p| p.to_array()).collect() } else { projected.iter().rev().map(|p| p.to_array()).collect() };
        let transmittance = setup.transmittance.get(other.mesh as usize).copied().unwrap_or(0.0);
        if transmittance > 0.0 {
            // Convex (a clipped triangle's projection): a fan.
            translucent.extend((1..ordered.len() - 1).map(|k| ([ordered[0], ordered[k], ordered[k + 1]].map(from_2d), transmittance)));
            return Continue(());
        }
        if covers(&ordered) {
            covered = true;
            return Break(());
        }
        shadows.push(ordered);
        Continue(())
    });
    if covered {
        return receiver(Coverage::Shadowed, n);
    }
    let with_translucent = |r: Receiver| Receiver { translucent, ..r };
    if shadows.is_empty() {
        return with_translucent(receiver(Coverage::Lit, n));
    }
    let mut subject: Vec<[f64; 2]> = [a, b, c].iter().map(|&p| to_2d(p).to_array()).collect();
    if signed_area(&subject.iter().map(|p| DVec2::from_array(*p)).collect::<Vec<_>>()) < 0.0 {
        subject.reverse();
    }
    // T minus the shadows, without the slivers rounding leaves where a shadow reaches T's edge
    // or two shadows abut (areas around 1e-14 of T, by the thousand on the bunny): a lit part
    // smaller than SLIVER of T is no lit part. The shadowed part is then T minus what is lit,
    // so the two tile T exactly.
    let mut lit = subject.overlay(&shadows, OverlayRule::Difference, FillRule::NonZero);
    lit.retain(|shape| shape_area(shape) > SLIVER * area_t);
    if lit.is_empty() {
        return receiver(Coverage::Shadowed, n);
    }
    let shadowed = subject.overlay(&lit, OverlayRule::Difference, FillRule::NonZero);
    let shadowed: Vec<_> = shadowed.into_iter().filter(|shape| shape_area(shape) > SLIVER * area_t).collect();
    if shadowed.is_empty() {
        return with_translucent(receiver(Coverage::Lit, n));
    }
    let triangles = |shapes: &Vec<Vec<Vec<[f64; 2]>>>| -> Vec<[DVec3; 3]> {
        let mut out = Vec::new();
        for shape in shapes {
            let mesh = shape.triangulate().to_triangulation::<u32>();
            for tri in mesh.indices.chunks_exact(3) {
                out.push([0, 1, 2].map(|k| from_2d(mesh.points[tri[k] as usize])));
            }
        }
        out
    };
    let outline = shadowed
        .iter()
        .flatten()
        .flat_map(|contour| (0..contour.len()).map(move |i| [from_2d(contour[i]), from_2d(contour[(i + 1) % contour.len()])]))
        .collect();
    let polygons = lit.len() + shadowed.len();
    with_translucent(receiver(Coverage::Split { lit: triangles(&lit), shadowed: triangles(&shadowed), outline, polygons }, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bvh(triangles: Vec<[Vec3; 3]>) -> Bvh {
        let refs = (0..triangles.len() as u32).map(|t| PrimRef { mesh: t, triangle: 0 }).collect();
        Bvh::from_triangles(triangles, refs).unwrap()
    }

    fn area(tris: &[[DVec3; 3]]) -> f64 {
        tris.iter().map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length()).sum()
    }

    /// A unit square receiver (two triangles at z = 0) and a square occluder half over it.
    fn square(z: f32, x0: f32) -> [[Vec3; 3]; 2] {
        let p = |x: f32, y: f32| Vec3::new(x, y, z);
        [[p(x0, 0.0), p(x0 + 1.0, 0.0), p(x0 + 1.0, 1.0)], [p(x0, 0.0), p(x0 + 1.0, 1.0), p(x0, 1.0)]]
    }

    #[test]
    fn a_sun_overhead_shadows_exactly_the_occluders_footprint() {
        let [r0, r1] = square(0.0, 0.0);
        let [o0, o1] = square(1.0, 0.5);
        let scene = bvh(vec![r0, r1, o0, o1]);
        let offset = RayOffset::new(2.0);
        let setup = Setup { bvh: &scene, offset: &offset, source: Source::Directional(DVec3::Z), skip_mesh: None, closed: &[], transmittance: &[] };
        let mut shadowed = 0.0;
        let mut lit = 0.0;
        for (i, tri) in [r0, r1].into_iter().enumerate() {
            match subdivide(&setup, PrimRef { mesh: i as u32, triangle: 0 }, tri).coverage {
                Coverage::Split { lit: l, shadowed: s, .. } => {
                    shadowed += area(&s);
                    lit += area(&l);
                }
                other => panic!("receiver {i}: {other:?}"),
            }
        }
        assert!((shadowed - 0.5).abs() < 1e-6 && (lit - 0.5).abs() < 1e-6, "shadowed {shadowed}, lit {lit}");
    }

    #[test]
    fn a_translucent_occluder_leaves_its_polygons_with_its_transmittance_and_the_receiver_lit() {
        let [r0, r1] = square(0.0, 0.0);
        let [o0, o1] = square(1.0, 0.5);
        let [p0, p1] = square(2.0, 0.25);
        let scene = bvh(vec![r0, r1, o0, o1, p0, p1]);
        let offset = RayOffset::new(3.0);
        // Meshes 2, 3 let 0.5 through, meshes 4, 5 0.25.
        let transmittance = [0.0, 0.0, 0.5, 0.5, 0.25, 0.25];
        let setup = Setup { bvh: &scene, offset: &offset, source: Source::Directional(DVec3::Z), skip_mesh: None, closed: &[], transmittance: &transmittance };
        let mut by_factor = std::collections::BTreeMap::new();
        for (i, tri) in [r0, r1].into_iter().enumerate() {
            let r = subdivide(&setup, PrimRef { mesh: i as u32, triangle: 0 }, tri);
            assert_eq!(r.coverage, Coverage::Lit, "receiver {i}: no opaque shadow");
            for (t, factor) in &r.translucent {
                *by_factor.entry((factor * 100.0) as u32).or_insert(0.0) += area(std::slice::from_ref(t));
            }
        }
        // Each sheet's footprint on the unit square: 0.5 and 0.75 of it.
        assert!((by_factor[&50] - 0.5).abs() < 1e-6 && (by_factor[&25] - 0.75).abs() < 1e-6, "{by_factor:?}");
    }

    #[test]
    fn a_point_light_magnifies_the_shadow_by_similar_triangles() {
        // Occluder square of side 0.2 at height 1 under a light at height 2: shadow side 0.4.
        let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let receiver = [p(-5.0, -5.0, 0.0), p(5.0, -5.0, 0.0), p(0.0, 5.0, 0.0)];
        let occluder = [[p(-0.1, -0.1, 1.0), p(0.1, -0.1, 1.0), p(0.1, 0.1, 1.0)], [p(-0.1, -0.1, 1.0), p(0.1, 0.1, 1.0), p(-0.1, 0.1, 1.0)]];
        let scene = bvh(vec![receiver, occluder[0], occluder[1]]);
        let offset = RayOffset::new(5.0);
        let setup = Setup { bvh: &scene, offset: &offset, source: Source::Point(DVec3::new(0.0, 0.0, 2.0)), skip_mesh: None, closed: &[], transmittance: &[] };
        let Coverage::Split { shadowed, .. } = subdivide(&setup, PrimRef { mesh: 0, triangle: 0 }, receiver).coverage else { panic!() };
        assert!((area(&shadowed) - 0.16).abs() < 1e-6, "{}", area(&shadowed));
        // Skipping the occluder's meshes (an emitter's own) lights everything.
        let skip = Setup { skip_mesh: Some(1), ..setup };
        let Coverage::Split { shadowed, .. } = subdivide(&skip, PrimRef { mesh: 0, triangle: 0 }, receiver).coverage else { panic!() };
        assert!((area(&shadowed) - 0.08).abs() < 1e-6, "one of two triangles skipped: {}", area(&shadowed));
    }

    #[test]
    fn coplanar_touching_and_crossing_triangles() {
        let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let receiver = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)];
        // Coplanar and overlapping, and touching along the receiver's edge: no shadow.
        let coplanar = [p(0.1, 0.1, 0.0), p(0.9, 0.0, 0.0), p(0.0, 0.9, 0.0)];
        let touching = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.5, -0.5, 0.0)];
        // A wall standing on the receiver at x = 0.5, crossing its plane: only its upper part casts.
        let wall = [p(0.5, -1.0, -1.0), p(0.5, 2.0, -1.0), p(0.5, 0.5, 1.0)];
        let light = Source::Point(DVec3::new(2.0, 0.25, 1.0));
        let offset = RayOffset::new(2.0);
        let quiet = bvh(vec![receiver, coplanar, touching]);
        let setup = Setup { bvh: &quiet, offset: &offset, source: light, skip_mesh: None, closed: &[], transmittance: &[] };
        assert_eq!(subdivide(&setup, PrimRef { mesh: 0, triangle: 0 }, receiver).coverage, Coverage::Lit);
        let walled = bvh(vec![receiver, wall]);
        let setup = Setup { bvh: &walled, offset: &offset, source: light, skip_mesh: None, closed: &[], transmittance: &[] };
        let Coverage::Split { shadowed, lit, .. } = subdivide(&setup, PrimRef { mesh: 0, triangle: 0 }, receiver).coverage else { panic!() };
        // Everything beyond the wall (x < 0.5) from the light at x = 2 is in its shadow where the
        // wall is tall enough; the part x > 0.5, between the wall and the light, is lit.
        let lit_area = area(&lit);
        assert!(lit_area >= 0.125 - 1e-9, "the near side of the wall is lit: {lit_area}");
        assert!(area(&shadowed) > 0.1, "the wall casts: {}", area(&shadowed));
        for t in &shadowed {
            assert!(t.iter().all(|v| v.x <= 0.5 + 1e-9), "shadow on the light's side of the wall: {t:?}");
        }
    }

    #[test]
    fn a_light_in_the_receivers_plane_is_left_to_the_facing_term() {
        let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let receiver = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)];
        let scene = bvh(vec![receiver]);
        let offset = RayOffset::new(2.0);
        let setup = Setup { bvh: &scene, offset: &offset, source: Source::Point(DVec3::new(3.0, 3.0, 0.0)), skip_mesh: None, closed: &[], transmittance: &[] };
        assert_eq!(subdivide(&setup, PrimRef { mesh: 0, triangle: 0 }, receiver).coverage, Coverage::Lit);
    }
}
