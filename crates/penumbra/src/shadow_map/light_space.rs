//! The light's projections: pure functions from a light, the scene bounds and the camera to the
//! `clip_from_world` of each shadow-map face, and the bias matrix from clip to texture space.
//!
//! Depth convention: reversed-Z everywhere (depth 1 at the light's near plane, 0 at its far
//! plane), stored in Depth32Float. For the perspective maps (spot, point) this spreads float
//! precision evenly over distance, as for the camera; for the orthographic map (directional)
//! depth is linear and the float exponent only refines the far end, which costs nothing.
//! Dual-paraboloid maps (point lights with `omni=paraboloid`) store reversed *linear*
//! distance, depth = 1 − |p − light| / far in [0, 1]: their mapping is not projective, so no
//! perspective z exists, and the rasterizer interpolates this depth linearly over the small
//! tessellated triangles (tessellate.rs) without a w to divide by.

use glam::{Mat4, Vec3, Vec4};
use penumbra_scene::Bounds;

/// The bias matrix (NDC [-1, 1]² → texture [0, 1]², y flipped because texture rows go down;
/// depth unchanged): `texture_from_world = texture_from_clip() * clip_from_world`.
pub fn texture_from_clip() -> Mat4 {
    Mat4::from_cols_array(&[0.5, 0.0, 0.0, 0.0, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.5, 0.0, 1.0])
}

/// One face of a light's shadow map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Layout::Paraboloid: the face's `light_from_world` (rotation and translation, the
    /// paraboloid's axis +z); its mapping to clip space is not a matrix but
    /// `paraboloid_from_light` (and paraboloid.wgsl on the GPU).
    pub clip_from_world: Mat4,
}

/// How the shader picks a receiver's face (`ShadowLight.ws_position.w` in lookup.wgsl).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// One face: spot, directional with a single warped or uniform map.
    Single = 0,
    /// Six 90° faces, chosen by the major axis of `ws_position → p`.
    Cube = 1,
    /// Directional cascades, chosen by the receiver's view depth against `cascade_ends`.
    Cascades = 2,
    /// Two paraboloid hemispheres (Brabec et al. 02) around +Y (face 0) and −Y (face 1),
    /// chosen by the sign of `p − ws_position` along the face's light-space z.
    Paraboloid = 3,
}

/// A light's shadow-map projection: one face (spot, directional), six (cube) or one per
/// cascade (directional).
#[derive(Clone, Debug, PartialEq)]
pub struct LightProjection {
    pub faces: Vec<Face>,
    pub layout: Layout,
    /// The light's position for perspective maps (face selection, distances).
    pub ws_position: Vec3,
    /// Perspective faces around a point (spot, cube) or a directional light's faces.
    pub perspective: bool,
    /// The far plane's distance for perspective faces (0 for directional ones).
    pub far: f32,
    /// Directional lights: depth along the light in metres is `depth_plane · (p, 1)`, 0 at the
    /// scene's extent nearest the light and `depth_extent` at its farthest (PCSS, VSM, ESM
    /// need a linear depth that a warp's projective z is not).
    pub depth_plane: Vec4,
    pub depth_extent: f32,
    /// Cascades: the view depth (along the camera's forward axis) where each face ends.
    pub cascade_ends: [f32; 4],
    /// Layout::Paraboloid: the scale 1 / (1 + ε) of the paraboloid's (x, y), which leaves the
    /// filter's margin in texels between the 90° rim and the face's edge; 0 otherwise.
    pub paraboloid_scale: f32,
}

impl LightProjection {
    /// A perspective projection around `ws_position` (spot, cube) with `far` as its far plane.
    fn around_point(faces: Vec<Face>, layout: Layout, ws_position: Vec3, far: f32) -> LightProjection {
        LightProjection {
            faces,
            layout,
            ws_position,
            perspective: true,
            far,
            depth_plane: Vec4::ZERO,
            depth_extent: 0.0,
            cascade_ends: [0.0; 4],
            paraboloid_scale: 0.0,
        }
    }

    /// A directional light's projection: `faces` (one, or one per cascade ending at
    /// `cascade_ends`) and the depth plane along `ws_direction` through `bounds`.
    pub fn directional(faces: Vec<Face>, layout: Layout, ws_direction: Vec3, bounds: &Bounds, cascade_ends: [f32; 4]) -> LightProjection {
        let d = ws_direction.normalize();
        let along: Vec<f32> = corners(bounds).iter().map(|c| c.dot(d)).collect();
        let (first, last) = along.iter().fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        LightProjection {
            faces,
            layout,
            ws_position: Vec3::ZERO,
            perspective: false,
            far: 0.0,
            depth_plane: d.extend(-first),
            depth_extent: (last - first).max(1e-3),
            cascade_ends,
            paraboloid_scale: 0.0,
        }
    }

    /// 1 / far for perspective faces, 0 for directional ones (moments.wgsl's convention).
    pub fn inverse_far(&self) -> f32 {
        if self.far > 0.0 { 1.0 / self.far } else { 0.0 }
    }
}

/// The distance range from `ws_eye` that holds all of `bounds`: (near, far), near at least
/// far / 10⁴ (reversed-Z float keeps that ratio without loss) and far a little past the last corner.
pub fn depth_range(ws_eye: Vec3, bounds: &Bounds) -> (f32, f32) {
    let far = corners(bounds).iter().map(|c| (*c - ws_eye).length()).fold(0.0f32, f32::max).max(1e-3) * 1.01;
    let nearest = (ws_eye.clamp(bounds.min, bounds.max) - ws_eye).length();
    (nearest.max(far * 1e-4), far)
}

pub fn corners(b: &Bounds) -> [Vec3; 8] {
    std::array::from_fn(|i| Vec3::new([b.min.x, b.max.x][i & 1], [b.min.y, b.max.y][(i >> 1) & 1], [b.min.z, b.max.z][i >> 2]))
}

/// An up vector not parallel to `forward`.
pub fn up_for(forward: Vec3) -> Vec3 {
    if forward.y.abs() > 0.9 { Vec3::Z } else { Vec3::Y }
}

/// The angle to add to a half field of view so that `margin` texels of a `size` map lie
/// outside it: filter kernels near the frustum's edge then read inside the map.
fn widened_tan(tan_half: f32, margin: f32, size: u32) -> f32 {
    tan_half * (1.0 + 2.0 * margin / size as f32)
}

/// Spot light: a square perspective frustum around the cone (half-angle `outer_cone`),
/// `margin` texels wider, over the depth range of `bounds`.
pub fn spot(ws_position: Vec3, ws_direction: Vec3, outer_cone: f32, bounds: &Bounds, size: u32, margin: f32) -> LightProjection {
    let (near, far) = depth_range(ws_position, bounds);
    // Wider than ~170° a single perspective map wastes most of its texels at the rim.
    let tan_half = widened_tan(outer_cone.min(85f32.to_radians()).tan(), margin, size);
    let light_from_world = Mat4::look_at_rh(ws_position, ws_position + ws_direction, up_for(ws_direction));
    // glam's perspective with near and far swapped is the reversed-Z projection.
    let clip_from_light = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, far, near);
    let faces = vec![Face { clip_from_world: clip_from_light * light_from_world }];
    LightProjection::around_point(faces, Layout::Single, ws_position, far)
}

/// The six axes of a cube map, in the order the shader's face selection uses: +X −X +Y −Y +Z −Z.
const CUBE_AXES: [Vec3; 6] = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];

/// Point light: six 90° perspective faces (each `margin` texels wider, so kernels at a face's
/// edge stay inside it) over the depth range of `bounds`.
pub fn cube(ws_position: Vec3, bounds: &Bounds, size: u32, margin: f32) -> LightProjection {
    let (near, far) = depth_range(ws_position, bounds);
    let tan_half = widened_tan(1.0, margin, size);
    let clip_from_light = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, far, near);
    let faces = CUBE_AXES
        .iter()
        .map(|&axis| Face { clip_from_world: clip_from_light * Mat4::look_at_rh(ws_position, ws_position + axis, up_for(axis)) })
        .collect();
    LightProjection::around_point(faces, Layout::Cube, ws_position, far)
}

/// The paraboloid faces' light-space axes (x, y, z) in world space, z the face's axis: +Y
/// then −Y, both right-handed. ±Y because lights mostly hang above what they light: the
/// lower hemisphere then holds the whole ground without a seam, and the rim, where the two
/// faces meet and a texel spans half the angle it does at the pole, lies on the light's
/// horizontal plane, where the built-in scenes have no lit receivers (a ceiling there faces
/// away from a downward area light).
const PARABOLOID_AXES: [[Vec3; 3]; 2] = [[Vec3::X, Vec3::NEG_Z, Vec3::Y], [Vec3::X, Vec3::Z, Vec3::NEG_Y]];

/// The smallest paraboloid scale (the widest margin): at 0.75 every direction more than 135°
/// from a face's axis still lands outside the face (tan(67.5°) · 0.75 > √2), which is where the
/// caster shader stops drawing.
const MIN_PARABOLOID_SCALE: f32 = 0.75;

/// The face's clip-space (x, y) of a light-space point `ls` (the face's axis +z): the
/// paraboloid (Brabec et al. 02) maps direction d̂ to d̂.xy / (1 + d̂.z), the stereographic
/// projection, so the hemisphere fills the unit disk; `scale` shrinks it inside the face.
/// The shaders' mapping (paraboloid.wgsl), here for the tests.
#[cfg(test)]
pub fn paraboloid_from_light(ls: Vec3, scale: f32) -> glam::Vec2 {
    let d = ls.normalize();
    d.truncate() / (1.0 + d.z) * scale
}

/// The unit light-space direction at a face's clip-space (x, y): the inverse of
/// `paraboloid_from_light`, (2a, 2b, 1 − r²) / (1 + r²) for (a, b) = xy / scale.
#[cfg(test)]
pub fn light_from_paraboloid(clip_xy: glam::Vec2, scale: f32) -> Vec3 {
    let a = clip_xy / scale;
    let r2 = a.length_squared();
    (2.0 * a).extend(1.0 - r2) / (1.0 + r2)
}

/// Point light as two paraboloid faces around ±Y (Brabec, Annen & Seidel 02) over the distance
/// range of `bounds`. The rim of each hemisphere sits `margin` texels inside the face's edge
/// (scale 1 / (1 + ε) = 1 − 2 · margin / size), and the texels between hold what lies just
/// past 90°, so kernels at the rim read real casters. Half the cube's resolution at the pole
/// (4 / (size · scale) radians a texel), the cube's at the rim; one third of its texels.
pub fn paraboloid(ws_position: Vec3, bounds: &Bounds, size: u32, margin: f32) -> LightProjection {
    let (_, far) = depth_range(ws_position, bounds);
    let scale = (1.0 - 2.0 * margin / size as f32).max(MIN_PARABOLOID_SCALE);
    let faces = PARABOLOID_AXES
        .iter()
        .map(|[x, y, z]| {
            let light_from_world_rotation = Mat4::from_cols(x.extend(0.0), y.extend(0.0), z.extend(0.0), Vec4::W).transpose();
            Face { clip_from_world: light_from_world_rotation * Mat4::from_translation(-ws_position) }
        })
        .collect();
    let mut projection = LightProjection::around_point(faces, Layout::Paraboloid, ws_position, far);
    projection.paraboloid_scale = scale;
    projection
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4Swizzles;

    /// Which cube face sees `ws_offset` (from the light): the major axis (the shader's rule).
    fn cube_face(ws_offset: Vec3) -> usize {
        let a = ws_offset.abs();
        if a.x >= a.y && a.x >= a.z {
            if ws_offset.x >= 0.0 { 0 } else { 1 }
        } else if a.y >= a.z {
            if ws_offset.y >= 0.0 { 2 } else { 3 }
        } else if ws_offset.z >= 0.0 {
            4
        } else {
            5
        }
    }
    
    /// Texture coordinates (u, v, reversed-Z depth) of a world-space point in `face`.
    fn to_texture(face: &Face, ws_point: Vec3) -> Vec3 {
        let q = texture_from_clip() * face.clip_from_world * ws_point.extend(1.0);
        q.xyz() / q.w
    }

    fn room() -> Bounds {
        Bounds { min: Vec3::new(-4.0, 0.0, -4.0), max: Vec3::new(4.0, 4.0, 4.0) }
    }

    #[test]
    fn bias_matrix_maps_ndc_corners_to_texture_corners() {
        let m = texture_from_clip();
        assert_eq!(m.transform_point3(Vec3::new(-1.0, 1.0, 0.25)), Vec3::new(0.0, 0.0, 0.25));
        assert_eq!(m.transform_point3(Vec3::new(1.0, -1.0, 1.0)), Vec3::new(1.0, 1.0, 1.0));
        assert_eq!(m.transform_point3(Vec3::ZERO), Vec3::new(0.5, 0.5, 0.0));
    }

    #[test]
    fn spot_axis_is_the_map_centre_and_depth_is_reversed() {
        let (pos, dir) = (Vec3::new(-2.5, 3.8, 2.5), Vec3::new(1.0, -1.2, -1.0).normalize());
        let p = spot(pos, dir, 0.5, &room(), 1024, 0.0);
        let near = to_texture(&p.faces[0], pos + dir * 0.5);
        let far = to_texture(&p.faces[0], pos + dir * 6.0);
        assert!((near.truncate() - glam::Vec2::splat(0.5)).length() < 1e-5 && (far.truncate() - glam::Vec2::splat(0.5)).length() < 1e-5);
        assert!(near.z > far.z && far.z > 0.0 && near.z < 1.0, "reversed-Z: {near} {far}");
        // A point on the cone's rim lands at the map's edge.
        let side = dir.cross(Vec3::Y).normalize();
        let rim = to_texture(&p.faces[0], pos + 3.0 * (dir + side * 0.5f32.tan()));
        assert!((rim.x - 0.5).abs().max((rim.y - 0.5).abs()) > 0.499, "{rim}");
    }

    #[test]
    fn every_direction_falls_inside_its_cube_face() {
        let pos = Vec3::new(3.0, 2.0, 1.0);
        let p = cube(pos, &room(), 512, 2.0);
        for i in 0..200 {
            let t = i as f32 * 0.7;
            let d = Vec3::new(t.sin() * (3.1 * t).cos(), (1.7 * t).cos(), (2.3 * t).sin() + 0.1);
            let uvz = to_texture(&p.faces[cube_face(d)], pos + d.normalize() * 2.0);
            assert!(uvz.x > 0.0 && uvz.x < 1.0 && uvz.y > 0.0 && uvz.y < 1.0 && uvz.z > 0.0 && uvz.z < 1.0, "{d} → {uvz}");
            // The margin: one texel's worth of room at every edge.
            assert!(uvz.x.min(uvz.y).min(1.0 - uvz.x).min(1.0 - uvz.y) > 1.0 / 512.0);
        }
    }

    /// The paraboloid face the shader picks for `ws_point`: the sign along face 0's axis.
    fn paraboloid_face(p: &LightProjection, ws_point: Vec3) -> usize {
        if p.faces[0].clip_from_world.transform_point3(ws_point).z >= 0.0 { 0 } else { 1 }
    }

    /// Texture coordinates (u, v, reversed linear depth) of `ws_point` in paraboloid `face`.
    fn paraboloid_texture(p: &LightProjection, face: usize, ws_point: Vec3) -> Vec3 {
        let ls = p.faces[face].clip_from_world.transform_point3(ws_point);
        let xy = paraboloid_from_light(ls, p.paraboloid_scale);
        Vec3::new(0.5 + 0.5 * xy.x, 0.5 - 0.5 * xy.y, 1.0 - ls.length() / p.far)
    }

    #[test]
    fn every_direction_falls_inside_its_paraboloid_face_with_the_margin() {
        let (pos, size, margin) = (Vec3::new(3.0, 2.0, 1.0), 512, 2.0);
        let p = paraboloid(pos, &room(), size, margin);
        assert_eq!((p.faces.len(), p.layout), (2, Layout::Paraboloid));
        for i in 0..400 {
            let t = i as f32 * 0.7;
            // Every tenth direction exactly on the rim, where the faces meet.
            let y = if i % 10 == 0 { 0.0 } else { (1.7 * t).cos() };
            let d = Vec3::new(t.sin() * (3.1 * t).cos(), y, (2.3 * t).sin() + 0.1).normalize();
            let ws = pos + d * 2.0;
            let face = paraboloid_face(&p, ws);
            let uvz = paraboloid_texture(&p, face, ws);
            let edge = uvz.x.min(uvz.y).min(1.0 - uvz.x).min(1.0 - uvz.y);
            assert!(edge >= margin / size as f32 - 1e-5, "{d} → face {face} {uvz}: within {} texels of the edge", edge * size as f32);
            assert!(uvz.z > 0.0 && uvz.z < 1.0 && (uvz.z - (1.0 - 2.0 / p.far)).abs() < 1e-5, "{d} → depth {}", uvz.z);
            // The other face sees it at or past its rim only.
            let other = paraboloid_texture(&p, 1 - face, ws);
            let r = (other.truncate() - glam::Vec2::splat(0.5)).length() * 2.0;
            assert!(r >= p.paraboloid_scale - 1e-5, "{d}: face {} holds it at radius {r}", 1 - face);
        }
    }

    #[test]
    fn paraboloid_rims_agree_and_the_mapping_inverts() {
        let pos = Vec3::new(-1.0, 3.0, 0.5);
        let p = paraboloid(pos, &room(), 1024, 3.0);
        assert!((p.paraboloid_scale - (1.0 - 6.0 / 1024.0)).abs() < 1e-6);
        for k in 0..64 {
            let phi = k as f32 * std::f32::consts::TAU / 64.0;
            let rim = Vec3::new(phi.cos(), 0.0, phi.sin());
            let uv: Vec<glam::Vec2> = (0..2).map(|f| paraboloid_texture(&p, f, pos + rim).truncate()).collect();
            for (f, uv) in uv.iter().enumerate() {
                let xy = glam::Vec2::new(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y);
                assert!((xy.length() - p.paraboloid_scale).abs() < 1e-5, "face {f}: rim at radius {}", xy.length());
                // Both faces' texels on the rim look along the same world direction.
                let ls = light_from_paraboloid(xy, p.paraboloid_scale);
                let ws = p.faces[f].clip_from_world.inverse().transform_vector3(ls);
                assert!((ws - rim).length() < 1e-5, "face {f}: rim texel looks along {ws}, not {rim}");
            }
        }
        for i in 0..100 {
            let t = i as f32 * 1.3;
            let d = Vec3::new(t.cos(), (0.9 * t).sin(), (1.9 * t).sin()).normalize();
            let back = light_from_paraboloid(paraboloid_from_light(d, 0.9), 0.9);
            assert!((back - d).length() < 1e-4 || d.z < -0.99, "{d} → {back}");
        }
    }

    #[test]
    fn directional_depth_plane_runs_from_the_light_side_of_the_scene() {
        let sun = Vec3::new(-0.3, -1.0, 0.2).normalize();
        let o = LightProjection::directional(Vec::new(), Layout::Single, sun, &room(), [0.0; 4]);
        let depth = |p: Vec3| o.depth_plane.dot(p.extend(1.0));
        let along: Vec<f32> = corners(&room()).iter().map(|&c| depth(c)).collect();
        assert!(along.iter().all(|&d| d > -1e-4 && d < o.depth_extent + 1e-4), "{along:?}");
        assert!(along.iter().any(|d| d.abs() < 1e-4) && along.iter().any(|d| (d - o.depth_extent).abs() < 1e-4));
        // Metres along the light.
        let p = Vec3::new(0.0, 3.0, 0.0);
        assert!((depth(p + 2.0 * sun) - depth(p) - 2.0).abs() < 1e-5);
    }

    #[test]
    fn depth_range_contains_the_bounds() {
        let (near, far) = depth_range(Vec3::new(3.0, 6.0, 2.0), &room());
        assert!(near > 0.0 && near <= 2.0 + 1e-4 && far >= Vec3::new(7.0, 6.0, 6.0).length(), "{near} {far}");
    }
}
