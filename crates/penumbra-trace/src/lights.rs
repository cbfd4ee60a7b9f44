//! Light visibility S_l and shadowed irradiance E_l at one surface point, for every light
//! kind of [`penumbra_scene::model`], with penumbra's conventions:
//!
//! Every shadow ray returns its transmittance T ∈ [0, 1], the product of the transmittances of
//! the surfaces it crosses ([`crate::transmittance`]): 0 or 1 where every caster is opaque (the
//! visibility V of a plain shadow ray), in between through translucent casters.
//!
//! - Punctual lights: S = T of the one ray, and S = 0 without a ray where N·L ≤ 0; the
//!   shadowed irradiance is T times the unshadowed. The spot cone is in the unshadowed
//!   irradiance, not in S.
//! - Area lights: N stratified samples q_i on the emitter (area-uniform). A sample counts when
//!   it is on the emitter's emitting side and above the receiver's tangent plane. With the
//!   irradiance kernel k_i = cos θ cos θ' / r² and the transmittance T_i of the ray to q_i,
//!   E = L_e (A/N) Σ T_i k_i, the unbiased area-sampling estimator (pdf 1/A) whose expectation
//!   is the shadowed irradiance, and S = Σ T_i k_i / Σ k_i, the ratio of shadowed to
//!   unshadowed irradiance estimated from the same samples (Heitz, Hill & McGuire 2018,
//!   "Combining analytic direct illumination and stochastic shadows"). That is the S the frame
//!   needs: it shades S · E_unshadowed with the closed-form
//!   [`penumbra_scene::radiometry::area_light_irradiance`], which equals the shadowed
//!   irradiance only for this S. The mean T_i of the counted samples (with opaque casters, the
//!   emitter's visible area fraction, unweighted) is kept as `visible_area`; both are 0 when
//!   no sample counts. An analytic emitter's own mesh is not in its rays' product.

use crate::bvh::Ray;
use crate::emitter_points::{EmitterPoint, kernel};
use crate::offset::RayOffset;
use crate::rng::Pcg32;
use crate::sampling::{Strata, concentric_disk, stratified_1d, stratified_2d, uniform_triangle};
use crate::transmittance::Occluders;
use glam::{Vec2, Vec3};
use penumbra_scene::radiometry::{punctual_irradiance, sphere_silhouette_disk};
use penumbra_scene::{AreaShape, Light, LightKind, Scene};
use std::f32::consts::PI;

/// S_l and E_l at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightEstimate {
    /// S_l in [0, 1]: shadowed over unshadowed irradiance (for a punctual light, its ray's
    /// transmittance).
    pub visibility: f32,
    /// The mean transmittance of the samples on the light's area above the tangent plane,
    /// unweighted: with opaque casters, its unoccluded fraction (for a punctual light, the
    /// same as `visibility`).
    pub visible_area: f32,
    /// Shadowed irradiance [W/m²].
    pub irradiance: Vec3,
}

impl LightEstimate {
    const DARK: LightEstimate = LightEstimate { visibility: 0.0, visible_area: 0.0, irradiance: Vec3::ZERO };
}

/// A disk and its in-plane frame.
#[derive(Clone, Copy, Debug)]
struct DiskFrame {
    center: Vec3,
    /// Unit; the emitting side for a one-sided disk light.
    normal: Vec3,
    radius: f32,
    tangent: Vec3,
    bitangent: Vec3,
}

impl DiskFrame {
    fn new(center: Vec3, normal: Vec3, radius: f32) -> Self {
        let (tangent, bitangent) = normal.any_orthonormal_pair();
        DiskFrame { center, normal, radius, tangent, bitangent }
    }

    /// A stratified, area-uniform point (Shirley–Chiu map of a jittered grid).
    fn sample(&self, index: u32, count: u32, rng: &mut Pcg32) -> Vec3 {
        let d = self.radius * concentric_disk(stratified_2d(index, count, rng));
        self.center + d.x * self.tangent + d.y * self.bitangent
    }
}

/// The sampled shape of an area light, with what sampling needs precomputed.
#[derive(Clone, Debug)]
enum Emitter {
    Rect {
        center: Vec3,
        u_half: Vec3,
        v_half: Vec3,
        normal: Vec3,
        area: f32,
    },
    Disk(DiskFrame),
    Sphere {
        center: Vec3,
        radius: f32,
    },
    /// Emitting triangles (counter-clockwise front) and their normalised cumulative areas.
    Mesh {
        triangles: Vec<[Vec3; 3]>,
        cdf: Vec<f32>,
        area: f32,
    },
}

/// What a light is sampled as.
#[derive(Clone, Debug)]
enum Source {
    /// Light travelling along this unit direction.
    Directional(Vec3),
    /// A point or spot light at this position.
    Positional(Vec3),
    Area(Emitter),
}

/// A point on an emitter drawn with density 1/area.
struct EmitterSample {
    ws_q: Vec3,
    /// Unit normal of the emitter surface at the sample (either orientation).
    ws_normal: Vec3,
    /// The sample's emitting side faces the receiver.
    emits_toward: bool,
    /// Where the shadow ray ends (the sample itself, except for spheres: their surface).
    ws_target: Vec3,
}

/// A scene light prepared for sampling.
#[derive(Clone, Debug)]
pub struct PreparedLight {
    kind: LightKind,
    source: Source,
    radiance: Vec3,
    two_sided: bool,
    /// The light's own mesh: analytic emitters (planar or convex) cannot occlude their own
    /// samples, so shadow rays ignore it; a mesh light can, so its rays only stop short.
    own_mesh: Option<u32>,
}

impl PreparedLight {
    pub fn new(light: &Light, scene: &Scene) -> Self {
        let punctual = |source| PreparedLight {
            kind: light.kind.clone(),
            source,
            radiance: Vec3::ZERO,
            two_sided: false,
            own_mesh: None,
        };
        let area = match &light.kind {
            LightKind::Directional { ws_direction, .. } => return punctual(Source::Directional(*ws_direction)),
            LightKind::Point { ws_position, .. } | LightKind::Spot { ws_position, .. } => {
                return punctual(Source::Positional(*ws_position));
            }
            LightKind::Area(area) => area,
        };
        let own = Some(area.mesh as u32);
        let (emitter, own_mesh) = match area.shape {
            AreaShape::Rect { center, u_half, v_half } => {
                let cross = u_half.cross(v_half);
                (
                    Emitter::Rect {
                        center,
                        u_half,
                        v_half,
                        normal: cross.normalize_or_zero(),
                        area: 4.0 * cross.length(),
                    },
                    own,
                )
            }
            AreaShape::Disk { center, normal, radius } => (Emitter::Disk(DiskFrame::new(center, normal, radius)), own),
            AreaShape::Sphere { center, radius } => (Emitter::Sphere { center, radius }, own),
            AreaShape::Mesh => (mesh_emitter(scene, area.mesh), None),
        };
        PreparedLight {
            kind: light.kind.clone(),
            source: Source::Area(emitter),
            radiance: area.radiance,
            two_sided: area.two_sided,
            own_mesh,
        }
    }

    /// S_l and E_l at `point` with `samples` emitter samples for an area light (punctual
    /// lights trace one ray). Cost: at most one shadow ray per sample.
    pub fn estimate(&self, occluders: &Occluders, offset: &RayOffset, point: &ShadingPoint, samples: u32, rng: &mut Pcg32) -> LightEstimate {
        self.estimate_in(occluders, offset, point, samples, Strata::own(samples.max(1)), rng)
    }

    /// [`PreparedLight::estimate`] with the area light's `samples` taking `strata` of a larger
    /// stratified set (a pixel's, shared by its camera samples) instead of stratifying alone.
    pub fn estimate_in(&self, occluders: &Occluders, offset: &RayOffset, point: &ShadingPoint, samples: u32, strata: Strata, rng: &mut Pcg32) -> LightEstimate {
        let ShadingPoint { ws_position: ws_p, ws_normal: ws_n, ws_shadow_point } = *point;
        let origin = offset.origin(ws_shadow_point, ws_n);
        let transmittance = match &self.source {
            Source::Area(emitter) => return self.estimate_area(emitter, occluders, offset, point, samples.max(1), strata, rng),
            Source::Directional(ws_direction) if ws_n.dot(-*ws_direction) > 0.0 => {
                occluders.transmittance(origin, -*ws_direction, f32::INFINITY, None)
            }
            Source::Positional(ws_position) if ws_n.dot(*ws_position - ws_p) > 0.0 => {
                offset.segment(origin, *ws_position).map_or(1.0, |(d, t_max)| occluders.transmittance(origin, d, t_max, None))
            }
            Source::Directional(_) | Source::Positional(_) => 0.0,
        };
        if transmittance <= 0.0 {
            return LightEstimate::DARK;
        }
        let unshadowed = punctual_irradiance(&self.kind, ws_p, ws_n).unwrap_or(Vec3::ZERO);
        LightEstimate { visibility: transmittance, visible_area: transmittance, irradiance: unshadowed * transmittance }
    }

    /// One shadow ray from `(ws_p, ws_n)` toward the light: for a punctual light the ray
    /// [`PreparedLight::estimate`] traces, for an area light the ray to one uniform emitter
    /// sample. `None` where that ray is not traced (N·L ≤ 0, a sample that does not count).
    /// For benchmarks, which trace these rays with [`crate::Bvh::occluded`].
    pub fn shadow_ray(&self, offset: &RayOffset, ws_p: Vec3, ws_n: Vec3, rng: &mut Pcg32) -> Option<Ray> {
        let ws_origin = offset.origin(ws_p, ws_n);
        let ws_target = match &self.source {
            Source::Directional(d) => {
                return (ws_n.dot(-*d) > 0.0).then_some(Ray { ws_origin, ws_direction: -*d, t_max: f32::INFINITY });
            }
            Source::Positional(ws_position) => (ws_n.dot(*ws_position - ws_p) > 0.0).then_some(*ws_position)?,
            Source::Area(emitter) => {
                let s = EmitterView::new(emitter, ws_p)?.sample(ws_p, self.two_sided, 0, 1, rng);
                (s.emits_toward && ws_n.dot(s.ws_q - ws_p) > 0.0).then_some(s.ws_target)?
            }
        };
        let (ws_direction, t_max) = offset.segment(ws_origin, ws_target)?;
        Some(Ray { ws_origin, ws_direction, t_max })
    }

    /// S_l and E_l at `point` from fixed emitter points instead of random samples (the
    /// reference's `light_points`): one shadow ray to each point whose kernel is positive,
    /// S = Σ T k / Σ k, E = L_e (A/N) Σ T k with N the points per side. A punctual light
    /// ignores the points.
    pub fn estimate_points(&self, occluders: &Occluders, offset: &RayOffset, point: &ShadingPoint, points: &[EmitterPoint], rng: &mut Pcg32) -> LightEstimate {
        let Source::Area(emitter) = &self.source else { return self.estimate(occluders, offset, point, 1, rng) };
        let ShadingPoint { ws_position: ws_p, ws_normal: ws_n, ws_shadow_point } = *point;
        let origin = offset.origin(ws_shadow_point, ws_n);
        let mut sums = KernelSums::default();
        for q in points {
            let k = kernel(q, ws_p, ws_n);
            if k > 0.0 {
                sums.add(k, self.transmittance(occluders, offset, origin, q.ws_position));
            }
        }
        let area = match emitter {
            Emitter::Rect { area, .. } | Emitter::Mesh { area, .. } => *area,
            Emitter::Disk(d) => PI * d.radius * d.radius,
            Emitter::Sphere { radius, .. } => 4.0 * PI * radius * radius,
        };
        let per_side = points.len() / (1 + self.two_sided as usize);
        sums.estimate(self.radiance, area / per_side.max(1) as f32)
    }

    #[allow(clippy::too_many_arguments)]
    fn estimate_area(&self, emitter: &Emitter, occluders: &Occluders, offset: &RayOffset, point: &ShadingPoint, samples: u32, strata: Strata, rng: &mut Pcg32) -> LightEstimate {
        let ShadingPoint { ws_position: ws_p, ws_normal: ws_n, ws_shadow_point } = *point;
        let Some(view) = EmitterView::new(emitter, ws_p) else { return LightEstimate::DARK };
        let origin = offset.origin(ws_shadow_point, ws_n);
        let mut sums = KernelSums::default();
        for i in 0..samples {
            let s = view.sample(ws_p, self.two_sided, strata.of(i), strata.total, rng);
            let to_q = s.ws_q - ws_p;
            let r2 = to_q.length_squared();
            let cos_receiver = ws_n.dot(to_q);
            if !s.emits_toward || cos_receiver <= 0.0 || r2 <= 0.0 {
                continue;
            }
            // cos θ · cos θ' / r² with both cosines still scaled by r: divide by r⁴.
            let k = cos_receiver * s.ws_normal.dot(to_q).abs() / (r2 * r2);
            sums.add(k, self.transmittance(occluders, offset, origin, s.ws_target));
        }
        sums.estimate(self.radiance, view.area() / samples as f32)
    }

    /// The transmittance of the shadow ray from `origin` to an emitter point `ws_target`
    /// (through anything but an analytic emitter's own mesh); 1 where the two are too close
    /// for a segment.
    #[inline]
    fn transmittance(&self, occluders: &Occluders, offset: &RayOffset, origin: Vec3, ws_target: Vec3) -> f32 {
        offset.segment(origin, ws_target).map_or(1.0, |(d, t_max)| occluders.transmittance(origin, d, t_max, self.own_mesh))
    }
}

/// What a light is sampled as, in plain numbers, for a tracer outside this crate (penumbra's
/// GPU `ray_traced`): what [`PreparedLight::estimate`] samples, precomputed exactly as it uses
/// it (a disk's in-plane frame, a mesh light's triangles and area CDF).
#[derive(Clone, Debug, PartialEq)]
pub enum FlatSource<'a> {
    /// Light travelling along this unit direction.
    Directional { ws_direction: Vec3 },
    /// A point or spot light.
    Positional { ws_position: Vec3 },
    /// Emits toward `normal` (u × v, unit); `area` is 4 |u × v|.
    Rect { center: Vec3, u_half: Vec3, v_half: Vec3, normal: Vec3, area: f32 },
    /// `tangent` and `bitangent` span the disk (glam's any_orthonormal_pair of the normal).
    Disk { center: Vec3, normal: Vec3, radius: f32, tangent: Vec3, bitangent: Vec3 },
    /// Sampled per receiver over its silhouette disk (radiometry's sphere_silhouette_disk).
    Sphere { center: Vec3, radius: f32 },
    /// Counter-clockwise-front triangles and their normalised cumulative areas.
    Mesh { triangles: &'a [[Vec3; 3]], cdf: &'a [f32], area: f32 },
}

/// A prepared light for a tracer outside this crate ([`PreparedLight::flat`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FlatLight<'a> {
    pub source: FlatSource<'a>,
    pub two_sided: bool,
    /// The mesh its shadow rays ignore (an analytic emitter's own mesh), if any.
    pub own_mesh: Option<u32>,
}

impl PreparedLight {
    /// This light as plain numbers ([`FlatSource`]).
    pub fn flat(&self) -> FlatLight<'_> {
        let source = match &self.source {
            Source::Directional(d) => FlatSource::Directional { ws_direction: *d },
            Source::Positional(p) => FlatSource::Positional { ws_position: *p },
            Source::Area(Emitter::Rect { center, u_half, v_half, normal, area }) => {
                FlatSource::Rect { center: *center, u_half: *u_half, v_half: *v_half, normal: *normal, area: *area }
            }
            Source::Area(Emitter::Disk(d)) => {
                FlatSource::Disk { center: d.center, normal: d.normal, radius: d.radius, tangent: d.tangent, bitangent: d.bitangent }
            }
            Source::Area(Emitter::Sphere { center, radius }) => FlatSource::Sphere { center: *center, radius: *radius },
            Source::Area(Emitter::Mesh { triangles, cdf, area }) => FlatSource::Mesh { triangles, cdf, area: *area },
        };
        FlatLight { source, two_sided: self.two_sided, own_mesh: self.own_mesh }
    }
}

/// An area light's samples at one receiver point, as the estimators need them: how many
/// counted (on the emitting side, above the horizon), the sum of their transmittances,
/// Σ T_i k_i and Σ k_i (k_i without L_e and A/N, which cancel in S).
#[derive(Default)]
struct KernelSums {
    counted: u32,
    /// Σ T_i: with opaque casters a count of unoccluded samples, exact in f32 to 2²⁴.
    transmitted: f32,
    shadowed: f32,
    unshadowed: f32,
}

impl KernelSums {
    fn add(&mut self, kernel: f32, transmittance: f32) {
        self.counted += 1;
        self.unshadowed += kernel;
        // Opaque casters give T ∈ {0, 1}, and these the sums of V ∈ {0, 1}: T = 1 adds exactly
        // k (taken apart, as it is the common case, it costs no multiplication), T = 0 nothing.
        if transmittance == 1.0 {
            self.transmitted += 1.0;
            self.shadowed += kernel;
        } else if transmittance > 0.0 {
            self.transmitted += transmittance;
            self.shadowed += transmittance * kernel;
        }
    }

    /// S = Σ T k / Σ k, the mean transmittance, and E = L_e · area_per_sample · Σ T k.
    fn estimate(&self, radiance: Vec3, area_per_sample: f32) -> LightEstimate {
        if self.counted == 0 {
            return LightEstimate::DARK;
        }
        let visible_area = self.transmitted / self.counted as f32;
        LightEstimate {
            // Counted samples whose kernels all vanish (an emitter seen exactly edge-on) carry no
            // irradiance either way; the area fraction is then the only visibility there is.
            visibility: if self.unshadowed > 0.0 { (self.shadowed / self.unshadowed).min(1.0) } else { visible_area },
            visible_area,
            irradiance: radiance * (self.shadowed * area_per_sample),
        }
    }
}

/// A surface point as the lights see it: where it is and faces (shading, the emitter samples'
/// geometry) and where its shadow rays start: the point itself, or with `--terminator offset`
/// the point its vertex normals describe (penumbra_scene::terminator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint {
    pub ws_position: Vec3,
    /// Unit shading normal.
    pub ws_normal: Vec3,
    pub ws_shadow_point: Vec3,
}

impl ShadingPoint {
    /// A point whose shadow rays start from the point itself.
    pub fn at(ws_position: Vec3, ws_normal: Vec3) -> ShadingPoint {
        ShadingPoint { ws_position, ws_normal, ws_shadow_point: ws_position }
    }
}

/// An emitter as one receiver point samples it: a sphere becomes the disk of its silhouette,
/// which subtends the same directions (radiometry's `sphere_silhouette_disk`).
enum EmitterView<'a> {
    Rect {
        center: Vec3,
        u_half: Vec3,
        v_half: Vec3,
        normal: Vec3,
        area: f32,
    },
    Disk(DiskFrame),
    /// The silhouette disk and the sphere (center, radius) that shadow rays stop at.
    Silhouette(DiskFrame, Vec3, f32),
    Mesh {
        triangles: &'a [[Vec3; 3]],
        cdf: &'a [f32],
        area: f32,
    },
}

impl<'a> EmitterView<'a> {
    /// `None` when the receiver is inside a sphere light (which then shows it nothing, as in
    /// the closed form) or the emitter has no area.
    fn new(emitter: &'a Emitter, ws_p: Vec3) -> Option<Self> {
        Some(match emitter {
            &Emitter::Rect { center, u_half, v_half, normal, area } => {
                EmitterView::Rect { center, u_half, v_half, normal, area }
            }
            Emitter::Disk(disk) => EmitterView::Disk(*disk),
            &Emitter::Sphere { center, radius } => {
                let (c, n, r) = sphere_silhouette_disk(ws_p, center, radius)?;
                EmitterView::Silhouette(DiskFrame::new(c, n, r), center, radius)
            }
            Emitter::Mesh { triangles, cdf, area } if *area > 0.0 => EmitterView::Mesh { triangles, cdf, area: *area },
            Emitter::Mesh { .. } => return None,
        })
    }

    /// The area the samples are spread over (1 / pdf).
    fn area(&self) -> f32 {
        match self {
            EmitterView::Rect { area, .. } | EmitterView::Mesh { area, .. } => *area,
            EmitterView::Disk(d) | EmitterView::Silhouette(d, ..) => PI * d.radius * d.radius,
        }
    }

    fn sample(&self, ws_p: Vec3, two_sided: bool, index: u32, count: u32, rng: &mut Pcg32) -> EmitterSample {
        let planar = |ws_q: Vec3, front: Vec3| {
            let h = (ws_p - ws_q).dot(front);
            EmitterSample { ws_q, ws_normal: front, emits_toward: h > 0.0 || (two_sided && h < 0.0), ws_target: ws_q }
        };
        match self {
            EmitterView::Rect { center, u_half, v_half, normal, .. } => {
                let u = 2.0 * stratified_2d(index, count, rng) - Vec2::ONE;
                planar(*center + u.x * *u_half + u.y * *v_half, *normal)
            }
            EmitterView::Disk(disk) => planar(disk.sample(index, count, rng), disk.normal),
            EmitterView::Silhouette(disk, sphere_center, sphere_radius) => {
                let ws_q = disk.sample(index, count, rng);
                let ws_target = sphere_entry(ws_p, ws_q, *sphere_center, *sphere_radius);
                // A sphere emits outward everywhere: every silhouette sample faces the receiver.
                EmitterSample { ws_q, ws_normal: disk.normal, emits_toward: true, ws_target }
            }
            EmitterView::Mesh { triangles, cdf, .. } => {
                let u = stratified_1d(index, count, rng);
                let t = cdf.partition_point(|&c| c <= u).min(triangles.len() - 1);
                let [v0, v1, v2] = triangles[t];
                let b = uniform_triangle(Vec2::new(rng.next_f32(), rng.next_f32()));
                planar(v0 + b.x * (v1 - v0) + b.y * (v2 - v0), (v1 - v0).cross(v2 - v0).normalize_or_zero())
            }
        }
    }
}

/// Where the segment from `ws_p` toward `ws_q` (a point on the silhouette disk, inside the
/// sphere) first meets the sphere: the visible emitting surface the shadow ray must reach.
fn sphere_entry(ws_p: Vec3, ws_q: Vec3, center: Vec3, radius: f32) -> Vec3 {
    let w = (ws_q - ws_p).normalize();
    let oc = ws_p - center;
    let b = w.dot(oc);
    let discriminant = (b * b - (oc.length_squared() - radius * radius)).max(0.0);
    ws_p + w * (-b - discriminant.sqrt())
}

/// Triangles of a mesh light with their area CDF. A light without area keeps an empty CDF
/// and never counts a sample.
fn mesh_emitter(scene: &Scene, mesh: usize) -> Emitter {
    let mesh = &scene.meshes[mesh];
    let triangles: Vec<[Vec3; 3]> = mesh.triangles.iter().map(|t| t.map(|i| mesh.ws_positions[i as usize])).collect();
    let mut cdf = Vec::with_capacity(triangles.len());
    let mut area = 0.0f64;
    for [v0, v1, v2] in &triangles {
        area += 0.5 * (*v1 - *v0).cross(*v2 - *v0).length() as f64;
        cdf.push(area);
    }
    let cdf = cdf.iter().map(|&c| (c / area) as f32).collect();
    Emitter::Mesh { triangles, cdf, area: area as f32 }
}
