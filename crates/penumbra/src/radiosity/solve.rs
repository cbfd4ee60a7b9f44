//! The direct light at every vertex, and progressive refinement (Cohen, Chen, Wallace &
//! Greenberg 88) for the light the surfaces pass on.
//!
//! Quantities per vertex are *incident* radiance H = E / π (irradiance over π), so that the
//! outgoing radiance is ρ H wherever ρ is read (the vertex's material here, the G-buffer's
//! albedo when displayed). The lights enter once, as the direct term: each vertex's E_l by the
//! reference's own estimator (a point light's one ray, an area light's `light_samples`
//! stratified samples of the emitting surface: Wallace, Elmquist & Haines 89's sampled source),
//! which also gives S_l there. The light the surfaces reflect is the first unshot radiosity of
//! the patches; every step shoots the patch with the most unshot power P_i = |ΔB_i| A_i, and
//! every vertex v receives ΔH_v = ΔB_i · g_v(i), g_v(i) = F(dA_v → A_i) with visibility (from a
//! [`FormFactors`] source: ray-cast or hemicube). An element's unshot radiosity is ρ times its
//! corners' mean ΔH; a patch's, its elements' area-weighted mean.
//!
//! A light whose shape is its mesh (one-sided) is instead what radiosity calls an emitter: its
//! patches start with its radiance unshot and shoot it like any other, with exact form factors
//! at every distance (a vertex beside the emitter, where sampling its area misses the nearby
//! part that gives half its light, included). Its S_l is then the ratio of what those first
//! shots carried with visibility over the same unoccluded ([`point_to_polygon`] alone).

use super::mesh::RadiosityMesh;
use crate::cancel;
use crate::Error;
use glam::{DVec3, Vec3};
use penumbra_trace::form_factor::point_to_polygon;
use penumbra_scene::terminator::{Terminator, shadow_offset};
use penumbra_trace::{ReferenceScene, ReferenceSettings, ShadingPoint};
use rayon::prelude::*;
use std::sync::atomic::Ordering;

/// The lights' direct term at every vertex.
#[derive(Default)]
pub struct Direct {
    /// Σ_l E_l / π.
    pub incident: Vec<Vec3>,
    /// S_l per light, per vertex.
    pub visibility: Vec<Vec<f32>>,
}

/// For each scene mesh, the light it is when it is an emitting patch of a one-sided mesh light:
/// (light index, radiance).
pub fn emitters(scene: &penumbra_scene::Scene) -> Vec<Option<(usize, Vec3)>> {
    let mut out = vec![None; scene.meshes.len()];
    for (l, light) in scene.lights.iter().enumerate() {
        if let penumbra_scene::LightKind::Area(area) = &light.kind
            && area.shape == penumbra_scene::AreaShape::Mesh
            && !area.two_sided
        {
            out[area.mesh] = Some((l, area.radiance));
        }
    }
    out
}

/// Where a vertex's shadow rays start: its receiving point, or under `--terminator offset` that
/// point moved out to the curved surface its triangle's vertex normals describe (the frame's
/// rule, penumbra_scene::terminator), so that a coarse sphere's facets do not shadow their own
/// smooth side.
pub fn shadow_point(scene: &penumbra_scene::Scene, vertex: &super::mesh::Vertex, terminator: Terminator) -> Vec3 {
    let p = vertex.ws_receiver.as_vec3();
    if terminator == Terminator::Raw {
        return p;
    }
    let mesh = &scene.meshes[vertex.owner.mesh as usize];
    let triangle = mesh.triangles[vertex.owner.triangle as usize];
    let (corners, mut normals) = (triangle.map(|i| mesh.ws_positions[i as usize]), triangle.map(|i| mesh.ws_normals[i as usize]));
    // A double-sided surface's back copy sees its normals reversed.
    if normals.iter().sum::<Vec3>().dot(vertex.ws_normal) < 0.0 {
        normals = normals.map(|n| -n);
    }
    let barycentrics = super::mesh::barycentric(corners.map(|c| c.as_dvec3()), vertex.ws_receiver);
    p + shadow_offset(p, corners, normals, barycentrics)
}

impl Direct {
    /// Estimates the vertices this does not hold yet (those an adaptive split just made); the
    /// lights that are emitting patches ([`emitters`]) are left to the solver.
    pub fn extend(&mut self, reference: &ReferenceScene<'_>, mesh: &RadiosityMesh, settings: &ReferenceSettings, terminator: Terminator) -> Result<(), Error> {
        let lights = reference.scene.lights.len();
        let patches: Vec<bool> = {
            let mut by_light = vec![false; lights];
            emitters(reference.scene).into_iter().flatten().for_each(|(l, _)| by_light[l] = true);
            by_light
        };
        self.visibility.resize(lights, Vec::new());
        let start = self.incident.len();
        let estimates: Vec<Option<(Vec3, Vec<f32>)>> = (start..mesh.vertices.len())
            .into_par_iter()
            .map(|v| {
                if cancel::flag().load(Ordering::Relaxed) {
                    return None;
                }
                let vertex = &mesh.vertices[v];
                let point = ShadingPoint { ws_position: vertex.ws_receiver.as_vec3(), ws_normal: vertex.ws_normal, ws_shadow_point: shadow_point(reference.scene, vertex, terminator) };
                let mut incident = Vec3::ZERO;
                let visibility = (0..lights)
                    .map(|l| {
                        if patches[l] {
                            return 0.0;
                        }
                        let estimate = reference.estimate_light(l, &point, v as u64, 0, settings);
                        incident += estimate.irradiance / std::f32::consts::PI;
                        estimate.visibility
                    })
                    .collect();
                Some((incident, visibility))
            })
            .collect();
        for estimate in estimates {
            let (incident, visibility) = estimate.ok_or(Error::Trace(penumbra_trace::TraceError::Cancelled))?;
            self.incident.push(incident);
            for (l, s) in visibility.into_iter().enumerate() {
                self.visibility[l].push(s);
            }
        }
        Ok(())
    }
}

/// Where the form factors come from: for patch `i`, g_v(i) at every vertex.
pub trait FormFactors {
    fn vertex_factors(&mut self, mesh: &RadiosityMesh, patch: usize, out: &mut [f32]) -> Result<(), Error>;
}

/// Ray-cast form factors (Wallace, Elmquist & Haines 89): from each receiving vertex, the exact
/// unoccluded point-to-polygon form factor of the shooting patch times its visibility, the
/// transmittance of one shadow ray to its centroid; a vertex near the patch (closer than twice its size, where one
/// ray is a poor sample of a partly hidden patch) takes the patch element by element, a ray to
/// each.
pub struct RayCast<'a> {
    reference: &'a ReferenceScene<'a>,
    patch_elements: Vec<Vec<u32>>,
    /// Where each vertex's rays start ([`shadow_point`]), lifted off the surface.
    origins: Vec<Vec3>,
    /// Vertices that reflect nothing need no factor (they receive light but pass none on).
    reflects: Vec<bool>,
}

impl<'a> RayCast<'a> {
    pub fn new(reference: &'a ReferenceScene<'a>, mesh: &RadiosityMesh, albedo: &[Vec3], terminator: Terminator) -> RayCast<'a> {
        let offset = reference.offset();
        let origins = mesh.vertices.iter().map(|v| offset.origin(shadow_point(reference.scene, v, terminator), v.ws_normal)).collect();
        let reflects = mesh.vertices.iter().map(|v| albedo[v.mesh as usize] != Vec3::ZERO).collect();
        RayCast { reference, patch_elements: mesh.patch_elements(), origins, reflects }
    }
}

impl FormFactors for RayCast<'_> {
    fn vertex_factors(&mut self, mesh: &RadiosityMesh, patch: usize, out: &mut [f32]) -> Result<(), Error> {
        let source = mesh.patches[patch];
        let near = 4.0 * source.disk.area;
        let offset = self.reference.offset();
        let occluders = self.reference.occluders();
        let normal = source.disk.ws_normal;
        let elements: Vec<([DVec3; 3], DVec3)> = self.patch_elements[patch]
            .iter()
            .map(|&e| {
                let p = mesh.positions(mesh.elements[e as usize].vertices);
                (p, (p[0] + p[1] + p[2]) / 3.0)
            })
            .collect();
        let whole = [(mesh.positions(source.triangle), source.disk.ws_center)];
        out.par_iter_mut().enumerate().for_each(|(v, g)| {
            *g = 0.0;
            if !self.reflects[v] {
                return;
            }
            let (x, n) = (mesh.vertices[v].ws_receiver, mesh.vertices[v].ws_normal.as_dvec3());
            let origin = self.origins[v];
            // The visibility factor is the segment's transmittance (0 or 1 through opaque surfaces).
            let transmittance = |target: DVec3| offset.segment(origin, target.as_vec3()).map_or(1.0, |(d, t_max)| occluders.transmittance(origin, d, t_max, None)) as f64;
            let pieces = if (source.disk.ws_center - x).length_squared() < near { &elements[..] } else { &whole[..] };
            *g = pieces
                .iter()
                .map(|(polygon, center)| {
                    let f = point_to_polygon(x, n, polygon, normal);
                    if f > 0.0 { f * transmittance(*center) } else { 0.0 }
                })
                .sum::<f64>() as f32;
        });
        Ok(())
    }
}

/// When to stop.
#[derive(Clone, Copy, Debug)]
pub struct SolveSettings {
    /// Stop when the unshot power is at most this fraction of the first.
    pub tolerance: f64,
    pub max_shots: usize,
}

/// A converged (or stopped) solution.
pub struct Solution {
    /// Incident radiance H per vertex, direct plus interreflected.
    pub incident: Vec<Vec3>,
    /// S_l per light, per vertex: the direct term's, or for emitting patches their first shots'.
    pub visibility: Vec<Vec<f32>>,
    /// Cohen et al. 88's ambient term, as incident radiance: the unshot radiosity's area mean
    /// times 1 / (1 − ρ̄), the series of reflections it would still make. Displayed beside
    /// `incident` while the solution converges; it vanishes as the unshot power does.
    pub ambient: Vec3,
    pub shots: usize,
    /// The unshot power over the first when the solver stopped.
    pub unshot: f64,
    /// Stopped by Ctrl-C.
    pub cancelled: bool,
}

fn power(b: Vec3, area: f64) -> f64 {
    (b.x + b.y + b.z) as f64 * area
}

/// Shoots until the unshot power is below `settings.tolerance` of the first, `max_shots` have
/// been taken or Ctrl-C is pressed; `albedo[m]` is mesh m's reflectance. `progress(shots,
/// remaining)` is told after each shot.
pub fn solve(
    mesh: &RadiosityMesh,
    albedo: &[Vec3],
    emitters: &[Option<(usize, Vec3)>],
    direct: &Direct,
    form_factors: &mut dyn FormFactors,
    settings: &SolveSettings,
    progress: &dyn Fn(usize, f64),
) -> Result<Solution, Error> {
    let element_area: Vec<f64> = mesh.elements.iter().map(|e| mesh.disk(e.vertices).area).collect();
    let patch_elements = mesh.patch_elements();
    let rho = |mesh_index: u32| albedo[mesh_index as usize];
    // ΔB of a patch from per-vertex ΔH: ρ times each element's mean corner value, area-weighted.
    let patch_radiosity = |p: usize, h: &dyn Fn(u32) -> Vec3| -> Vec3 {
        let sum: Vec3 = patch_elements[p]
            .iter()
            .map(|&e| {
                let element = &mesh.elements[e as usize];
                let mean = element.vertices.iter().map(|&v| h(v)).sum::<Vec3>() / 3.0;
                mean * element_area[e as usize] as f32
            })
            .sum();
        rho(mesh.patches[p].mesh) * sum / mesh.patches[p].disk.area as f32
    };
    let mut unshot: Vec<Vec3> = (0..mesh.patches.len())
        .map(|p| patch_radiosity(p, &|v| direct.incident[v as usize]) + emitters[mesh.patches[p].mesh as usize].map_or(Vec3::ZERO, |(_, radiance)| radiance))
        .collect();
    let mut incident = direct.incident.clone();
    // Emitting patches: what their emission carried to each vertex with and without visibility.
    let lights = direct.visibility.len();
    let (mut carried, mut unoccluded) = (vec![Vec::new(); lights], vec![Vec::new(); lights]);
    for (l, _) in emitters.iter().flatten() {
        carried[*l] = vec![0.0f64; mesh.vertices.len()];
        unoccluded[*l] = vec![0.0f64; mesh.vertices.len()];
    }
    let mut emitted = vec![false; mesh.patches.len()];
    let total = |unshot: &[Vec3]| -> f64 { unshot.iter().zip(&mesh.patches).map(|(b, p)| power(*b, p.disk.area)).sum() };
    let initial = total(&unshot);
    let mut factors = vec![0.0f32; mesh.vertices.len()];
    let (mut shots, mut cancelled, mut left) = (0, false, initial);
    while shots < settings.max_shots && initial > 0.0 && left > settings.tolerance * initial {
        if cancel::flag().load(Ordering::Relaxed) {
            cancelled = true;
            break;
        }
        let Some((i, _)) = unshot.iter().zip(&mesh.patches).map(|(b, p)| power(*b, p.disk.area)).enumerate().max_by(|a, b| a.1.total_cmp(&b.1)) else { break };
        let shot = std::mem::take(&mut unshot[i]);
        form_factors.vertex_factors(mesh, i, &mut factors)?;
        if let Some((l, _)) = emitters[mesh.patches[i].mesh as usize]
            && !std::mem::replace(&mut emitted[i], true)
        {
            let (patch, polygon) = (mesh.patches[i], mesh.positions(mesh.patches[i].triangle));
            let free: Vec<f64> = (mesh.vertices.par_iter()).map(|v| point_to_polygon(v.ws_receiver, v.ws_normal.as_dvec3(), &polygon, patch.disk.ws_normal)).collect();
            carried[l].iter_mut().zip(&factors).for_each(|(c, g)| *c += *g as f64);
            unoccluded[l].iter_mut().zip(free).for_each(|(u, f)| *u += f);
        }
        for (h, g) in incident.iter_mut().zip(&factors) {
            *h += shot * *g;
        }
        // What each patch now holds unshot: ρ × its elements' mean received ΔH.
        let received: Vec<Vec3> = (0..mesh.patches.len()).into_par_iter().map(|p| patch_radiosity(p, &|v| shot * factors[v as usize])).collect();
        for (u, r) in unshot.iter_mut().zip(received) {
            *u += r;
        }
        shots += 1;
        left = total(&unshot);
        progress(shots, left / initial);
    }
    let area: f64 = mesh.patches.iter().map(|p| p.disk.area).sum();
    let ambient = if area > 0.0 {
        let unshot_mean: Vec3 = unshot.iter().zip(&mesh.patches).map(|(b, p)| *b * p.disk.area as f32).sum::<Vec3>() / area as f32;
        let rho_mean: Vec3 = mesh.patches.iter().map(|p| rho(p.mesh) * p.disk.area as f32).sum::<Vec3>() / area as f32;
        // Incident radiance, so one reflection less than Cohen's radiosity: ΔB̄ (1 + ρ̄ + ρ̄² …).
        unshot_mean / (Vec3::ONE - rho_mean).max(Vec3::splat(1e-3))
    } else {
        Vec3::ZERO
    };
    let visibility = (0..lights)
        .map(|l| {
            if carried[l].is_empty() {
                return direct.visibility[l].clone();
            }
            carried[l].iter().zip(&unoccluded[l]).map(|(c, u)| if *u > 0.0 { (c / u).clamp(0.0, 1.0) as f32 } else { 0.0 }).collect()
        })
        .collect();
    Ok(Solution { incident, visibility, ambient, shots, unshot: if initial > 0.0 { left / initial } else { 0.0 }, cancelled })
}

/// Hemicube form factors (hemicube.rs): from the shooting patch's centre, F(dA_i → A_e) for every
/// element e by the z-buffer; each element then holds ΔH_e = ΔB_i F_ie A_i / A_e (reciprocity)
/// and each vertex the area-weighted mean of its elements' (nodal averaging, as Cohen &
/// Greenberg display theirs), g_v = A_i Σ_e F_ie / Σ_e A_e over the elements touching v.
pub struct HemicubeShooter {
    hemicube: super::hemicube::Hemicube,
    vertex_elements: Vec<Vec<u32>>,
    element_area: Vec<f64>,
    /// How far above a patch the hemicube sits, so that its base is not inside the surface.
    lift: penumbra_trace::offset::RayOffset,
}

impl HemicubeShooter {
    pub fn new(gpu: &penumbra_gpu::GpuContext, mesh: &RadiosityMesh, resolution: u32, offset: &penumbra_trace::offset::RayOffset) -> Result<HemicubeShooter, Error> {
        let triangles: Vec<[Vec3; 3]> = mesh.elements.iter().map(|e| mesh.positions(e.vertices).map(|p| p.as_vec3())).collect();
        Ok(HemicubeShooter {
            hemicube: super::hemicube::Hemicube::new(gpu, &triangles, resolution)?,
            vertex_elements: mesh.vertex_elements(),
            element_area: mesh.elements.iter().map(|e| mesh.disk(e.vertices).area).collect(),
            lift: *offset,
        })
    }
}

impl FormFactors for HemicubeShooter {
    fn vertex_factors(&mut self, mesh: &RadiosityMesh, patch: usize, out: &mut [f32]) -> Result<(), Error> {
        let source = mesh.patches[patch].disk;
        let (center, normal) = (source.ws_center.as_vec3(), source.ws_normal.as_vec3());
        let eye = self.lift.origin(center, normal);
        // The near plane well inside the patch's own size, so that elements beside it are drawn.
        let near = (eye - center).length().max(1e-4 * (source.area as f32).sqrt());
        let factors = self.hemicube.form_factors(eye, normal, None, near)?;
        out.par_iter_mut().enumerate().for_each(|(v, g)| {
            let elements = &self.vertex_elements[v];
            let area: f64 = elements.iter().map(|&e| self.element_area[e as usize]).sum();
            let f: f64 = elements.iter().map(|&e| factors[e as usize] as f64).sum();
            *g = if area > 0.0 { (source.area * f / area) as f32 } else { 0.0 };
        });
        Ok(())
    }
}
