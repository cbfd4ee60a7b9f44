//! The warps on the CPU: receivers in the map, casters on their texel, and each warp's own
//! properties.

use super::*;
use glam::Vec4Swizzles;
use crate::shadow_map::light_space::texture_from_clip;

/// `columns`' 200 m ground with 6 m columns, its camera and its low sun (10° up).
fn columns() -> (Bounds, Eye, Vec3) {
    let bounds = Bounds { min: Vec3::new(-100.0, 0.0, -100.0), max: Vec3::new(100.0, 6.0, 100.0) };
    let eye = eye_at(Vec3::new(0.0, 1.7, 26.0), Vec3::new(0.0, 1.0, 0.0));
    let (e, a) = (10f32.to_radians(), 30f32.to_radians());
    let sun = -Vec3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos());
    (bounds, eye, sun)
}

fn eye_at(ws_eye: Vec3, target: Vec3) -> Eye {
    let camera_from_world = Mat4::look_at_rh(ws_eye, target, Vec3::Y);
    let clip_from_world = Mat4::perspective_rh(50f32.to_radians(), 1.0, 400.0, 0.1) * camera_from_world;
    Eye { world_from_clip: clip_from_world.inverse(), ws_eye, ws_forward: (target - ws_eye).normalize(), perspective: true }
}

fn to_texture(face: &Face, p: Vec3) -> Vec3 {
    (texture_from_clip() * face.clip_from_world).project_point3(p)
}

/// Visible ground and column points of `columns`, inside the camera frustum.
fn visible_points(eye: &Eye, bounds: &Bounds) -> Vec<Vec3> {
    let clip_from_world = eye.world_from_clip.inverse();
    let mut out = Vec::new();
    for i in 0..400 {
        let t = i as f32 * 0.61803;
        let p = Vec3::new(-90.0 + 180.0 * t.fract(), 5.9 * (t * 7.31).fract(), -95.0 + 190.0 * (t * 3.7).fract());
        let q = clip_from_world * p.extend(1.0);
        let ndc = q.xyz() / q.w;
        if q.w > 0.0 && ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0 && ndc.z > 0.0 && p.cmpge(bounds.min).all() && p.cmple(bounds.max).all() {
            out.push(p);
        }
    }
    assert!(out.len() > 50, "{} visible test points", out.len());
    out
}

/// Every visible receiver lands inside its face, and a caster between it and the light
/// (up to the scene's end, possibly behind the camera) lands on the same texel with a
/// larger (nearer-the-light) reversed-Z depth: the warp keeps the shadow test valid.
fn assert_casts(p: &LightProjection, eye: &Eye, bounds: &Bounds, sun: Vec3, size: u32, what: &str) {
    let face_of = |q: Vec3| -> usize {
        if p.layout != Layout::Cascades {
            return 0;
        }
        let d = eye.depth(q);
        p.cascade_ends.iter().take(p.faces.len() - 1).position(|&end| d < end).unwrap_or(p.faces.len() - 1)
    };
    for r in visible_points(eye, bounds) {
        let face = &p.faces[face_of(r)];
        let t = to_texture(face, r);
        assert!(t.x > 0.0 && t.x < 1.0 && t.y > 0.0 && t.y < 1.0 && t.z > 0.0 && t.z < 1.0, "{what}: receiver {r} → {t}");
        for s in [0.5, 3.0, 12.0] {
            let c = r - sun * s;
            if c.y > bounds.max.y {
                continue;
            }
            let tc = to_texture(face, c);
            let texel_error = (tc.truncate() - t.truncate()).abs().max_element() * size as f32;
            assert!(texel_error < 0.05, "{what}: caster {c} of {r} is {texel_error} texels away");
            // Pancaked casters clamp to depth 1: still nearer.
            assert!(tc.z.min(1.0) > t.z || tc.z >= 1.0, "{what}: caster {c} depth {} not nearer than receiver {}", tc.z, t.z);
        }
    }
}

#[test]
fn every_warp_keeps_receivers_in_the_map_and_casters_on_their_texel() {
    let (bounds, eye, sun) = columns();
    for pancake in [true, false] {
        for warp in [Warp::Uniform, Warp::Lispsm, Warp::Psm, Warp::Cascades { count: 4, lambda: 0.8 }, Warp::Cascades { count: 1, lambda: 0.8 }] {
            let p = directional(warp, sun, &eye, &bounds, 2048, 2.0, pancake);
            assert_casts(&p, &eye, &bounds, sun, 2048, &format!("{warp:?} pancake {pancake}"));
        }
    }
}

#[test]
fn psm_handles_the_sun_behind_the_viewer_and_casters_behind_the_camera() {
    let (bounds, _, _) = columns();
    // Looking north-west with the sun low behind the viewer's back: l.w < 0 (inverted),
    // and casters of the nearest receivers stand behind the camera.
    let eye = eye_at(Vec3::new(10.0, 1.7, 30.0), Vec3::new(0.0, 0.5, 0.0));
    let behind = (eye.ws_forward * Vec3::new(1.0, 0.0, 1.0) + Vec3::new(0.0, -0.25, 0.0)).normalize();
    let p = psm(behind, &eye, &bounds, 2048, 2.0, true);
    assert_casts(&p, &eye, &bounds, behind, 2048, "sun behind");
    // Facing the sun: l.w > 0, the regular case; and a sun across the view: l.w ≈ 0.
    let facing = (-eye.ws_forward * Vec3::new(1.0, 0.0, 1.0) + Vec3::new(0.0, -0.3, 0.0)).normalize();
    assert_casts(&psm(facing, &eye, &bounds, 2048, 2.0, true), &eye, &bounds, facing, 2048, "sun ahead");
    let right = eye.ws_forward.cross(Vec3::Y).normalize();
    let across = (right + Vec3::new(0.0, -0.3, 0.0)).normalize();
    assert_casts(&psm(across, &eye, &bounds, 2048, 2.0, true), &eye, &bounds, across, 2048, "sun across");
}

#[test]
fn lispsm_with_n_to_infinity_is_the_uniform_map() {
    let (bounds, eye, sun) = columns();
    let far = lispsm(sun, &eye, &bounds, 2048, 2.0, true, Some(1e7));
    let flat = uniform(sun, &eye, &bounds, 2048, 2.0, true);
    for r in visible_points(&eye, &bounds) {
        let (a, b) = (to_texture(&far.faces[0], r), to_texture(&flat.faces[0], r));
        assert!((a.truncate() - b.truncate()).abs().max_element() < 2e-3, "{r}: {a} vs {b}");
    }
    // The optimal n is finite here and does warp: near receivers get more texels.
    let opt = lispsm(sun, &eye, &bounds, 2048, 2.0, true, None);
    let near = Vec3::new(0.0, 0.0, 20.0);
    let span = |p: &LightProjection| (to_texture(&p.faces[0], near) - to_texture(&p.faces[0], near + Vec3::X * 0.5)).truncate().length();
    assert!(span(&opt) > 2.0 * span(&flat), "LiSPSM near span {} vs uniform {}", span(&opt), span(&flat));
}

#[test]
fn lispsm_n_follows_the_formula_and_falls_back_when_light_and_view_are_parallel() {
    // sin γ = 1: n = z_n + √(z_n z_f) with z_f = z_n + d.
    assert!((lispsm_n(1.0, 99.0, 1.0) - 11.0).abs() < 1e-5);
    // A smaller sin γ pushes n out (less warp).
    assert!(lispsm_n(1.0, 99.0, 0.2) > lispsm_n(1.0, 99.0, 0.6));
    let (bounds, eye, _) = columns();
    let along_view = (eye.ws_forward + Vec3::new(0.0, -0.01, 0.0)).normalize();
    let l = lispsm(along_view, &eye, &bounds, 1024, 1.0, true, None);
    let u = uniform(along_view, &eye, &bounds, 1024, 1.0, true);
    assert_eq!(l.faces, u.faces);
    assert_eq!(psm(along_view, &eye, &bounds, 1024, 1.0, true).faces, u.faces);
}

#[test]
fn cascades_cover_their_slices_and_split_between_log_and_uniform() {
    let s = practical_splits(1.0, 100.0, 4, 1.0);
    assert!((s[2] - 10.0).abs() < 1e-4 && (s[4] - 100.0).abs() < 1e-3, "logarithmic {s:?}");
    let s = practical_splits(1.0, 100.0, 4, 0.0);
    assert!((s[2] - 50.5).abs() < 1e-4, "uniform {s:?}");
    let (bounds, eye, sun) = columns();
    let p = cascades(sun, &eye, &bounds, 2048, 2.0, true, 4, 0.8);
    assert_eq!(p.faces.len(), 4);
    let (near, far) = cascade_range(&eye, &bounds);
    let splits = practical_splits(near, far, 4, 0.8);
    for i in 0..4 {
        assert!((p.cascade_ends[i] - splits[i + 1]).abs() < 1e-3 * splits[i + 1]);
        // The slice, and the previous slice's blend band, lie inside the face.
        let start = if i > 0 { splits[i] - crate::shadow_map::gpu::CASCADE_BLEND * (splits[i] - splits[i - 1]) } else { near };
        for c in receiver_body(&eye.slice_corners(start, splits[i + 1]), &bounds) {
            let t = to_texture(&p.faces[i], c);
            assert!(t.x >= 0.0 && t.x <= 1.0 && t.y >= 0.0 && t.y <= 1.0 && t.z >= 0.0 && t.z <= 1.0, "cascade {i}: {c} → {t}");
        }
    }
}

#[test]
fn cascades_move_by_whole_texels_and_keep_their_size_as_the_camera_moves() {
    let (bounds, eye, sun) = columns();
    let size = 1024;
    let a = cascades(sun, &eye, &bounds, size, 2.0, true, 3, 0.8);
    // A small step and a small turn.
    let moved = eye_at(eye.ws_eye + Vec3::new(0.37, 0.0, -0.21), Vec3::new(0.37 + 0.4, 1.0, -0.21));
    let b = cascades(sun, &moved, &bounds, size, 2.0, true, 3, 0.8);
    assert_eq!(cascade_range(&eye, &bounds), cascade_range(&moved, &bounds), "the test should move within one step");
    let fixed = Vec3::new(1.3, 0.0, 4.2);
    for i in 0..3 {
        let (ta, tb) = (to_texture(&a.faces[i], fixed), to_texture(&b.faces[i], fixed));
        let shift = (tb - ta).truncate() * size as f32;
        assert!((shift - shift.round()).abs().max_element() < 0.02, "cascade {i}: moved by {shift} texels");
        let width = |p: &LightProjection| (to_texture(&p.faces[i], fixed + Vec3::X) - to_texture(&p.faces[i], fixed)).truncate().length();
        assert!((width(&a) / width(&b) - 1.0).abs() < 1e-3, "cascade {i} changed size");
    }
}

#[test]
fn an_orthographic_camera_gets_uniform_maps_and_cascades_that_still_cover_it() {
    let (bounds, _, sun) = columns();
    let (ws_eye, target) = (Vec3::new(0.0, 30.0, 60.0), Vec3::new(0.0, 0.0, 0.0));
    let clip_from_world = Mat4::orthographic_rh(-40.0, 40.0, -40.0, 40.0, 200.0, 0.1) * Mat4::look_at_rh(ws_eye, target, Vec3::Y);
    let eye = Eye { world_from_clip: clip_from_world.inverse(), ws_eye, ws_forward: (target - ws_eye).normalize(), perspective: false };
    // No perspective aliasing to undo: PSM and LiSPSM are the uniform map.
    let flat = directional(Warp::Uniform, sun, &eye, &bounds, 1024, 1.0, true);
    assert_eq!(directional(Warp::Psm, sun, &eye, &bounds, 1024, 1.0, true).faces, flat.faces);
    assert_eq!(directional(Warp::Lispsm, sun, &eye, &bounds, 1024, 1.0, true).faces, flat.faces);
    assert_casts(&flat, &eye, &bounds, sun, 1024, "orthographic uniform");
    let c = directional(Warp::Cascades { count: 3, lambda: 0.8 }, sun, &eye, &bounds, 1024, 1.0, true);
    assert_casts(&c, &eye, &bounds, sun, 1024, "orthographic cascades");
}

#[test]
fn receiver_body_is_the_frustum_clipped_to_the_box() {
    let (bounds, eye, _) = columns();
    let (near, far) = eye.visible_depths(&bounds).unwrap();
    let body = receiver_body(&eye.slice_corners(near, far), &bounds);
    assert!(body.iter().all(|p| p.cmpge(bounds.min - 0.01).all() && p.cmple(bounds.max + 0.01).all()));
    // The visible ground ends where the frustum leaves the 100 m box (z = −100).
    let deepest = body.iter().map(|p| p.z).fold(f32::MAX, f32::min);
    assert!((deepest + 100.0).abs() < 0.01, "{deepest}");
    assert!(near < 1.0 && far > 100.0, "{near} {far}");
}
