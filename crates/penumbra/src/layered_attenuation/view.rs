//! The light's views: the centre view, a perspective view from the emitter's centre that the
//! layered map lives in, and one view per light sample with the centre's orientation and
//! field of view and its eye moved to the sample (parallel-shifted views, Agrawala et al. 00 §4),
//! so that reprojecting a point between them is a translation in view space.
//!
//! Texels: (0, 0) is the top-left texel, as the rasteriser's framebuffer; NDC y = +1 is row 0.
//! Depth images are reversed-Z Depth32Float (as shadow_map's perspective faces); the layers
//! store the distance from the centre along the texel's ray.

use crate::shadow_map::light_space::{corners, depth_range, up_for};
use glam::{Mat3, Mat4, Vec2, Vec3};
use penumbra_scene::{AreaShape, Bounds, Light, LightKind, Scene};

/// The widest half field of view: past ~80° a perspective image spends its texels at the rim
/// and the centre's receivers get too few. Points farther off the axis are outside the map.
pub const MAX_HALF_ANGLE_DEGREES: f32 = 80.0;
/// How much wider than the bounds' corners the view is, so that the sample views, shifted by
/// up to the emitter's size, still see the scene's rim.
const FIT_MARGIN: f32 = 1.05;

/// One perspective view of the light (the centre's or a sample's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightView {
    pub ws_eye: Vec3,
    /// The rotation from world to view axes (the view looks down −z), the same for every view
    /// of one light.
    pub view_from_world_rotation: Mat3,
    /// tan of the half field of view, horizontal and vertical (the image is square).
    pub tan_half: f32,
    pub size: u32,
    /// The view-depth range of the scene's bounds from this eye (reversed-Z: near maps to 1).
    pub near: f32,
    pub far: f32,
}

/// The bounds of every mesh but `excluded` (the light's own emitter, which sits at the eye).
pub fn bounds_without(scene: &Scene, excluded: Option<usize>) -> Bounds {
    let mut b = Bounds::EMPTY;
    for (_, mesh) in scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded) {
        mesh.ws_positions.iter().for_each(|&p| b.grow(p));
    }
    b
}

/// The direction the centre view looks: a flat emitter's emitting normal (a two-sided one's
/// first side), otherwise from the centre toward the middle of the scene's bounds.
pub fn forward(light: &Light, ws_centre: Vec3, bounds: &Bounds) -> Vec3 {
    let toward_scene = (0.5 * (bounds.min + bounds.max) - ws_centre).try_normalize().unwrap_or(Vec3::NEG_Y);
    match &light.kind {
        LightKind::Area(area) => match area.shape {
            AreaShape::Rect { u_half, v_half, .. } => u_half.cross(v_half).try_normalize().unwrap_or(toward_scene),
            AreaShape::Disk { normal, .. } => normal.try_normalize().unwrap_or(toward_scene),
            AreaShape::Sphere { .. } | AreaShape::Mesh => toward_scene,
        },
        LightKind::Point { .. } | LightKind::Spot { .. } | LightKind::Directional { .. } => toward_scene,
    }
}

impl LightView {
    /// The centre view of an area light: from its centre along [`forward`], just wide enough
    /// for the corners of `bounds` in front of it, at most [`MAX_HALF_ANGLE_DEGREES`].
    pub fn centre(ws_centre: Vec3, ws_forward: Vec3, bounds: &Bounds, size: u32) -> LightView {
        let rotation = Mat3::from_mat4(Mat4::look_at_rh(Vec3::ZERO, ws_forward, up_for(ws_forward)));
        let max_tan = MAX_HALF_ANGLE_DEGREES.to_radians().tan();
        let fitted = corners(bounds).iter().fold(0.0f32, |tan, &c| {
            let v = rotation * (c - ws_centre);
            // A corner on or behind the eye's plane needs the widest view.
            if -v.z <= 1e-6 { max_tan } else { tan.max(v.x.abs().max(v.y.abs()) / -v.z) }
        });
        let tan_half = (fitted * FIT_MARGIN).clamp(1e-3, max_tan);
        LightView { ws_eye: ws_centre, view_from_world_rotation: rotation, tan_half, size, near: 0.0, far: 0.0 }.with_depth_range(bounds)
    }

    /// The same orientation and field of view from `ws_eye` (a light sample), with its own
    /// depth range over `bounds`.
    pub fn moved_to(&self, ws_eye: Vec3, bounds: &Bounds) -> LightView {
        LightView { ws_eye, ..*self }.with_depth_range(bounds)
    }

    fn with_depth_range(self, bounds: &Bounds) -> LightView {
        let (near, far) = depth_range(self.ws_eye, bounds);
        // The nearest distance is a surface's when one lies on the bounds' face toward the eye
        // (a sheet straight below a sample: all of it at that view depth), which the clipper
        // may then cut: 1 % nearer keeps it in.
        LightView { near: 0.99 * near, far, ..self }
    }

    pub fn view_from_world(&self) -> Mat4 {
        Mat4::from_mat3(self.view_from_world_rotation) * Mat4::from_translation(-self.ws_eye)
    }

    /// Reversed-Z (glam's perspective with near and far swapped), square.
    pub fn clip_from_view(&self) -> Mat4 {
        Mat4::perspective_rh(2.0 * self.tan_half.atan(), 1.0, self.far, self.near)
    }

    pub fn clip_from_world(&self) -> Mat4 {
        self.clip_from_view() * self.view_from_world()
    }

    /// The view depth (distance along the view axis) of a stored reversed-Z depth `d`: the
    /// inverse of d = near (far − z) / ((far − near) z); 0 (cleared) is the far plane.
    pub fn view_depth(&self, d: f32) -> f32 {
        self.near * self.far / (d * (self.far - self.near) + self.near)
    }

    /// Where `ws_p` lands: continuous texel coordinates ((0, 0) the top-left corner of the
    /// image, texel centres at +0.5) and its view depth; `None` behind the eye.
    pub fn project(&self, ws_p: Vec3) -> Option<(Vec2, f32)> {
        let v = self.view_from_world_rotation * (ws_p - self.ws_eye);
        let z = -v.z;
        if z.is_nan() || z <= 0.0 {
            return None;
        }
        let ndc = Vec2::new(v.x, v.y) / (z * self.tan_half);
        Some((Vec2::new(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y) * self.size as f32, z))
    }

    /// The unit world direction through the centre of texel (x, y).
    pub fn texel_ray(&self, x: u32, y: u32) -> Vec3 {
        let s = self.size as f32;
        let ndc = Vec2::new(2.0 * (x as f32 + 0.5) / s - 1.0, 1.0 - 2.0 * (y as f32 + 0.5) / s);
        (self.view_from_world_rotation.transpose() * (ndc * self.tan_half).extend(-1.0)).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> Bounds {
        Bounds { min: Vec3::new(-2.0, 0.0, -2.0), max: Vec3::new(2.0, 2.5, 2.0) }
    }

    #[test]
    fn the_centre_view_fits_the_bounds_below_a_downward_light() {
        let bounds = Bounds { min: Vec3::new(-2.0, 0.0, -2.0), max: Vec3::new(2.0, 1.0, 2.0) };
        let view = LightView::centre(Vec3::new(0.0, 3.0, 0.0), Vec3::NEG_Y, &bounds, 256);
        // The widest corner: 2 m off the axis (either axis) 2 m below.
        assert!((view.tan_half - 1.0 * FIT_MARGIN).abs() < 1e-5, "{}", view.tan_half);
        for c in corners(&bounds) {
            let (texel, z) = view.project(c).unwrap();
            assert!(texel.min_element() >= 0.0 && texel.max_element() <= 256.0 && z > 0.0, "{c} → {texel} {z}");
        }
        // A corner level with the eye needs the widest view.
        let wide = LightView::centre(Vec3::new(0.0, 2.5, 0.0), Vec3::NEG_Y, &room(), 256);
        assert_eq!(wide.tan_half, MAX_HALF_ANGLE_DEGREES.to_radians().tan());
    }

    #[test]
    fn texel_rays_project_back_to_their_texel_centres_and_depth_inverts() {
        let view = LightView::centre(Vec3::new(0.3, 2.4, -0.2), Vec3::new(0.1, -1.0, 0.2).normalize(), &room(), 64);
        for (x, y) in [(0, 0), (63, 0), (17, 40), (63, 63)] {
            let p = view.ws_eye + 1.7 * view.texel_ray(x, y);
            let (texel, _) = view.project(p).unwrap();
            assert!((texel - Vec2::new(x as f32 + 0.5, y as f32 + 0.5)).length() < 1e-3, "({x}, {y}) → {texel}");
            let clip = view.clip_from_world() * p.extend(1.0);
            let z = view.view_depth(clip.z / clip.w);
            let (_, z_projected) = view.project(p).unwrap();
            assert!((z - z_projected).abs() < 1e-4 * z, "{z} {z_projected}");
        }
        // The clip-space y of the top row is +1, as the rasteriser's row 0.
        let top = view.clip_from_world() * (view.ws_eye + view.texel_ray(10, 0)).extend(1.0);
        assert!(top.y / top.w > 0.9);
    }

    #[test]
    fn a_sample_view_is_the_centre_view_shifted() {
        let centre = LightView::centre(Vec3::new(0.0, 2.4, 0.0), Vec3::NEG_Y, &room(), 128);
        let sample = centre.moved_to(Vec3::new(0.2, 2.4, 0.1), &room());
        assert_eq!((sample.view_from_world_rotation, sample.tan_half), (centre.view_from_world_rotation, centre.tan_half));
        // A point below the sample by 1 m lands at the sample image's centre.
        let (texel, z) = sample.project(Vec3::new(0.2, 1.4, 0.1)).unwrap();
        assert!((texel - Vec2::splat(64.0)).length() < 1e-3 && (z - 1.0).abs() < 1e-5);
    }
}
