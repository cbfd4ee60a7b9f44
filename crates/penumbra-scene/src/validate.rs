//! Checks a scene before anything renders it, and repairs what can be repaired without
//! guessing: degenerate triangles are dropped (with a warning), unused vertices removed,
//! normals renormalized or recomputed, light directions normalized. Everything else that is
//! wrong is a [`SceneError::Invalid`] naming the element.

use glam::Vec3;

use crate::model::{AreaShape, Camera, Light, LightKind, Material, Mesh, Projection, Scene};
use crate::shapes::{face_normal, smooth_normals, surface_area};
use crate::{Result, SceneError};

/// A triangle is degenerate when twice its area is below this fraction of its mesh's squared
/// bounding-box diagonal: about a 10 µm sliver on a 1 m mesh, well above f32 cross-product noise
/// for collinear corners yet far below any real feature.
pub const DEGENERATE_AREA_FRACTION: f32 = 1e-10;
/// A normal shorter than this is treated as missing.
const ZERO_NORMAL_LENGTH: f32 = 1e-6;
/// Rect light axes whose sine of the angle between them is below this are parallel.
const PARALLEL_SINE: f32 = 1e-6;

/// Validates and repairs `scene` (see the module docs); returns it or the first error found.
pub fn validate(mut scene: Scene) -> Result<Scene> {
    if scene.meshes.is_empty() {
        // An empty scene would render a black image that looks like a result.
        return Err(invalid("the scene has no meshes with triangles: there is nothing to render".to_string()));
    }
    for (i, image) in scene.images.iter().enumerate() {
        let texels = 4 * u64::from(image.width) * u64::from(image.height);
        if texels == 0 || image.rgba8.len() as u64 != texels {
            let what = label("image", i, &image.name);
            return Err(invalid(format!("{what} is {} × {} but holds {} bytes of texels.", image.width, image.height, image.rgba8.len())));
        }
    }
    for (i, material) in scene.materials.iter().enumerate() {
        validate_material(&label("material", i, &material.name), material, scene.images.len())?;
    }
    let material_count = scene.materials.len();
    for (i, mesh) in scene.meshes.iter_mut().enumerate() {
        validate_mesh(&label("mesh", i, &mesh.name), mesh, material_count)?;
    }
    drop_textures_without_coordinates(&mut scene);
    for (i, light) in scene.lights.iter_mut().enumerate() {
        validate_light(&label("light", i, &light.name), light, &scene.meshes)?;
    }
    for (i, camera) in scene.cameras.iter().enumerate() {
        validate_camera(&label("camera", i, &camera.name), camera)?;
    }
    check_color("the scene", "ambient radiance", scene.ambient)?;
    Ok(scene)
}

/// `mesh 3 ('floor')`, or `mesh 3` for an unnamed element.
fn label(kind: &str, index: usize, name: &str) -> String {
    if name.is_empty() { format!("{kind} {index}") } else { format!("{kind} {index} ('{name}')") }
}

fn invalid(message: String) -> SceneError {
    SceneError::Invalid(message)
}

fn check_color(what: &str, quantity: &str, value: Vec3) -> Result<()> {
    if value.is_finite() && value.min_element() >= 0.0 {
        Ok(())
    } else {
        Err(invalid(format!("{what} has {quantity} {value}; it must be finite and non-negative.")))
    }
}

fn check_point(what: &str, quantity: &str, value: Vec3) -> Result<()> {
    if value.is_finite() { Ok(()) } else { Err(invalid(format!("{what} has a non-finite {quantity} {value}."))) }
}

/// A finite, non-zero direction, normalized.
fn unit_direction(what: &str, quantity: &str, value: Vec3) -> Result<Vec3> {
    match value.try_normalize() {
        Some(unit) => Ok(unit),
        None => Err(invalid(format!("{what} has {quantity} {value}; it must be finite and non-zero."))),
    }
}

fn validate_material(what: &str, material: &Material, image_count: usize) -> Result<()> {
    check_color(what, "base color", material.base_color)?;
    check_color(what, "emission", material.emission)?;
    if material.base_color.max_element() > 1.0 {
        log::warn!("{what} has base color {} above 1: it reflects more light than it receives.", material.base_color);
    }
    if !(0.0..=1.0).contains(&material.alpha) {
        return Err(invalid(format!("{what} has alpha {}; it must be in [0, 1].", material.alpha)));
    }
    if !(material.alpha_cutoff.is_finite() && material.alpha_cutoff >= 0.0) {
        return Err(invalid(format!("{what} has alpha cutoff {}; it must be finite and non-negative.", material.alpha_cutoff)));
    }
    if let Some(texture) = &material.base_color_texture {
        if texture.image >= image_count {
            return Err(invalid(format!("{what}: its base color texture names image {} but the scene has {image_count}.", texture.image)));
        }
        if texture.tex_coord > 1 {
            return Err(invalid(format!("{what}: its base color texture reads TEXCOORD_{}; penumbra reads sets 0 and 1.", texture.tex_coord)));
        }
        if !texture.transform.is_finite() {
            return Err(invalid(format!("{what}: its texture transform is not finite.")));
        }
    }
    Ok(())
}

/// A mesh whose material's texture reads a coordinate set the mesh lacks gets a copy of the
/// material without the texture (the factors alone), with a warning: a lookup at (0, 0) for
/// every point would be a wrong image, not a missing one.
fn drop_textures_without_coordinates(scene: &mut Scene) {
    let mut untextured: Vec<Option<usize>> = vec![None; scene.materials.len()];
    for (i, mesh) in scene.meshes.iter_mut().enumerate() {
        let material = &scene.materials[mesh.material];
        let Some(texture) = &material.base_color_texture else { continue };
        let has = if texture.tex_coord == 0 { mesh.uvs.is_some() } else { mesh.lightmap_uvs.is_some() };
        if has {
            continue;
        }
        log::warn!(
            "{} has no TEXCOORD_{} for the texture of material '{}'; it uses the material's factors alone.",
            label("mesh", i, &mesh.name),
            texture.tex_coord,
            material.name
        );
        let copy = match untextured[mesh.material] {
            Some(copy) => copy,
            None => {
                let plain = Material { name: format!("{} (untextured)", material.name), base_color_texture: None, ..material.clone() };
                scene.materials.push(plain);
                untextured[mesh.material] = Some(scene.materials.len() - 1);
                scene.materials.len() - 1
            }
        };
        mesh.material = copy;
    }
}

fn validate_mesh(what: &str, mesh: &mut Mesh, material_count: usize) -> Result<()> {
    let vertex_count = mesh.ws_positions.len();
    if mesh.material >= material_count {
        return Err(invalid(format!(
            "{what} uses material {} but the scene has {material_count} materials.",
            mesh.material
        )));
    }
    if let Some(i) = mesh.ws_positions.iter().position(|p| !p.is_finite()) {
        return Err(invalid(format!("{what}: vertex {i} has a non-finite position {}.", mesh.ws_positions[i])));
    }
    if !mesh.ws_normals.is_empty() && mesh.ws_normals.len() != vertex_count {
        return Err(invalid(format!("{what} has {} normals for {vertex_count} vertices.", mesh.ws_normals.len())));
    }
    if let Some(i) = mesh.ws_normals.iter().position(|n| !n.is_finite()) {
        return Err(invalid(format!("{what}: vertex {i} has a non-finite normal {}.", mesh.ws_normals[i])));
    }
    for (uvs, which) in [(&mesh.uvs, "texture"), (&mesh.lightmap_uvs, "light-map")] {
        if let Some(uvs) = uvs {
            if uvs.len() != vertex_count {
                return Err(invalid(format!("{what} has {} {which} coordinates for {vertex_count} vertices.", uvs.len())));
            }
            if let Some(i) = uvs.iter().position(|uv| !uv.is_finite()) {
                return Err(invalid(format!("{what}: vertex {i} has non-finite {which} coordinates {}.", uvs[i])));
            }
        }
    }
    if let Some((t, tri)) =
        mesh.triangles.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i as usize >= vertex_count))
    {
        return Err(invalid(format!(
            "{what}: triangle {t} has indices ({}, {}, {}) but the mesh has {vertex_count} vertices.",
            tri[0],
            tri[1],
            tri[2]
        )));
    }
    drop_degenerate_triangles(what, mesh);
    if mesh.triangles.is_empty() {
        return Err(invalid(format!("{what} has no (non-degenerate) triangles.")));
    }
    remove_unused_vertices(mesh);
    repair_normals(mesh);
    Ok(())
}

/// Drops triangles that repeat a vertex or have (next to) no area relative to the mesh size.
fn drop_degenerate_triangles(what: &str, mesh: &mut Mesh) {
    let mut bounds = crate::model::Bounds::EMPTY;
    mesh.ws_positions.iter().for_each(|&p| bounds.grow(p));
    let min_double_area = DEGENERATE_AREA_FRACTION * bounds.extent().length_squared();
    let before = mesh.triangles.len();
    let positions = &mesh.ws_positions;
    mesh.triangles.retain(|&[a, b, c]| {
        let distinct = a != b && b != c && a != c;
        let n = face_normal(positions[a as usize], positions[b as usize], positions[c as usize]);
        distinct && n.length() > min_double_area
    });
    let dropped = before - mesh.triangles.len();
    if dropped > 0 {
        log::warn!(
            "{what}: dropped {dropped} of {before} triangles that are degenerate (repeated vertex or zero area)."
        );
    }
}

/// Keeps only the vertices some triangle uses (in their order), so every vertex has a face to
/// take a normal from.
fn remove_unused_vertices(mesh: &mut Mesh) {
    let mut used = vec![false; mesh.ws_positions.len()];
    mesh.triangles.iter().flatten().for_each(|&i| used[i as usize] = true);
    if used.iter().all(|&u| u) {
        return;
    }
    let mut new_index = vec![u32::MAX; used.len()];
    for (next, (i, _)) in used.iter().enumerate().filter(|(_, u)| **u).enumerate() {
        new_index[i] = next as u32;
    }
    retain_flagged(&mut mesh.ws_positions, &used);
    if !mesh.ws_normals.is_empty() {
        retain_flagged(&mut mesh.ws_normals, &used);
    }
    if let Some(uvs) = &mut mesh.uvs {
        retain_flagged(uvs, &used);
    }
    if let Some(uvs) = &mut mesh.lightmap_uvs {
        retain_flagged(uvs, &used);
    }
    mesh.triangles.iter_mut().flatten().for_each(|i| *i = new_index[*i as usize]);
}

/// Keeps `values[i]` where `keep[i]` (`retain` visits the elements in order, once each).
fn retain_flagged<T>(values: &mut Vec<T>, keep: &[bool]) {
    let mut flags = keep.iter();
    values.retain(|_| flags.next().copied().unwrap_or(false));
}

/// Normalizes the normals; missing or zero ones become the area-weighted mean of the adjacent
/// faces' normals, or the first adjacent face's normal where those cancel out.
fn repair_normals(mesh: &mut Mesh) {
    if mesh.ws_normals.is_empty() {
        mesh.ws_normals = vec![Vec3::ZERO; mesh.ws_positions.len()];
    }
    if mesh.ws_normals.iter().all(|n| n.length() >= ZERO_NORMAL_LENGTH) {
        mesh.ws_normals.iter_mut().for_each(|n| *n = n.normalize());
        return;
    }
    let smooth = smooth_normals(&mesh.ws_positions, &mesh.triangles);
    let mut first_face = vec![Vec3::ZERO; mesh.ws_positions.len()];
    for t in mesh.triangles.iter().rev() {
        let [a, b, c] = t.map(|i| mesh.ws_positions[i as usize]);
        let n = face_normal(a, b, c).normalize();
        t.iter().for_each(|&i| first_face[i as usize] = n);
    }
    for (i, n) in mesh.ws_normals.iter_mut().enumerate() {
        *n = if n.length() >= ZERO_NORMAL_LENGTH {
            n.normalize()
        } else if smooth[i] != Vec3::ZERO {
            smooth[i]
        } else {
            first_face[i]
        };
    }
}

fn validate_light(what: &str, light: &mut Light, meshes: &[Mesh]) -> Result<()> {
    match &mut light.kind {
        LightKind::Directional { ws_direction, irradiance } => {
            check_color(what, "irradiance", *irradiance)?;
            *ws_direction = unit_direction(what, "direction", *ws_direction)?;
        }
        LightKind::Point { ws_position, intensity } => {
            check_color(what, "intensity", *intensity)?;
            check_point(what, "position", *ws_position)?;
        }
        LightKind::Spot { ws_position, ws_direction, intensity, inner_cone, outer_cone } => {
            check_color(what, "intensity", *intensity)?;
            check_point(what, "position", *ws_position)?;
            *ws_direction = unit_direction(what, "direction", *ws_direction)?;
            let cones_ok = 0.0 <= *inner_cone
                && inner_cone <= outer_cone
                && *outer_cone > 0.0
                && *outer_cone <= std::f32::consts::FRAC_PI_2;
            if !cones_ok {
                return Err(invalid(format!(
                    "{what} has cone angles inner {inner_cone} and outer {outer_cone} rad; \
                     they must satisfy 0 <= inner <= outer and 0 < outer <= pi/2."
                )));
            }
        }
        LightKind::Area(area) => {
            check_color(what, "radiance", area.radiance)?;
            let Some(mesh) = meshes.get(area.mesh) else {
                return Err(invalid(format!(
                    "{what} refers to mesh {} but the scene has {} meshes.",
                    area.mesh,
                    meshes.len()
                )));
            };
            validate_area_shape(what, &mut area.shape, mesh)?;
        }
    }
    Ok(())
}

fn validate_area_shape(what: &str, shape: &mut AreaShape, mesh: &Mesh) -> Result<()> {
    let zero_area = |detail: String| invalid(format!("{what} has zero area: {detail}."));
    match shape {
        AreaShape::Rect { center, u_half, v_half } => {
            check_point(what, "center", *center)?;
            check_point(what, "u axis", *u_half)?;
            check_point(what, "v axis", *v_half)?;
            // Written so that NaN lengths fail too.
            let spans_area = u_half.cross(*v_half).length() > PARALLEL_SINE * u_half.length() * v_half.length();
            if !spans_area {
                return Err(zero_area(format!("its half axes {u_half} and {v_half} are zero or parallel")));
            }
        }
        AreaShape::Disk { center, normal, radius } => {
            check_point(what, "center", *center)?;
            *normal = unit_direction(what, "normal", *normal)?;
            if !(*radius > 0.0 && radius.is_finite()) {
                return Err(zero_area(format!("its radius {radius} must be positive and finite")));
            }
        }
        AreaShape::Sphere { center, radius } => {
            check_point(what, "center", *center)?;
            if !(*radius > 0.0 && radius.is_finite()) {
                return Err(zero_area(format!("its radius {radius} must be positive and finite")));
            }
        }
        AreaShape::Mesh => {
            let area = surface_area(&mesh.ws_positions, &mesh.triangles);
            if area.is_nan() || area <= 0.0 {
                return Err(zero_area(format!("its mesh '{}' has no area", mesh.name)));
            }
        }
    }
    Ok(())
}

fn validate_camera(what: &str, camera: &Camera) -> Result<()> {
    if !camera.world_from_camera.is_finite() {
        return Err(invalid(format!("{what} has a non-finite transform.")));
    }
    let problem = match camera.projection {
        Projection::Perspective { yfov, aspect, znear, zfar } => {
            if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                Some(format!("vertical field of view {yfov} rad is outside (0, pi)"))
            } else if let Some(a) = aspect.filter(|a| !(*a > 0.0 && a.is_finite())) {
                Some(format!("aspect ratio {a} must be positive and finite"))
            } else if !(znear > 0.0 && znear.is_finite()) {
                Some(format!("near plane {znear} must be positive and finite"))
            } else if let Some(f) = zfar.filter(|f| f.is_nan() || *f <= znear) {
                Some(format!("far plane {f} must be beyond the near plane {znear}"))
            } else {
                None
            }
        }
        Projection::Orthographic { xmag, ymag, znear, zfar } => {
            if !(xmag > 0.0 && ymag > 0.0 && xmag.is_finite() && ymag.is_finite()) {
                Some(format!("half extents xmag {xmag} and ymag {ymag} must be positive and finite"))
            } else if !(znear >= 0.0 && zfar > znear && zfar.is_finite()) {
                Some(format!("near {znear} and far {zfar} planes must satisfy 0 <= near < far < infinity"))
            } else {
                None
            }
        }
    };
    match problem {
        Some(problem) => Err(invalid(format!("{what}: its {problem}."))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::AreaLight;
    use glam::Mat4;

    fn triangle_scene() -> Scene {
        let mesh = Mesh {
            name: "tri".into(),
            ws_positions: vec![Vec3::ZERO, Vec3::X, Vec3::Z],
            ws_normals: vec![-Vec3::Y * 2.0; 3],
            uvs: None,
            lightmap_uvs: None,
            triangles: vec![[0, 2, 1]],
            material: 0,
        };
        let material =
            Material { name: "m".into(), base_color: Vec3::splat(0.5), emission: Vec3::ZERO, double_sided: false, ..Default::default() };
        Scene { name: "t".into(), meshes: vec![mesh], materials: vec![material], ..Default::default() }
    }

    fn error_of(scene: Scene) -> String {
        match validate(scene) {
            Err(SceneError::Invalid(message)) => message,
            other => panic!("expected an Invalid error, got {other:?}"),
        }
    }

    #[test]
    fn normals_are_renormalized_and_zero_normals_recomputed() {
        let mut scene = triangle_scene();
        scene.meshes[0].ws_normals[1] = Vec3::ZERO;
        let scene = validate(scene).unwrap();
        // Triangle (0, 2, 1) winds counter-clockwise seen from +Y.
        assert_eq!(scene.meshes[0].ws_normals, vec![-Vec3::Y, Vec3::Y, -Vec3::Y]);
    }

    #[test]
    fn unused_vertices_are_removed_and_indices_remapped() {
        let mut scene = triangle_scene();
        let mesh = &mut scene.meshes[0];
        mesh.ws_positions.insert(0, Vec3::splat(9.0));
        mesh.ws_normals.insert(0, Vec3::ZERO);
        mesh.triangles = vec![[1, 3, 2]];
        let mesh = &validate(scene).unwrap().meshes[0];
        assert_eq!(mesh.ws_positions, vec![Vec3::ZERO, Vec3::X, Vec3::Z]);
        assert_eq!(mesh.triangles, vec![[0, 2, 1]]);
    }

    #[test]
    fn material_index_out_of_range_is_an_error() {
        let mut scene = triangle_scene();
        scene.meshes[0].material = 3;
        assert!(error_of(scene).contains("mesh 0 ('tri') uses material 3"));
    }

    #[test]
    fn bad_light_parameters_are_errors_naming_the_light() {
        let spot = |inner: f32, outer: f32| LightKind::Spot {
            ws_position: Vec3::Y,
            ws_direction: -Vec3::Y,
            intensity: Vec3::ONE,
            inner_cone: inner,
            outer_cone: outer,
        };
        let area = |shape| LightKind::Area(AreaLight { shape, radiance: Vec3::ONE, two_sided: false, mesh: 0 });
        let rect = |u, v| area(AreaShape::Rect { center: Vec3::Y, u_half: u, v_half: v });
        let cases = [
            (spot(0.3, 0.2), "cone angles"),
            (spot(0.0, 0.0), "cone angles"),
            (spot(0.1, 2.0), "cone angles"),
            (LightKind::Directional { ws_direction: Vec3::ZERO, irradiance: Vec3::ONE }, "direction"),
            (LightKind::Point { ws_position: Vec3::NAN, intensity: Vec3::ONE }, "position"),
            (LightKind::Point { ws_position: Vec3::ZERO, intensity: Vec3::splat(f32::INFINITY) }, "intensity"),
            (rect(Vec3::X, Vec3::X * 2.0), "zero area"),
            (rect(Vec3::ZERO, Vec3::Z), "zero area"),
            (area(AreaShape::Disk { center: Vec3::Y, normal: Vec3::Y, radius: 0.0 }), "zero area"),
            (area(AreaShape::Sphere { center: Vec3::Y, radius: -1.0 }), "zero area"),
            (
                LightKind::Area(AreaLight { shape: AreaShape::Mesh, radiance: Vec3::ONE, two_sided: false, mesh: 4 }),
                "refers to mesh 4",
            ),
        ];
        for (kind, expected) in cases {
            let mut scene = triangle_scene();
            scene.lights.push(Light { name: "lamp".into(), kind: kind.clone() });
            let message = error_of(scene);
            assert!(message.starts_with("light 0 ('lamp')") && message.contains(expected), "{kind:?}: {message}");
        }
    }

    #[test]
    fn black_lights_are_legal_and_directions_are_normalized() {
        let mut scene = triangle_scene();
        scene.lights.push(Light {
            name: "sun".into(),
            kind: LightKind::Directional { ws_direction: Vec3::new(0.0, -3.0, 4.0), irradiance: Vec3::ZERO },
        });
        let scene = validate(scene).unwrap();
        let LightKind::Directional { ws_direction, .. } = scene.lights[0].kind else { unreachable!() };
        assert_eq!(ws_direction, Vec3::new(0.0, -0.6, 0.8));
    }

    #[test]
    fn bad_cameras_are_errors_naming_the_camera() {
        let perspective = |yfov, znear, zfar| Projection::Perspective { yfov, aspect: None, znear, zfar };
        let cases = [
            perspective(0.0, 0.1, None),
            perspective(3.2, 0.1, None),
            perspective(1.0, 0.0, None),
            perspective(1.0, 1.0, Some(0.5)),
            Projection::Orthographic { xmag: 0.0, ymag: 1.0, znear: 0.0, zfar: 1.0 },
            Projection::Orthographic { xmag: 1.0, ymag: 1.0, znear: 2.0, zfar: 1.0 },
        ];
        for projection in cases {
            let mut scene = triangle_scene();
            scene.cameras.push(Camera { name: "cam".into(), world_from_camera: Mat4::IDENTITY, projection });
            assert!(error_of(scene).starts_with("camera 0 ('cam')"), "{projection:?}");
        }
    }
}
