//! From a scene camera and an image size to the matrices the passes use.

use glam::{Mat4, Vec3};
use penumbra_scene::{Camera, Projection};

/// The camera of one frame.
#[derive(Clone, Copy, Debug)]
pub struct View {
    /// The rasteriser's projection, which every camera pass (the G-buffer, stencil marks,
    /// shadow volumes) draws through: reversed-Z (depth 1.0 at the near plane) with the far
    /// plane at infinity for a perspective camera, so that shadow volumes' caps at infinity
    /// are never clipped; an orthographic camera's own projection.
    pub clip_from_world: Mat4,
    /// The camera's own projection with its far plane ([`Camera::clip_from_camera`]): the
    /// frustum it sees, which shadow maps are fitted to.
    pub frustum_clip_from_world: Mat4,
    pub camera_from_world: Mat4,
    pub ws_eye: Vec3,
    /// Unit view direction (the camera's -Z in world space).
    pub ws_forward: Vec3,
    pub perspective: bool,
}

impl View {
    pub fn new(camera: &Camera, aspect: f32) -> View {
        let camera_from_world = camera.world_from_camera.inverse();
        let clip_from_camera = camera.clip_from_camera(aspect);
        let raster_from_camera = match camera.projection {
            Projection::Perspective { yfov, znear, .. } => Mat4::perspective_infinite_reverse_rh(yfov, aspect, znear),
            Projection::Orthographic { .. } => clip_from_camera,
        };
        View {
            clip_from_world: raster_from_camera * camera_from_world,
            frustum_clip_from_world: clip_from_camera * camera_from_world,
            camera_from_world,
            ws_eye: camera.ws_position(),
            ws_forward: camera.world_from_camera.transform_vector3(-Vec3::Z).normalize(),
            perspective: matches!(camera.projection, Projection::Perspective { .. }),
        }
    }

    /// Camera distance of a world-space point: Euclidean from the eye for a perspective
    /// camera, from the image plane for an orthographic one.
    pub fn distance(&self, ws_point: Vec3) -> f32 {
        if self.perspective { (ws_point - self.ws_eye).length() } else { (ws_point - self.ws_eye).dot(self.ws_forward) }
    }
}

/// The image size: both given wins; otherwise the missing side follows the camera's aspect
/// ratio (square when the camera has none), from 512 when neither is given.
pub fn image_size(camera: &Camera, width: Option<u32>, height: Option<u32>) -> (u32, u32) {
    let aspect = match camera.projection {
        Projection::Perspective { aspect, .. } => aspect.unwrap_or(1.0),
        Projection::Orthographic { xmag, ymag, .. } => xmag / ymag,
    };
    let from_width = |w: u32| ((w as f32 / aspect).round() as u32).max(1);
    match (width, height) {
        (Some(w), Some(h)) => (w, h),
        (Some(w), None) => (w, from_width(w)),
        (None, Some(h)) => (((h as f32 * aspect).round() as u32).max(1), h),
        (None, None) => (512, from_width(512)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reversed_z_puts_near_at_one_and_far_at_zero() {
        let projection = Projection::Perspective { yfov: 1.0, aspect: None, znear: 0.5, zfar: Some(100.0) };
        let camera = Camera::look_at("c", Vec3::ZERO, -Vec3::Z, Vec3::Y, projection);
        let view = View::new(&camera, 1.0);
        let near = view.frustum_clip_from_world.project_point3(Vec3::new(0.0, 0.0, -0.5));
        let far = view.frustum_clip_from_world.project_point3(Vec3::new(0.0, 0.0, -100.0));
        assert!((near.z - 1.0).abs() < 1e-5 && far.z.abs() < 1e-5, "near {near} far {far}");
        // The rasteriser's far plane is at infinity; x and y are the camera's.
        let raster_near = view.clip_from_world.project_point3(Vec3::new(0.0, 0.0, -0.5));
        let at_infinity = view.clip_from_world * glam::Vec4::new(0.3, 0.2, -1.0, 0.0);
        assert!((raster_near.z - 1.0).abs() < 1e-5 && at_infinity.z.abs() < 1e-7, "near {raster_near} infinity {at_infinity}");
        let p = Vec3::new(0.3, -0.2, -7.0);
        let (a, b) = (view.clip_from_world.project_point3(p), view.frustum_clip_from_world.project_point3(p));
        assert!((a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6);
    }

    #[test]
    fn missing_side_follows_the_camera_aspect() {
        let projection = Projection::Perspective { yfov: 1.0, aspect: Some(2.0), znear: 0.1, zfar: None };
        let camera = Camera::look_at("c", Vec3::ZERO, -Vec3::Z, Vec3::Y, projection);
        assert_eq!(image_size(&camera, None, None), (512, 256));
        assert_eq!(image_size(&camera, None, Some(100)), (200, 100));
        assert_eq!(image_size(&camera, Some(64), Some(64)), (64, 64));
    }
}
