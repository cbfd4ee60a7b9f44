//! The viewer's camera: orbit around a target, or fly, starting from the scene's own camera.
//!
//! The camera is a [`Look`] (eye, target, field of view), the very value `penumbra render
//! --look-from --look-at --fov` applies to the scene's camera, so the command the viewer prints
//! renders the view it shows. Until the user moves it, the viewer shows the scene's camera
//! itself and the command has no look flags.

use glam::Vec3;
use penumbra_scene::look::Look;
use penumbra_scene::{Bounds, Camera, Projection};

/// How pointer drags move the camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Drag turns the eye around the target; scroll moves it nearer or farther.
    Orbit,
    /// Drag turns the view around the eye; W/A/S/D/Q/E move the eye and target together.
    Fly,
}

/// The highest the eye may climb over or under the target, so that it never looks straight
/// along the up axis (where the orbit's yaw would be undefined).
const MAX_PITCH: f32 = 1.55;
/// Radians per pointer point dragged.
const TURN_PER_POINT: f32 = 0.008;

/// The eye and target are kept as points (not angles), so a look given on the command line
/// is printed back exactly; orbiting turns the eye's offset from the target.
#[derive(Clone, Debug)]
pub struct ViewerCamera {
    pub mode: Mode,
    ws_eye: Vec3,
    /// Where the orbit turns around.
    ws_target: Vec3,
    pub fov_degrees: f32,
    /// Whether the user moved it away from the scene's camera.
    moved: bool,
    home: Look,
    ws_bounds: Bounds,
}

impl ViewerCamera {
    /// Starts at `camera` (the scene's), looking at the point on its view axis nearest the
    /// middle of the scene, or at `initial` when the command line gave one.
    pub fn new(camera: &Camera, ws_bounds: Bounds, initial: Option<Look>) -> ViewerCamera {
        let home = home_look(camera, &ws_bounds);
        let mut this = ViewerCamera { mode: Mode::Orbit, ws_eye: Vec3::Z, ws_target: Vec3::ZERO, fov_degrees: 45.0, moved: false, home, ws_bounds };
        this.set_look(initial.unwrap_or(home));
        this.moved = initial.is_some();
        this
    }

    /// The look the frame is rendered with, or `None` while it is the scene's own camera.
    pub fn look(&self) -> Option<Look> {
        self.moved.then_some(Look { ws_eye: self.ws_eye, ws_target: self.ws_target, fov_degrees: Some(self.fov_degrees) })
    }

    pub fn ws_eye(&self) -> Vec3 {
        self.ws_eye
    }

    fn distance(&self) -> f32 {
        self.ws_eye.distance(self.ws_target).max(1e-6)
    }

    /// (yaw around +Y from +Z, pitch above the target's horizontal plane) of the eye's offset.
    fn angles(&self) -> (f32, f32) {
        let dir = (self.ws_eye - self.ws_target) / self.distance();
        (dir.x.atan2(dir.z), dir.y.clamp(-1.0, 1.0).asin())
    }

    fn set_look(&mut self, look: Look) {
        self.ws_eye = look.ws_eye;
        self.ws_target = look.ws_target;
        self.fov_degrees = look.fov_degrees.or(self.home.fov_degrees).unwrap_or(45.0);
    }

    /// Back to the scene's camera.
    pub fn reset(&mut self) {
        self.set_look(self.home);
        self.moved = false;
    }

    /// Frames the whole scene from the current direction: the bounds' sphere fills the
    /// field of view.
    pub fn frame_scene(&mut self) {
        if self.ws_bounds.is_empty() {
            return;
        }
        let radius = (0.5 * self.ws_bounds.extent().length()).max(1e-3);
        let ws_from_target = (self.ws_eye - self.ws_target) / self.distance();
        self.ws_target = self.ws_bounds.center();
        self.ws_eye = self.ws_target + radius / (0.5 * self.fov_degrees.to_radians()).sin() * ws_from_target;
        self.moved = true;
    }

    /// A pointer drag of `(dx, dy)` points: orbit turns the eye around the target, fly turns
    /// the view around the eye.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        if dx == 0.0 && dy == 0.0 {
            return;
        }
        let (yaw, pitch) = self.angles();
        let yaw = yaw - dx * TURN_PER_POINT;
        let pitch = (pitch + dy * TURN_PER_POINT).clamp(-MAX_PITCH, MAX_PITCH);
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let ws_from_target = Vec3::new(cp * sy, sp, cp * cy);
        let distance = self.distance();
        match self.mode {
            Mode::Orbit => self.ws_eye = self.ws_target + distance * ws_from_target,
            // Turning the view keeps the eye: the target swings around it.
            Mode::Fly => self.ws_target = self.ws_eye - distance * ws_from_target,
        }
        self.moved = true;
    }

    /// Moves eye and target together in the view plane by `(dx, dy)` points of a viewport
    /// `height` points tall (a drag with the right button or Shift).
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let (ws_right, ws_up) = self.ws_axes();
        let ws_shift = self.metres_per_point(self.ws_target, height) * (-dx * ws_right + dy * ws_up);
        self.ws_eye += ws_shift;
        self.ws_target += ws_shift;
        self.moved = true;
    }

    /// The camera's right and up axes, world space.
    pub fn ws_axes(&self) -> (Vec3, Vec3) {
        let ws_forward = (self.ws_target - self.ws_eye) / self.distance();
        let ws_right = ws_forward.cross(Vec3::Y).normalize_or_zero();
        (ws_right, ws_right.cross(ws_forward))
    }

    /// Metres one point of a viewport `height` points tall spans at `ws_point`'s depth.
    pub fn metres_per_point(&self, ws_point: Vec3, height: f32) -> f32 {
        let ws_forward = (self.ws_target - self.ws_eye) / self.distance();
        let depth = (ws_point - self.ws_eye).dot(ws_forward).max(1e-3);
        2.0 * depth * (0.5 * self.fov_degrees.to_radians()).tan() / height.max(1.0)
    }

    /// Scroll: nearer (positive) or farther, by a factor per scroll step.
    pub fn zoom(&mut self, steps: f32) {
        if steps == 0.0 {
            return;
        }
        self.ws_eye = self.ws_target + 0.9f32.powf(steps) * (self.ws_eye - self.ws_target);
        self.moved = true;
    }

    /// Fly: moves eye and target along the view (forward), sideways (right) and up, in units
    /// of the scene's size per second, for `seconds`.
    pub fn fly(&mut self, forward: f32, right: f32, up: f32, seconds: f32) {
        if forward == 0.0 && right == 0.0 && up == 0.0 {
            return;
        }
        let speed = 0.25 * self.ws_bounds.extent().length().max(1.0);
        let ws_forward = (self.ws_target - self.ws_eye) / self.distance();
        let ws_right = ws_forward.cross(Vec3::Y).normalize_or_zero();
        let ws_shift = speed * seconds * (forward * ws_forward + right * ws_right + up * Vec3::Y);
        self.ws_eye += ws_shift;
        self.ws_target += ws_shift;
        self.moved = true;
    }

    pub fn set_fov(&mut self, fov_degrees: f32) {
        if fov_degrees != self.fov_degrees {
            self.fov_degrees = fov_degrees.clamp(1.0, 179.0);
            self.moved = true;
        }
    }
}

/// The scene camera as a look: its eye, a target on its view axis at the middle of the scene's
/// depth (so orbiting turns around the scene, not around the eye), its field of view.
pub fn home_look(camera: &Camera, ws_bounds: &Bounds) -> Look {
    let ws_eye = camera.ws_position();
    let ws_forward = camera.world_from_camera.transform_vector3(-Vec3::Z).normalize();
    let depth = if ws_bounds.is_empty() { 1.0 } else { (ws_bounds.center() - ws_eye).dot(ws_forward) };
    let depth = if depth > 1e-3 { depth } else { (0.5 * ws_bounds.extent().length()).max(1.0) };
    let fov_degrees = match camera.projection {
        Projection::Perspective { yfov, .. } => yfov.to_degrees(),
        Projection::Orthographic { .. } => 45.0,
    };
    Look { ws_eye, ws_target: ws_eye + depth * ws_forward, fov_degrees: Some(fov_degrees) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene_camera() -> Camera {
        let projection = Projection::Perspective { yfov: 0.8, aspect: None, znear: 0.1, zfar: None };
        Camera::look_at("main", Vec3::new(0.0, 2.0, 6.0), Vec3::ZERO, Vec3::Y, projection)
    }

    fn bounds() -> Bounds {
        Bounds { min: Vec3::new(-2.0, 0.0, -2.0), max: Vec3::new(2.0, 1.0, 2.0) }
    }

    #[test]
    fn it_starts_at_the_scene_camera_and_resets_to_it() {
        let mut camera = ViewerCamera::new(&scene_camera(), bounds(), None);
        assert!(camera.look().is_none());
        assert!(camera.ws_eye().distance(Vec3::new(0.0, 2.0, 6.0)) < 1e-4);
        camera.drag(30.0, -10.0);
        let look = camera.look().expect("moved");
        assert!(look.ws_eye.distance(Vec3::new(0.0, 2.0, 6.0)) > 0.1);
        // Orbiting keeps the distance to the target.
        assert!((look.ws_eye.distance(look.ws_target) - Vec3::new(0.0, 2.0, 6.0).distance(look.ws_target)).abs() < 1e-4);
        camera.reset();
        assert!(camera.look().is_none() && camera.ws_eye().distance(Vec3::new(0.0, 2.0, 6.0)) < 1e-4);
    }

    #[test]
    fn flying_turns_around_the_eye_and_moves_along_the_view() {
        let mut camera = ViewerCamera::new(&scene_camera(), bounds(), None);
        camera.mode = Mode::Fly;
        let eye = camera.ws_eye();
        camera.drag(40.0, 5.0);
        assert!(camera.ws_eye().distance(eye) < 1e-4, "fly turns in place");
        let (target, ws_forward) = (camera.ws_target, (camera.ws_target - camera.ws_eye()).normalize());
        camera.fly(1.0, 0.0, 0.0, 0.5);
        let moved = camera.ws_target - target;
        assert!(moved.length() > 0.1 && moved.normalize().dot(ws_forward) > 0.999, "{moved}");
    }

    #[test]
    fn framing_puts_the_scene_in_view() {
        let mut camera = ViewerCamera::new(&scene_camera(), bounds(), None);
        camera.frame_scene();
        let look = camera.look().unwrap();
        assert!(look.ws_target.distance(bounds().center()) < 1e-5);
        assert!(look.ws_eye.distance(look.ws_target) > 0.5 * bounds().extent().length());
    }
}
