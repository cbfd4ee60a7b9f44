//! Lights written on a command line (`--light point:0,3,0:40`) and the default light a scene
//! without any gets, as glTF viewers give one.
//!
//! - `point:X,Y,Z:I`: a point light at (X, Y, Z) of radiant intensity I [W/sr];
//! - `sun:DX,DY,DZ:E`: a directional light travelling along (DX, DY, DZ) (`sun:0,-1,0:3` shines
//!   straight down) with irradiance E [W/m²] on a surface facing it;
//! - `spot:X,Y,Z:DX,DY,DZ:I[:INNER,OUTER]`: a spot light at (X, Y, Z) pointing along
//!   (DX, DY, DZ), with glTF's smooth cone between the half-angles INNER and OUTER in degrees
//!   (glTF's defaults: 0° and 45°).
//!
//! I and E are one number (white) or R,G,B.

use crate::model::{Camera, Light, LightKind};
use glam::Vec3;

/// The irradiance of the default light: a unit-albedo surface facing it has radiance 0.8
/// (ρ/π · E), a light grey at `--exposure 1`, and tilted ones stay below white.
pub const DEFAULT_IRRADIANCE: f32 = 0.8 * std::f32::consts::PI;

fn numbers(text: &str, what: &str) -> Result<Vec<f32>, String> {
    text.split(',')
        .map(|x| {
            let x = x.trim();
            x.parse::<f32>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("{what}: '{x}' is not a finite number"))
        })
        .collect()
}

fn vector(text: &str, what: &str) -> Result<Vec3, String> {
    match numbers(text, what)?[..] {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("{what}: expected X,Y,Z, got '{text}'")),
    }
}

fn direction(text: &str, what: &str) -> Result<Vec3, String> {
    vector(text, what)?.try_normalize().ok_or_else(|| format!("{what}: the direction ({text}) has no length"))
}

/// One number (white) or R,G,B; positive.
fn power(text: &str, what: &str) -> Result<Vec3, String> {
    let value = match numbers(text, what)?[..] {
        [v] => Vec3::splat(v),
        [r, g, b] => Vec3::new(r, g, b),
        _ => return Err(format!("{what}: expected one number or R,G,B, got '{text}'")),
    };
    if value.min_element() < 0.0 || value.max_element() <= 0.0 {
        return Err(format!("{what}: {text} must be positive (a light of no power lights nothing)"));
    }
    Ok(value)
}

/// Parses one `--light` value (see the module docs); the error says what is wrong and what
/// was expected.
pub fn parse(spec: &str) -> Result<LightKind, String> {
    let fields: Vec<&str> = spec.split(':').collect();
    let usage = "expected point:X,Y,Z:INTENSITY, sun:DX,DY,DZ:IRRADIANCE or spot:X,Y,Z:DX,DY,DZ:INTENSITY[:INNER,OUTER]";
    match fields[..] {
        ["point", position, intensity] => Ok(LightKind::Point {
            ws_position: vector(position, "the point light's position")?,
            intensity: power(intensity, "the point light's intensity")?,
        }),
        ["sun", travel, irradiance] => Ok(LightKind::Directional {
            ws_direction: direction(travel, "the sun's direction")?,
            irradiance: power(irradiance, "the sun's irradiance")?,
        }),
        ["spot", position, axis, intensity] | ["spot", position, axis, intensity, _] => {
            let (inner, outer) = match fields.get(4) {
                Some(cone) => match numbers(cone, "the spot's cone")?[..] {
                    [inner, outer] => (inner, outer),
                    _ => return Err(format!("the spot's cone: expected INNER,OUTER in degrees, got '{cone}'")),
                },
                None => (0.0, 45.0),
            };
            if !(0.0 <= inner && inner < outer && outer <= 90.0) {
                return Err(format!("the spot's cone: need 0 ≤ inner < outer ≤ 90 degrees, got {inner}, {outer}"));
            }
            Ok(LightKind::Spot {
                ws_position: vector(position, "the spot's position")?,
                ws_direction: direction(axis, "the spot's direction")?,
                intensity: power(intensity, "the spot's intensity")?,
                inner_cone: inner.to_radians(),
                outer_cone: outer.to_radians(),
            })
        }
        [kind, ..] if !["point", "sun", "spot"].contains(&kind) => Err(format!("unknown light kind '{kind}'; {usage}")),
        _ => Err(format!("'{spec}' has the wrong number of ':' fields; {usage}")),
    }
}

/// A sun for a scene without lights: from above and behind the camera (so what the camera
/// sees is lit, with shadows falling away from it), a little to its right, of
/// [`DEFAULT_IRRADIANCE`].
pub fn default_light(camera: &Camera) -> Light {
    let forward = camera.world_from_camera.transform_vector3(-Vec3::Z).normalize_or(-Vec3::Z);
    let right = forward.cross(Vec3::Y).try_normalize().unwrap_or(Vec3::X);
    let toward_light = (Vec3::Y - 0.8 * forward + 0.4 * right).normalize();
    Light { name: "default sun".into(), kind: LightKind::Directional { ws_direction: -toward_light, irradiance: Vec3::splat(DEFAULT_IRRADIANCE) } }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_parses_and_bad_specs_say_why() {
        assert_eq!(parse("point:1,2,3:40").unwrap(), LightKind::Point { ws_position: Vec3::new(1.0, 2.0, 3.0), intensity: Vec3::splat(40.0) });
        let LightKind::Directional { ws_direction, irradiance } = parse("sun:0,-2,0:1,2,3").unwrap() else { panic!() };
        assert_eq!((ws_direction, irradiance), (-Vec3::Y, Vec3::new(1.0, 2.0, 3.0)));
        let LightKind::Spot { inner_cone, outer_cone, .. } = parse("spot:0,4,0:0,-1,0:100:10,30").unwrap() else { panic!() };
        assert!((inner_cone - 10f32.to_radians()).abs() < 1e-6 && (outer_cone - 30f32.to_radians()).abs() < 1e-6);
        let LightKind::Spot { outer_cone, .. } = parse("spot:0,4,0:0,-1,0:100").unwrap() else { panic!() };
        assert!((outer_cone - 45f32.to_radians()).abs() < 1e-6);
        for (spec, says) in [
            ("lamp:0,0,0:1", "unknown light kind 'lamp'"),
            ("point:0,0:1", "expected X,Y,Z"),
            ("point:0,0,0:0", "must be positive"),
            ("point:0,0,0:-5", "must be positive"),
            ("sun:0,0,0:3", "has no length"),
            ("sun:0,-1,0:nan", "not a finite number"),
            ("spot:0,1,0:0,-1,0:5:40,30", "inner < outer"),
            ("point:1,2,3", "wrong number"),
        ] {
            let e = parse(spec).unwrap_err();
            assert!(e.contains(says), "{spec}: {e}");
        }
    }

    #[test]
    fn the_default_light_comes_from_above_and_behind_the_camera() {
        let camera = Camera::look_at("c", Vec3::new(0.0, 2.0, 10.0), Vec3::ZERO, Vec3::Y, crate::model::Projection::Perspective { yfov: 1.0, aspect: None, znear: 0.1, zfar: None });
        let LightKind::Directional { ws_direction, .. } = default_light(&camera).kind else { panic!() };
        let forward = (Vec3::ZERO - Vec3::new(0.0, 2.0, 10.0)).normalize();
        assert!(ws_direction.y < -0.5, "from above: {ws_direction}");
        assert!(ws_direction.dot(forward) > 0.3, "travelling the way the camera looks: {ws_direction}");
    }
}
