//! The planar shadow matrix (Blinn 88, "Me and my (fake) shadow"): the projection from a
//! homogeneous light through every point onto a plane.

use glam::{Mat4, Vec3, Vec4};

/// A light as a homogeneous point: `(position, 1)` for point and spot lights, `(toward the
/// light, 0)` for a directional light (the point at infinity it shines from).
pub fn homogeneous_light_directional(ws_direction: Vec3) -> Vec4 {
    (-ws_direction).extend(0.0)
}

pub fn homogeneous_light_point(ws_position: Vec3) -> Vec4 {
    ws_position.extend(1.0)
}

/// The plane `ws_plane` (n, d with n·x + d = 0) oriented so that the light lies on its positive
/// side, P·L > 0; `None` when the light lies in the plane (no projection exists).
pub fn plane_facing_light(ws_plane: Vec4, light: Vec4) -> Option<Vec4> {
    let side = ws_plane.dot(light);
    if side.abs() <= f32::EPSILON * ws_plane.truncate().length() * light.length() {
        return None;
    }
    Some(if side > 0.0 { ws_plane } else { -ws_plane })
}

/// S = (P·L) I − L Pᵀ: `S · X` is where the line from the light L through X meets the plane P.
///
/// The plane is first oriented toward the light ([`plane_facing_light`]), which fixes the sign
/// of S so that the projected w = P·L − (P·X) L_w is positive for every point between the
/// plane and the light (for a directional light, w = P·L everywhere). With the opposite sign
/// every w would be negative and the clipper would discard the whole shadow. Points beyond
/// the light (farther from the plane than it) get w < 0: they are the anti-shadow casters
/// the shaders reject. `None` when the light lies in the plane.
pub fn shadow_matrix(ws_plane: Vec4, light: Vec4) -> Option<Mat4> {
    let plane = plane_facing_light(ws_plane, light)?;
    // Column j of L Pᵀ is L · P_j.
    let outer = Mat4::from_cols(light * plane.x, light * plane.y, light * plane.z, light * plane.w);
    Some(Mat4::from_diagonal(Vec4::splat(plane.dot(light))) - outer)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(normal: Vec3, point: Vec3) -> Vec4 {
        let n = normal.normalize();
        n.extend(-n.dot(point))
    }

    /// A tilted plane and occluder points between it and the light.
    fn cases() -> (Vec4, Vec<Vec3>) {
        let p = plane(Vec3::new(0.2, 1.0, -0.3), Vec3::new(0.5, -1.0, 0.25));
        let points = vec![Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.5, 0.2, -2.0), Vec3::new(-3.0, 2.5, 1.0), Vec3::new(0.3, 0.0, 0.7)];
        (p, points)
    }

    #[test]
    fn point_light_projection_lies_on_the_plane_and_on_the_light_ray() {
        let (p, points) = cases();
        let ws_light = Vec3::new(1.0, 6.0, 2.0);
        let s = shadow_matrix(p, homogeneous_light_point(ws_light)).unwrap();
        for x in points {
            let y = s * x.extend(1.0);
            assert!(y.w > 0.0, "w must be positive between the light and the plane: {y}");
            let q = y.truncate() / y.w;
            assert!(p.dot(q.extend(1.0)).abs() < 1e-5, "{q} is not on the plane");
            let (to_x, to_q) = ((x - ws_light).normalize(), (q - ws_light).normalize());
            assert!(to_x.cross(to_q).length() < 1e-5 && to_x.dot(to_q) > 0.0, "{q} is not on the ray from the light through {x}");
            assert!((q - ws_light).length() >= (x - ws_light).length(), "the shadow lies beyond the occluder");
        }
    }

    #[test]
    fn directional_light_projects_along_its_direction_with_constant_w() {
        let (p, points) = cases();
        let ws_direction = Vec3::new(0.3, -1.0, 0.2).normalize();
        let light = homogeneous_light_directional(ws_direction);
        let s = shadow_matrix(p, light).unwrap();
        for x in points {
            let y = s * x.extend(1.0);
            assert!((y.w - plane_facing_light(p, light).unwrap().dot(light)).abs() < 1e-6, "w is P·L for a directional light");
            let q = y.truncate() / y.w;
            assert!(p.dot(q.extend(1.0)).abs() < 1e-5);
            assert!((q - x).normalize().cross(ws_direction).length() < 1e-5, "{x} → {q} is not along the light");
        }
    }

    #[test]
    fn sign_is_fixed_whichever_way_the_plane_normal_points() {
        let (p, points) = cases();
        let light = homogeneous_light_point(Vec3::new(-1.0, 4.0, 0.5));
        let (a, b) = (shadow_matrix(p, light).unwrap(), shadow_matrix(-p, light).unwrap());
        assert!(a.abs_diff_eq(b, 1e-6));
        for x in points {
            assert!((a * x.extend(1.0)).w > 0.0);
        }
    }

    #[test]
    fn points_beyond_the_light_get_negative_w() {
        let ground = plane(Vec3::Y, Vec3::ZERO);
        let s = shadow_matrix(ground, homogeneous_light_point(Vec3::new(0.0, 2.0, 0.0))).unwrap();
        assert!((s * Vec4::new(1.0, 3.0, 0.0, 1.0)).w < 0.0, "a point above the light casts an anti-shadow");
        assert!((s * Vec4::new(1.0, 1.0, 0.0, 1.0)).w > 0.0);
        // Below the plane: w stays positive, so the shaders reject it by its plane distance.
        assert!(ground.dot(Vec4::new(0.0, -1.0, 0.0, 1.0)) < 0.0);
    }

    #[test]
    fn light_in_the_plane_has_no_projection() {
        let ground = plane(Vec3::Y, Vec3::ZERO);
        assert!(shadow_matrix(ground, homogeneous_light_point(Vec3::new(3.0, 0.0, 1.0))).is_none());
        assert!(shadow_matrix(ground, homogeneous_light_directional(Vec3::X)).is_none());
    }
}
