//! Form factors by point-to-element sampling (Wallace, Elmquist & Haines 89, "A Ray Tracing
//! Algorithm for Progressive Radiosity"), the ray-cast half of issue 16's radiosity: the
//! fraction of the energy leaving one surface that arrives at another.
//!
//! From a differential area at x (unit normal n) to a source element j of area A_j (centre c_j,
//! unit normal n_j), the disk approximation
//!
//! ```text
//! F(dA_x → A_j) ≈ A_j cos θ cos θ_j / (π r² + A_j),   r = |c_j − x|,
//! ```
//!
//! is exact for a disk facing x head-on and stays finite where r → 0 (unlike A cos cos / π r²).
//! A surface-to-surface form factor F_ij is the area-weighted mean over the receiving surface's
//! points of the sum over the source's elements, each term multiplied by its visibility factor
//! in [0, 1]: the transmittance of a shadow ray through penumbra-trace's BVH
//! ([`crate::Occluders::transmittance`]: 0 or 1 through opaque surfaces, the product of the
//! transmittances of translucent and cut-out ones it crosses), or 1 in the closed-form tests.

use glam::DVec3;

/// A small planar piece of a surface: its centre, unit normal (the side it emits from and
/// receives on) and area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element {
    pub ws_center: DVec3,
    pub ws_normal: DVec3,
    pub area: f64,
}

/// F(dA_x → A_j) by the disk approximation; 0 where either faces away.
pub fn point_to_element(x: DVec3, n: DVec3, source: &Element) -> f64 {
    let d = source.ws_center - x;
    let r2 = d.length_squared();
    if r2 == 0.0 {
        return 0.0;
    }
    let r = r2.sqrt();
    let (cos_x, cos_j) = (n.dot(d) / r, -source.ws_normal.dot(d) / r);
    if cos_x <= 0.0 || cos_j <= 0.0 {
        return 0.0;
    }
    source.area * cos_x * cos_j / (std::f64::consts::PI * r2 + source.area)
}

/// The most corners [`point_to_polygon`] takes.
pub const MAX_POLYGON_CORNERS: usize = 8;

/// F(dA_x → polygon) exactly, unoccluded, by Lambert's contour integral (as in Baum, Rushmeier
/// & Winget 89): (1 / 2π) Σ_edges γ_k n · (R_k × R_k+1) / |R_k × R_k+1|, R the unit directions
/// from x to the polygon's corners and γ_k the angle between two of them, after clipping the
/// polygon to the half-space above x's tangent plane. Unlike the disk approximation it is exact
/// at any distance, where a receiver touches its source's edge included. 0 where the polygon
/// (planar, wound about `source_normal`, the side it emits from) faces away from x. Polygons
/// of up to [`MAX_POLYGON_CORNERS`] corners (clipping adds at most one).
pub fn point_to_polygon(x: DVec3, n: DVec3, polygon: &[DVec3], source_normal: DVec3) -> f64 {
    assert!(polygon.len() <= MAX_POLYGON_CORNERS, "point_to_polygon takes polygons of up to {MAX_POLYGON_CORNERS} corners");
    if polygon.len() < 3 || source_normal.dot(x - polygon[0]) <= 0.0 {
        return 0.0;
    }
    // Sutherland–Hodgman against the one plane n · (p − x) ≥ 0, on the stack: this runs once
    // per receiver and source, in the solver's inner loop.
    let mut clipped = [DVec3::ZERO; MAX_POLYGON_CORNERS + 1];
    let mut count = 0;
    for (k, &p) in polygon.iter().enumerate() {
        let q = polygon[(k + 1) % polygon.len()];
        let (dp, dq) = (n.dot(p - x), n.dot(q - x));
        if dp >= 0.0 {
            clipped[count] = p;
            count += 1;
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            clipped[count] = p + (q - p) * (dp / (dp - dq));
            count += 1;
        }
    }
    if count < 3 {
        return 0.0;
    }
    let clipped = &clipped[..count];
    let mut sum = 0.0;
    for (k, &p) in clipped.iter().enumerate() {
        let (a, b) = ((p - x).normalize_or_zero(), (clipped[(k + 1) % clipped.len()] - x).normalize_or_zero());
        let c = a.cross(b);
        let length = c.length();
        if length > 0.0 {
            sum += length.atan2(a.dot(b)) * n.dot(c) / length;
        }
    }
    (sum / (2.0 * std::f64::consts::PI)).abs()
}

/// F from the surface `receiver` (its elements, used as area-weighted points) to the surface
/// `source`, each pair weighted by `visible(receiver point, source centre)` ∈ [0, 1] (a shadow
/// ray's transmittance).
pub fn surface_to_surface(receiver: &[Element], source: &[Element], visible: impl Fn(DVec3, DVec3) -> f64) -> f64 {
    let area: f64 = receiver.iter().map(|e| e.area).sum();
    if area <= 0.0 {
        return 0.0;
    }
    let sum: f64 = receiver
        .iter()
        .map(|p| {
            p.area
                * source
                    .iter()
                    .map(|s| {
                        let f = point_to_element(p.ws_center, p.ws_normal, s);
                        if f > 0.0 { f * visible(p.ws_center, s.ws_center) } else { 0.0 }
                    })
                    .sum::<f64>()
        })
        .sum();
    sum / area
}

/// A rectangle `corner + [0, 1]² spanned by u and v`, split into `n` × `n` elements facing
/// `u × v` (or the other way with `flip`).
pub fn rectangle(corner: DVec3, u: DVec3, v: DVec3, n: u32, flip: bool) -> Vec<Element> {
    let normal = u.cross(v).normalize() * if flip { -1.0 } else { 1.0 };
    let area = u.cross(v).length() / (n * n) as f64;
    let mut out = Vec::with_capacity((n * n) as usize);
    for i in 0..n {
        for j in 0..n {
            let c = corner + u * ((i as f64 + 0.5) / n as f64) + v * ((j as f64 + 0.5) / n as f64);
            out.push(Element { ws_center: c, ws_normal: normal, area });
        }
    }
    out
}

/// Parallel, coaxial, directly opposed a × b rectangles at distance c (the standard closed
/// form, e.g. Howell's catalogue, C-11).
pub fn parallel_rectangles(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (x2, y2) = (x * x, y * y);
    let term = (((1.0 + x2) * (1.0 + y2)) / (1.0 + x2 + y2)).sqrt().ln()
        + x * (1.0 + y2).sqrt() * (x / (1.0 + y2).sqrt()).atan()
        + y * (1.0 + x2).sqrt() * (y / (1.0 + x2).sqrt()).atan()
        - x * x.atan()
        - y * y.atan();
    2.0 / (std::f64::consts::PI * x * y) * term
}

/// From a w × l rectangle to an h × l rectangle perpendicular to it along their common edge
/// of length l (Howell C-14), W = w / l, H = h / l.
pub fn perpendicular_rectangles(w: f64, h: f64, l: f64) -> f64 {
    let (w, h) = (w / l, h / l);
    let (w2, h2) = (w * w, h * h);
    let s = (w2 + h2).sqrt();
    let log = ((1.0 + w2) * (1.0 + h2) / (1.0 + w2 + h2)).ln()
        + w2 * (w2 * (1.0 + w2 + h2) / ((1.0 + w2) * (w2 + h2))).ln()
        + h2 * (h2 * (1.0 + w2 + h2) / ((1.0 + h2) * (w2 + h2))).ln();
    (w * (1.0 / w).atan() + h * (1.0 / h).atan() - s * (1.0 / s).atan() + 0.25 * log) / (std::f64::consts::PI * w)
}

#[cfg(test)]
mod tests {
    use super::*;

    const X: DVec3 = DVec3::X;
    const Y: DVec3 = DVec3::Y;
    const Z: DVec3 = DVec3::Z;

    #[test]
    fn the_closed_forms_are_the_textbook_values() {
        // Unit squares one apart: 0.19982; sharing an edge at right angles: 0.20004.
        assert!((parallel_rectangles(1.0, 1.0, 1.0) - 0.19982).abs() < 1e-4, "{}", parallel_rectangles(1.0, 1.0, 1.0));
        assert!((perpendicular_rectangles(1.0, 1.0, 1.0) - 0.20004).abs() < 1e-4, "{}", perpendicular_rectangles(1.0, 1.0, 1.0));
    }

    /// |sampled / closed form − 1| at n × n elements per surface, for both configurations.
    fn errors(n: u32) -> (f64, f64) {
        // Facing squares: the lower at z = 0 facing +z, the upper at z = 1 facing −z.
        let lower = rectangle(DVec3::ZERO, X, Y, n, false);
        let upper = rectangle(Z, X, Y, n, true);
        let parallel = surface_to_surface(&lower, &upper, |_, _| 1.0) / parallel_rectangles(1.0, 1.0, 1.0) - 1.0;
        // A floor (facing +z) and a wall (the x = 0 plane, facing +x) sharing the y axis edge.
        let floor = rectangle(DVec3::ZERO, X, Y, n, false);
        let wall = rectangle(DVec3::ZERO, Y, Z, n, false);
        let perpendicular = surface_to_surface(&floor, &wall, |_, _| 1.0) / perpendicular_rectangles(1.0, 1.0, 1.0) - 1.0;
        (parallel.abs(), perpendicular.abs())
    }

    #[test]
    fn sampled_form_factors_converge_to_the_closed_forms() {
        let coarse = errors(4);
        let fine = errors(24);
        eprintln!("relative error at 4² elements: {coarse:?}; at 24²: {fine:?}");
        // Measured: 0.27 % and 3.6 % at 4², 0.0066 % and 0.91 % at 24² (bounds about 1.5 ×;
        // the shared edge, where r → 0, converges slowest).
        assert!(coarse.0 < 0.004 && coarse.1 < 0.055, "{coarse:?}");
        assert!(fine.0 < 0.0001 && fine.1 < 0.014, "{fine:?}");
        assert!(fine.0 < coarse.0 && fine.1 < coarse.1, "no convergence: {coarse:?} → {fine:?}");
    }

    /// The exact point-to-polygon form factor against the differential-area-to-rectangle closed
    /// form (Howell B-3: a point on the normal through one corner of an a × b rectangle at
    /// distance c), and over a closed cube (Σ F = 1 from any inside point, the faces beside the
    /// point's own face included, where the disk approximation is at its worst).
    #[test]
    fn the_polygon_form_factor_is_exact() {
        let corner = |a: f64, b: f64, c: f64| {
            let (x, y) = (a / c, b / c);
            (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan() + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan()) / (2.0 * std::f64::consts::PI)
        };
        for (a, b, c) in [(1.0, 1.0, 1.0), (0.3, 2.0, 0.5), (5.0, 0.1, 0.01)] {
            let rect = [DVec3::new(0.0, 0.0, c), DVec3::new(0.0, b, c), DVec3::new(a, b, c), DVec3::new(a, 0.0, c)];
            let f = point_to_polygon(DVec3::ZERO, Z, &rect, -Z);
            assert!((f - corner(a, b, c)).abs() < 1e-12, "{a} × {b} at {c}: {f} against {}", corner(a, b, c));
            assert_eq!(point_to_polygon(DVec3::ZERO, Z, &rect, Z), 0.0, "seen from behind");
        }
        // The unit cube's six inward faces from a point on its floor (the floor itself gives 0).
        let faces: [[DVec3; 4]; 6] = [
            [DVec3::ZERO, Y, X + Y, X],
            [Z, Z + X, Z + X + Y, Z + Y],
            [DVec3::ZERO, Z, Y + Z, Y],
            [X, X + Y, X + Y + Z, X + Z],
            [DVec3::ZERO, X, X + Z, Z],
            [Y, Y + Z, X + Y + Z, X + Y],
        ];
        let normals = [Z, -Z, X, -X, Y, -Y];
        for x in [DVec3::new(0.5, 0.5, 0.0), DVec3::new(0.01, 0.3, 0.0), DVec3::new(1e-9, 1e-9, 0.0)] {
            let total: f64 = faces.iter().zip(normals).map(|(f, normal)| point_to_polygon(x, Z, f, normal)).sum();
            assert!((total - 1.0).abs() < 1e-9, "Σ F from {x} = {total}");
        }
        // A wall that straddles the receiver's horizon is clipped there: a vertical square
        // centred on the horizon gives exactly what its upper half gives.
        let straddling = [DVec3::new(1.0, -0.5, -0.5), DVec3::new(1.0, 0.5, -0.5), DVec3::new(1.0, 0.5, 0.5), DVec3::new(1.0, -0.5, 0.5)];
        let upper = [DVec3::new(1.0, -0.5, 0.0), DVec3::new(1.0, 0.5, 0.0), DVec3::new(1.0, 0.5, 0.5), DVec3::new(1.0, -0.5, 0.5)];
        let (f, g) = (point_to_polygon(DVec3::ZERO, Z, &straddling, -X), point_to_polygon(DVec3::ZERO, Z, &upper, -X));
        assert!(f > 0.0 && (f - g).abs() < 1e-12, "{f} against {g}");
    }

    #[test]
    fn reciprocity_and_a_closed_box_sums_to_one() {
        // A 1 × 2 floor and a 1 × 1 wall: A_floor F_fw = A_wall F_wf.
        let floor = rectangle(DVec3::ZERO, X * 2.0, Y, 24, false);
        let wall = rectangle(DVec3::ZERO, Y, Z, 24, false);
        let (fw, wf) = (surface_to_surface(&floor, &wall, |_, _| 1.0), surface_to_surface(&wall, &floor, |_, _| 1.0));
        assert!((2.0 * fw / wf - 1.0).abs() < 0.02, "A_f F_fw = {} against A_w F_wf = {wf}", 2.0 * fw);
        // The unit cube's floor sees the five other faces (all facing inward): Σ F = 1.
        let n = 16;
        let faces = [
            rectangle(Z, X, Y, n, true),
            rectangle(DVec3::ZERO, Y, Z, n, false),
            rectangle(X, Y, Z, n, true),
            rectangle(DVec3::ZERO, X, Z, n, true),
            rectangle(Y, X, Z, n, false),
        ];
        let bottom = rectangle(DVec3::ZERO, X, Y, n, false);
        let total: f64 = faces.iter().map(|f| surface_to_surface(&bottom, f, |_, _| 1.0)).sum();
        eprintln!("Σ F from the floor of a cube: {total:.4}");
        // Measured 0.9896 at 16² (the four faces sharing an edge with the floor converge slowest).
        assert!((total - 1.0).abs() < 0.015, "Σ F = {total}");
    }
}
