//! Perspective shadow maps (Stamminger & Drettakis 02): the map in the camera's post-perspective
//! space, with the sun in front of, behind or across the viewer.

use super::{Eye, casters_toward_light, fit, projected_view, single, through, uniform, visible_receivers};
use crate::shadow_map::light_space::{LightProjection, up_for};
use glam::{Mat4, Vec3, Vec4, Vec4Swizzles};
use penumbra_scene::Bounds;

/// PSM: the camera's post-perspective space (a virtual camera, slid back so every caster of
/// a visible receiver lies in front of it, with near and far fitted to the receivers), where
/// the sun is the point `l = clip_from_world · (−d, 0)`. With l.w > 0 the light is in front
/// of the viewer and the map is a perspective from l; with l.w < 0 (sun behind the viewer)
/// it lies "beyond infinity" and the order along its rays is reversed, which flipping the map's
/// depth restores; with l.w ≈ 0 it is at infinity and the map orthographic.
pub fn psm(ws_direction: Vec3, eye: &Eye, bounds: &Bounds, size: u32, margin: f32, pancake: bool) -> LightProjection {
    if projected_view(ws_direction, eye.ws_forward).is_none() {
        return uniform(ws_direction, eye, bounds, size, margin, pancake);
    }
    let receivers = visible_receivers(eye, bounds);
    let casters = casters_toward_light(&receivers, ws_direction, bounds);
    let depth = |p: &Vec3| eye.depth(*p);
    let receiver_near = receivers.iter().map(depth).fold(f32::MAX, f32::min).max(eye.near());
    let receiver_far = receivers.iter().map(depth).fold(f32::MIN, f32::max).max(receiver_near * 1.001);
    // Slide back so that the casters are at least `receiver_near` in front (keeping the
    // warp's strength at the receivers where casters allow it).
    let caster_near = casters.iter().map(depth).fold(f32::MAX, f32::min);
    let slide = (receiver_near - caster_near).max(0.0);
    let virtual_eye = eye.ws_eye - eye.ws_forward * slide;
    let (near, far) = (receiver_near.min(caster_near + slide), receiver_far + slide);
    // The virtual camera: the real one's orientation and field of view.
    let camera_from_world = Mat4::look_at_rh(virtual_eye, virtual_eye + eye.ws_forward, camera_up(eye));
    let (tan_x, tan_y) = tan_half_fov(eye);
    let clip_from_camera = Mat4::perspective_rh(2.0 * tan_y.atan(), tan_x / tan_y, near, far);
    let pps_from_world = clip_from_camera * camera_from_world;
    let l = pps_from_world * (-ws_direction.normalize()).extend(0.0);
    let pp_receivers = through(pps_from_world, &receivers);
    let pp_casters = if pancake { Vec::new() } else { through(pps_from_world, &casters) };
    let light_from_pps = if l.w.abs() < 1e-3 * l.xyz().length() {
        // At infinity: parallel light in post-perspective space, along −l.xyz.
        let dir = -l.xyz().normalize();
        let light = Mat4::look_at_rh(Vec3::ZERO, dir, up_for(dir));
        fit(&through(light, &pp_receivers), &through(light, &pp_casters), size, margin) * light
    } else {
        let at = l.xyz() / l.w;
        let mut b = Bounds::EMPTY;
        pp_receivers.iter().for_each(|&p| b.grow(p));
        let look = (b.center() - at).normalize();
        let light = Mat4::look_at_rh(at, at + look, up_for(look));
        // A 90° perspective (x/−z, y/−z) then a fit of its NDC; depth from the distance −z.
        let t = |p: Vec3| {
            let q = light.transform_point3(p);
            Vec3::new(q.x / -q.z, q.y / -q.z, -q.z)
        };
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for p in pp_receivers.iter().map(|&p| t(p)) {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        for p in pp_casters.iter().map(|&p| t(p)) {
            lo.z = lo.z.min(p.z);
            hi.z = hi.z.max(p.z);
        }
        let (dist_near, dist_far) = ((lo.z * 0.999).max(1e-6), hi.z * 1.001);
        // Reversed-Z perspective: nearest the (post-perspective) light to 1.
        let projection = Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, dist_far, dist_near);
        let grow = 1.0 + 2.0 * margin / size as f32;
        let half = (0.5 * (hi - lo).truncate()).max(glam::Vec2::splat(1e-6)) * grow;
        let c = 0.5 * (hi + lo).truncate();
        // NDC x = x/−z here; scale and offset it in clip space (x' = (x − c w) / half).
        let fit_xy = Mat4::from_cols(
            Vec4::new(1.0 / half.x, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0 / half.y, 0.0, 0.0),
            Vec4::new(0.0, 0.0, 1.0, 0.0),
            Vec4::new(-c.x / half.x, -c.y / half.y, 0.0, 1.0),
        );
        let mut m = fit_xy * projection * light;
        if l.w < 0.0 {
            // Inverted light: the true order along each ray is the reverse, z → w − z.
            m = Mat4::from_cols(Vec4::X, Vec4::Y, Vec4::new(0.0, 0.0, -1.0, 0.0), Vec4::new(0.0, 0.0, 1.0, 1.0)) * m;
        }
        m
    };
    let clip_from_world = light_from_pps * pps_from_world;
    single(clip_from_world, ws_direction, bounds)
}

/// The camera's up axis in world space.
fn camera_up(eye: &Eye) -> Vec3 {
    let top = eye.world_from_clip.project_point3(Vec3::new(0.0, 1.0, 1.0)) - eye.world_from_clip.project_point3(Vec3::new(0.0, 0.0, 1.0));
    (top - eye.ws_forward * top.dot(eye.ws_forward)).normalize()
}

/// tan of the half fields of view (x, y).
fn tan_half_fov(eye: &Eye) -> (f32, f32) {
    let centre = eye.world_from_clip.project_point3(Vec3::new(0.0, 0.0, 1.0));
    let near = eye.depth(centre);
    let right = eye.world_from_clip.project_point3(Vec3::new(1.0, 0.0, 1.0));
    let top = eye.world_from_clip.project_point3(Vec3::new(0.0, 1.0, 1.0));
    ((right - centre).length() / near, (top - centre).length() / near)
}

