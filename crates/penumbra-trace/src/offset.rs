//! Shadow-ray origins and ends that neither hit the surface they leave (acne) nor skip an
//! occluder just behind it (leaks), in the spirit of Wächter & Binder 2019 ("A Fast and
//! Robust Method for Avoiding Self-Intersection", Ray Tracing Gems ch. 6).
//!
//! Surface points arrive as f32 positions (G-buffer interpolation or our own barycentric
//! interpolation), so they sit off the true surface by a few ulps of the coordinates involved,
//! and the triangle test's own rounding is a few ulps of the vertex coordinates measured from
//! the ray origin. Both scale with coordinate magnitude, so the offset does too:
//! `ε(p) = max(2⁻¹⁷ · |p|∞, 2⁻²¹ · M)`, M the largest coordinate magnitude in the scene.
//! 2⁻¹⁷ is 64 ulps of p's largest coordinate. The scene term, 4 ulps of M, is a safeguard for
//! points near the origin on triangles whose vertices are far away (a 200 m ground plane seen
//! at 1 m), where the triangle test's rounding is set by the vertices rather than by p; the
//! tests found no acne there without it, so it is kept small.
//! At |p| = 10 m, ε is 76 µm: a 1 mm wall still stops the ray.

use glam::Vec3;

/// Offset relative to the point's largest coordinate magnitude (2⁻¹⁷ ≈ 64 ulps).
pub const OFFSET_RELATIVE: f32 = 1.0 / 131_072.0;
/// Offset relative to the scene's largest coordinate magnitude (2⁻²¹ ≈ 4 ulps).
pub const OFFSET_SCENE_RELATIVE: f32 = 1.0 / 2_097_152.0;

/// The offset rule for one scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayOffset {
    /// The smallest offset anywhere in the scene: OFFSET_SCENE_RELATIVE · M.
    floor: f32,
}

impl RayOffset {
    /// `ws_max_abs` is the scene's largest |coordinate| (M above).
    pub fn new(ws_max_abs: f32) -> Self {
        RayOffset { floor: (OFFSET_SCENE_RELATIVE * ws_max_abs).max(f32::MIN_POSITIVE) }
    }

    /// The smallest offset anywhere in the scene (OFFSET_SCENE_RELATIVE · M, at least the
    /// smallest normal f32), for a tracer outside this crate that applies the same rule.
    pub fn floor(&self) -> f32 {
        self.floor
    }

    /// ε(p): the distance a ray end at `ws_p` is moved off the surface.
    pub fn epsilon(&self, ws_p: Vec3) -> f32 {
        (OFFSET_RELATIVE * ws_p.abs().max_element()).max(self.floor)
    }

    /// The shadow-ray origin for surface point `ws_p` with unit normal `ws_n`, moved to the
    /// side the normal points to (the side lights are sampled on).
    pub fn origin(&self, ws_p: Vec3, ws_n: Vec3) -> Vec3 {
        ws_p + ws_n * self.epsilon(ws_p)
    }

    /// Direction and t_max of the segment from `ws_origin` to just before `ws_target`: it
    /// stops ε(target) short, so a target on a surface (a light sample on its emitter) is not
    /// blocked by that surface. `None` when the two are closer than that.
    pub fn segment(&self, ws_origin: Vec3, ws_target: Vec3) -> Option<(Vec3, f32)> {
        let direction = ws_target - ws_origin;
        let length = direction.length();
        let t_max = 1.0 - self.epsilon(ws_target) / length;
        (t_max > 0.0).then_some((direction, t_max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_scales_with_the_coordinates_and_never_drops_below_the_scene_floor() {
        let offset = RayOffset::new(100.0);
        assert_eq!(offset.epsilon(Vec3::new(0.0, 1e-3, 0.0)), 100.0 * OFFSET_SCENE_RELATIVE);
        let far = Vec3::new(-80.0, 2.0, 5.0);
        assert_eq!(offset.epsilon(far), 80.0 * OFFSET_RELATIVE);
        assert!(offset.epsilon(far) < 1e-3, "a 1 mm wall must stay thicker than the offset");
    }

    #[test]
    fn segments_stop_short_of_the_target() {
        let offset = RayOffset::new(10.0);
        let (d, t_max) = offset.segment(Vec3::ZERO, Vec3::new(0.0, 4.0, 0.0)).unwrap();
        let end = d * t_max;
        assert!(end.y < 4.0 && 4.0 - end.y <= 2.0 * offset.epsilon(Vec3::new(0.0, 4.0, 0.0)));
        assert!(offset.segment(Vec3::ZERO, Vec3::splat(1e-9)).is_none());
    }
}
