//! Radiosity (issue 16), in progress: the scene meshed into elements and solved by
//! progressive refinement (Cohen, Chen, Wallace & Greenberg 88) with ray-cast point-to-element
//! form factors through penumbra-trace (Wallace, Elmquist & Haines 89). Not yet a registered
//! technique: the display, S_l per light, the hemicube and adaptive subdivision come next.
//!
//! Light enters as the elements' own emission (an area light is its emissive mesh) and, for
//! punctual lights, as the direct light each element reflects, estimated by the reference's
//! own light estimator at its centre; both are the first unshot radiance. Each step shoots the
//! element with the most unshot power: every other element j receives
//! ΔL_j = ρ_j ⊙ ΔL_i · F(dA_j → A_i) · V(j, i), the Lambertian radiance that the irradiance
//! π ΔL_i F_ji reflects.

use glam::{DVec3, Vec3};
use penumbra_scene::Scene;
use penumbra_trace::form_factor::{Element, point_to_element};
use penumbra_trace::{PrimRef, ReferenceScene, ReferenceSettings, ShadingPoint};
use rayon::prelude::*;

/// The scene as elements: each a triangle no larger than the asked area, with what the solver
/// needs of its surface.
pub struct Elements {
    pub elements: Vec<Element>,
    pub triangles: Vec<[DVec3; 3]>,
    /// The scene triangle each element lies on.
    pub owner: Vec<PrimRef>,
    pub albedo: Vec<Vec3>,
    pub emission: Vec<Vec3>,
}

/// Splits every triangle of `scene` at its edges' midpoints until each piece is at most
/// `element_area` (or `max_elements` would be exceeded: then no further).
pub fn mesh(scene: &Scene, element_area: f64, max_elements: usize) -> Elements {
    let mut out = Elements { elements: Vec::new(), triangles: Vec::new(), owner: Vec::new(), albedo: Vec::new(), emission: Vec::new() };
    let area = |t: &[DVec3; 3]| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
    let triangles: usize = scene.meshes.iter().map(|m| m.triangles.len()).sum();
    // The splits each triangle can afford: 4^k pieces within its share of max_elements.
    let budget = (max_elements / triangles.max(1)).max(1);
    let most_levels = (budget as f64).log(4.0).floor() as u32;
    for (m, mesh) in scene.meshes.iter().enumerate() {
        let material = &scene.materials[mesh.material];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let v = tri.map(|i| mesh.ws_positions[i as usize].as_dvec3());
            let levels = if area(&v) > element_area { ((area(&v) / element_area).log(4.0).ceil() as u32).min(most_levels) } else { 0 };
            let mut pieces = vec![v];
            for _ in 0..levels {
                pieces = pieces
                    .into_iter()
                    .flat_map(|[a, b, c]| {
                        let (ab, bc, ca) = ((a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0);
                        [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
                    })
                    .collect();
            }
            for p in pieces {
                let normal = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                out.elements.push(Element { ws_center: (p[0] + p[1] + p[2]) / 3.0, ws_normal: normal, area: area(&p) });
                out.triangles.push(p);
                out.owner.push(PrimRef { mesh: m as u32, triangle: t as u32 });
                out.albedo.push(material.base_color);
                out.emission.push(material.emission);
            }
        }
    }
    out
}

/// A converged (or stopped) solution: each element's outgoing radiance, direct plus indirect.
pub struct Solution {
    pub radiance: Vec<Vec3>,
    pub shots: usize,
    /// Unshot power over the initial power when the solver stopped.
    pub unshot: f64,
}

fn power(radiance: Vec3, area: f64) -> f64 {
    (radiance.x + radiance.y + radiance.z) as f64 * area
}

/// Progressive refinement until the unshot power is below `tolerance` of the initial power or
/// `max_shots` elements have shot.
pub fn solve(reference: &ReferenceScene<'_>, elements: &Elements, settings: &ReferenceSettings, tolerance: f64, max_shots: usize) -> Solution {
    let scene = reference.scene;
    let n = elements.elements.len();
    // The first unshot radiance: emission, and the direct light of the punctual lights.
    let mut radiance: Vec<Vec3> = (0..n)
        .into_par_iter()
        .map(|j| {
            let e = &elements.elements[j];
            let point = ShadingPoint::at(e.ws_center.as_vec3(), e.ws_normal.as_vec3());
            let direct: Vec3 = (scene.lights.iter().enumerate())
                .filter(|(_, l)| l.is_punctual())
                .map(|(l, _)| reference.estimate_light(l, &point, j as u64, 0, settings).irradiance)
                .sum();
            elements.emission[j] + elements.albedo[j] * direct / std::f32::consts::PI
        })
        .collect();
    let mut unshot = radiance.clone();
    let initial: f64 = (0..n).map(|j| power(unshot[j], elements.elements[j].area)).sum();
    let offset = reference.offset();
    let mut shots = 0;
    while shots < max_shots {
        let Some((i, most)) = (0..n).map(|j| (j, power(unshot[j], elements.elements[j].area))).max_by(|a, b| a.1.total_cmp(&b.1)) else { break };
        let total: f64 = (0..n).map(|j| power(unshot[j], elements.elements[j].area)).sum();
        if initial <= 0.0 || total <= tolerance * initial || most <= 0.0 {
            break;
        }
        let (source, shot) = (elements.elements[i], unshot[i]);
        unshot[i] = Vec3::ZERO;
        let received: Vec<(usize, Vec3)> = (0..n)
            .into_par_iter()
            .filter(|&j| j != i && elements.albedo[j] != Vec3::ZERO)
            .filter_map(|j| {
                let e = &elements.elements[j];
                let f = point_to_element(e.ws_center, e.ws_normal, &source);
                if f <= 0.0 {
                    return None;
                }
                let origin = offset.origin(e.ws_center.as_vec3(), e.ws_normal.as_vec3());
                let blocked = offset.segment(origin, source.ws_center.as_vec3()).is_some_and(|(d, t_max)| reference.bvh.occluded(origin, d, t_max));
                (!blocked).then(|| (j, elements.albedo[j] * shot * f as f32))
            })
            .collect();
        for (j, delta) in received {
            radiance[j] += delta;
            unshot[j] += delta;
        }
        shots += 1;
    }
    let left: f64 = (0..n).map(|j| power(unshot[j], elements.elements[j].area)).sum();
    Solution { radiance, shots, unshot: if initial > 0.0 { left / initial } else { 0.0 } }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;
    use penumbra_scene::{AreaLight, AreaShape, Light, LightKind, Material, shapes};

    /// A 2 m box, walls facing inward, every wall emitting 1 and reflecting `albedo`.
    fn glowing_box(albedo: f32) -> Scene {
        let mut mesh = shapes::cuboid(glam::Vec3::ZERO, glam::Vec3::ONE, Quat::IDENTITY).into_mesh("box", 0);
        mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        mesh.ws_normals.iter_mut().for_each(|n| *n = -*n);
        let mut scene = Scene { name: "glowing box".into(), ..Default::default() };
        scene.materials.push(Material { name: "wall".into(), base_color: Vec3::splat(albedo), emission: Vec3::ONE, double_sided: false });
        scene.meshes.push(mesh);
        scene.lights.push(Light { name: "walls".into(), kind: LightKind::Area(AreaLight { shape: AreaShape::Mesh, radiance: Vec3::ONE, two_sided: false, mesh: 0 }) });
        scene
    }

    #[test]
    fn meshing_keeps_the_area_and_bounds_the_elements() {
        let scene = glowing_box(0.5);
        let elements = mesh(&scene, 0.05, 100_000);
        let total: f64 = elements.elements.iter().map(|e| e.area).sum();
        assert!((total - 24.0).abs() < 1e-9, "{total}");
        assert!(elements.elements.iter().all(|e| e.area <= 0.05 + 1e-12));
        assert!(mesh(&scene, 1e-6, 1000).elements.len() <= 1000);
    }

    #[test]
    fn a_glowing_box_converges_to_the_geometric_series() {
        // The sampled form factors of a face's edge-sharing neighbours sum a little under their
        // closed forms (form_factor's tests), a leak the series amplifies by 1 / (1 − ρ): at
        // 0.05 m² elements −0.63 % for ρ = 0.3, −1.43 % for 0.5 (and −5.3 % for 0.8, −3.0 % at
        // 0.02 m²: what adaptive subdivision near edges is for, next).
        for (albedo, bound) in [(0.3f32, 0.01), (0.5, 0.02)] {
            let scene = glowing_box(albedo);
            let reference = ReferenceScene::new(&scene).unwrap();
            let elements = mesh(&scene, 0.05, 100_000);
            let solution = solve(&reference, &elements, &ReferenceSettings { light_samples: 16, seed: 0 }, 1e-4, 100_000);
            let area: f64 = elements.elements.iter().map(|e| e.area).sum();
            let mean = (0..elements.elements.len()).map(|j| solution.radiance[j].x as f64 * elements.elements[j].area).sum::<f64>() / area;
            let expected = 1.0 / (1.0 - albedo as f64);
            eprintln!("ρ = {albedo}: mean radiance {mean:.4} against {expected:.4} after {} shots (unshot {:.1e})", solution.shots, solution.unshot);
            assert!(solution.unshot <= 1e-4);
            assert!((mean / expected - 1.0).abs() < bound, "ρ = {albedo}: {mean} against {expected}");
        }
    }
}
