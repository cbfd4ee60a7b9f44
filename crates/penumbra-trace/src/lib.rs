//! penumbra-trace: the CPU ground truth. It computes, on the CPU and without approximation
//! beyond Monte Carlo noise, the illumination function S_l every shadow technique estimates,
//! and the shadowed irradiance that goes with it.
//!
//! - [`bvh`]: a binned-SAH, 4-wide BVH over all scene triangles with watertight, two-sided
//!   any-hit, transmittance (every hit, multiplied) and closest-hit queries ([`triangle`],
//!   Woop et al. 2013; Ize 2013 for the boxes).
//! - [`transmittance`]: what shadow rays are traced against. Through cut-out (MASK) and
//!   translucent (BLEND) casters a shadow ray carries a transmittance T ∈ [0, 1], the product
//!   of the transmittances of the surfaces it crosses (texture alpha read at level 0 with the
//!   magnification filter); a scene of opaque surfaces only traces plain any-hit rays.
//! - [`offset`]: shadow-ray origins and ends that neither self-intersect nor leak.
//! - [`lights`]: S_l and E_l at a surface point for every light kind, with penumbra's
//!   conventions (see docs/ARCHITECTURE.md): the estimators weigh each sample by its T.
//! - Two modes: [`gbuffer_lighting`] at the G-buffer's points, [`render_traced`] from a camera
//!   (which sees through cut-outs' holes and composites translucent surfaces over the first
//!   opaque one, where S_l is measured); [`indirect`] light for either.
//! - [`ambient_occlusion`]: the fraction of a uniform sky a point sees (cosine-weighted, within
//!   an optional radius, through translucent casters), the truth of the ambient light's S.
//! - [`mod@bench`]: BVH build and shadow-ray throughput, and the ray dump `bench/embree` reads.
//!
//! Every random number comes from a stream keyed by (seed, pixel, light, sample) ([`rng`]):
//! results are bit-identical for any thread count.

pub mod ambient_occlusion;
pub mod bench;
pub mod bvh;
pub mod emitter_points;
pub mod form_factor;
pub mod gbuffer;
pub mod indirect;
pub mod lights;
pub mod offset;
pub mod reference;
pub mod rng;
pub mod sampling;
pub mod traced;
pub mod transmittance;
pub mod triangle;

pub use bvh::{Bvh, Crossing, FlatBvh, FlatNode, Hit, PrimRef, Ray};
pub use emitter_points::{EmitterPoint, PointPattern};
pub use gbuffer::{LightBuffers, gbuffer_lighting};
pub use lights::{FlatLight, FlatSource, LightEstimate, PreparedLight, ShadingPoint};
pub use reference::{Progress, ReferenceScene, ReferenceSettings, TraceError};
pub use traced::{PixelCamera, TracedImage, TracedSettings, render_traced};
pub use transmittance::{Caster, Casters, Occluders};
