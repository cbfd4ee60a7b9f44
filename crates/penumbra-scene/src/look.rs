//! A camera moved to look from one world-space point at another: what `--look-from`,
//! `--look-at` and `--fov` do to `render`, `compare` and `bench`, and what the viewer's orbit
//! camera is, so that the viewer's screenshot command reproduces its view exactly.

use crate::{Bounds, Camera, Projection};
use glam::Vec3;

/// Where a camera looks from and at (world space, metres) and, when given, its full vertical
/// field of view in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Look {
    pub ws_eye: Vec3,
    pub ws_target: Vec3,
    pub fov_degrees: Option<f32>,
}

/// Why a look cannot be taken.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LookError {
    #[error("the eye and the target are the same point {0}")]
    SamePoint(Vec3),
    #[error("the field of view must be a number of degrees in (0, 180), got {0}")]
    Fov(f32),
    #[error("a field of view needs a perspective camera; camera '{0}' is orthographic")]
    Orthographic(String),
    #[error("{0} is not finite")]
    NotFinite(Vec3),
    #[error("looking from {0} at {1} is beyond 32-bit floating point: the camera's matrices overflow; move the points nearer the scene")]
    OutOfRange(Vec3, Vec3),
}

impl Look {
    /// `camera` moved to this look, keeping its projection but for the field of view (when
    /// given) and its depth range, which follows the new eye (see [`depth_range`]). Up is +Y,
    /// or -Z when looking straight up or down.
    pub fn apply(&self, camera: &Camera, ws_bounds: &Bounds) -> Result<Camera, LookError> {
        for p in [self.ws_eye, self.ws_target] {
            if !p.is_finite() {
                return Err(LookError::NotFinite(p));
            }
        }
        let ws_forward = self.ws_target - self.ws_eye;
        if ws_forward.length_squared() <= f32::MIN_POSITIVE {
            return Err(LookError::SamePoint(self.ws_eye));
        }
        if let Some(fov) = self.fov_degrees
            && !(fov.is_finite() && fov > 0.0 && fov < 180.0)
        {
            return Err(LookError::Fov(fov));
        }
        let projection = match camera.projection {
            Projection::Perspective { yfov, aspect, znear, zfar } => {
                let (znear, zfar) = depth_range(self.ws_eye, ws_bounds, znear, zfar);
                let yfov = self.fov_degrees.map_or(yfov, f32::to_radians);
                Projection::Perspective { yfov, aspect, znear, zfar }
            }
            Projection::Orthographic { .. } if self.fov_degrees.is_some() => return Err(LookError::Orthographic(camera.name.clone())),
            Projection::Orthographic { xmag, ymag, znear, zfar } => {
                let (znear, zfar) = depth_range(self.ws_eye, ws_bounds, znear, Some(zfar));
                Projection::Orthographic { xmag, ymag, znear, zfar: zfar.expect("a finite far plane stays finite") }
            }
        };
        let ws_up = if ws_forward.normalize().cross(Vec3::Y).length() < 1e-4 { -Vec3::Z } else { Vec3::Y };
        let moved = Camera::look_at(&camera.name, self.ws_eye, self.ws_target, ws_up, projection);
        // Finite points far apart (or far from the scene) can still overflow a length or the
        // depth range: refused here, naming the look, rather than as an invalid scene later.
        if !(moved.world_from_camera.is_finite() && moved.clip_from_camera(1.0).is_finite()) {
            return Err(LookError::OutOfRange(self.ws_eye, self.ws_target));
        }
        Ok(moved)
    }
}

/// A camera's near and far planes for an eye at `ws_eye`: the far plane (when the camera has
/// one) moves out to the farthest corner of the scene's bounds, so a camera moved away from the
/// scene still sees all of it (shadow maps are fitted to that frustum), and the near plane
/// comes in to a tenth of the distance to the nearest corner when the eye moved closer, but
/// never past 10⁻⁴ of the bounds' size, which keeps depth precision.
pub fn depth_range(ws_eye: Vec3, ws_bounds: &Bounds, znear: f32, zfar: Option<f32>) -> (f32, Option<f32>) {
    if ws_bounds.is_empty() {
        return (znear, zfar);
    }
    let corners = (0..8).map(|i| {
        Vec3::new(
            if i & 1 == 0 { ws_bounds.min.x } else { ws_bounds.max.x },
            if i & 2 == 0 { ws_bounds.min.y } else { ws_bounds.max.y },
            if i & 4 == 0 { ws_bounds.min.z } else { ws_bounds.max.z },
        )
    });
    let distances: Vec<f32> = corners.map(|c| c.distance(ws_eye)).collect();
    let farthest = distances.iter().copied().fold(0.0, f32::max);
    let nearest = distances.iter().copied().fold(f32::INFINITY, f32::min);
    let size = ws_bounds.extent().length();
    let znear = znear.min(0.1 * nearest).max(1e-4 * size);
    (znear, zfar.map(|far| far.max(1.01 * farthest)))
}

/// Parses `X,Y,Z` (three finite numbers).
pub fn parse_point(text: &str) -> Result<Vec3, String> {
    let numbers: Vec<Result<f32, _>> = text.split(',').map(|n| n.trim().parse::<f32>()).collect();
    match numbers[..] {
        [Ok(x), Ok(y), Ok(z)] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("'{text}' is not X,Y,Z (three finite numbers)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        let projection = Projection::Perspective { yfov: 0.8, aspect: None, znear: 0.5, zfar: Some(20.0) };
        Camera::look_at("main", Vec3::new(0.0, 2.0, 8.0), Vec3::ZERO, Vec3::Y, projection)
    }

    fn bounds() -> Bounds {
        Bounds { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) }
    }

    /// Found by the `light_look` fuzz target: an eye at 8.9·10²¹ parses as a finite f32, but the
    /// distance to the target squared overflows and the camera's matrix was NaN.
    #[test]
    fn a_look_beyond_f32_is_refused_by_name() {
        let look = Look { ws_eye: Vec3::new(0.0, 2.0, 8.888_889e21), ws_target: Vec3::ZERO, fov_degrees: Some(45.0) };
        assert_eq!(look.apply(&camera(), &bounds()), Err(LookError::OutOfRange(look.ws_eye, look.ws_target)));
        let near = Look { ws_eye: Vec3::new(0.0, 2.0, 1e6), ..look };
        assert!(near.apply(&camera(), &bounds()).is_ok());
    }

    #[test]
    fn the_moved_camera_looks_from_the_eye_at_the_target() {
        let look = Look { ws_eye: Vec3::new(5.0, 3.0, 1.0), ws_target: Vec3::new(0.5, 0.0, 0.0), fov_degrees: Some(30.0) };
        let moved = look.apply(&camera(), &bounds()).unwrap();
        assert!(moved.ws_position().distance(look.ws_eye) < 1e-5);
        let ws_forward = moved.world_from_camera.transform_vector3(-Vec3::Z).normalize();
        assert!(ws_forward.dot((look.ws_target - look.ws_eye).normalize()) > 1.0 - 1e-6);
        let Projection::Perspective { yfov, .. } = moved.projection else { panic!("perspective") };
        assert!((yfov - 30f32.to_radians()).abs() < 1e-6);
    }

    #[test]
    fn the_far_plane_follows_an_eye_moved_away() {
        let look = Look { ws_eye: Vec3::new(0.0, 0.0, 100.0), ws_target: Vec3::ZERO, fov_degrees: None };
        let Projection::Perspective { znear, zfar, yfov, .. } = look.apply(&camera(), &bounds()).unwrap().projection else { panic!() };
        assert!(zfar.unwrap() > 101.0 && znear == 0.5 && yfov == 0.8, "{znear} {zfar:?}");
        let near = Look { ws_eye: Vec3::new(0.0, 0.0, 1.5), ..look };
        let Projection::Perspective { znear, .. } = near.apply(&camera(), &bounds()).unwrap().projection else { panic!() };
        // A tenth of the distance to the nearest corner, (1, 1, 1): √2.25 = 1.5.
        assert!((znear - 0.15).abs() < 1e-6, "{znear}");
    }

    #[test]
    fn straight_down_is_a_valid_look() {
        let look = Look { ws_eye: Vec3::new(0.0, 10.0, 0.0), ws_target: Vec3::ZERO, fov_degrees: None };
        assert!(look.apply(&camera(), &bounds()).unwrap().world_from_camera.is_finite());
    }

    #[test]
    fn bad_looks_are_errors() {
        let same = Look { ws_eye: Vec3::ONE, ws_target: Vec3::ONE, fov_degrees: None };
        assert!(matches!(same.apply(&camera(), &bounds()), Err(LookError::SamePoint(_))));
        for fov in [0.0, 180.0, -5.0, f32::NAN] {
            let look = Look { ws_eye: Vec3::ONE, ws_target: Vec3::ZERO, fov_degrees: Some(fov) };
            assert!(matches!(look.apply(&camera(), &bounds()), Err(LookError::Fov(_))), "{fov}");
        }
        assert!(parse_point("1,2").is_err() && parse_point("1,2,nan").is_err() && parse_point("a,b,c").is_err());
        assert_eq!(parse_point("1, -2.5,3").unwrap(), Vec3::new(1.0, -2.5, 3.0));
    }
}
