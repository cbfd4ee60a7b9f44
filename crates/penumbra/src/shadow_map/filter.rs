//! Filters of the depth comparison, chosen with `--set filter=...` and given to lookup.wgsl as
//! the `FILTER` and `TAPS` override constants (one dispatcher, no copied entry points).

use crate::params::{Params, Rule, code};
use glam::Vec2;

/// The most Poisson taps the uniform holds (`MAX_POISSON` in lookup.wgsl).
pub const MAX_POISSON: usize = 32;

/// `filter`: the words, in the order of their WGSL codes (`FILTER_*`).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub enum FilterKind {
    None,
    Pcf,
    Poisson,
    Hardware,
    Pcss,
    Vsm,
    Esm,
}

/// What `taps` may be for each filter, checked before any GPU work.
pub const TAPS_RULE: Rule = Rule {
    keys: &["filter", "taps"],
    doc: "filter=pcf takes a square number of taps (4, 9, 16, 25, …); poisson and pcss take at most 32",
    check: |params| {
        let taps = params.int("taps");
        match params.choice("filter") {
            FilterKind::Pcf if pcf_side(taps).is_none() => Err("PCF takes a square number of taps (4, 9, 16, 25, …)".into()),
            FilterKind::Poisson | FilterKind::Pcss if taps as usize > MAX_POISSON => Err(format!("poisson and pcss take at most {MAX_POISSON} taps")),
            _ => Ok(()),
        }
    },
};

/// The grid side of a square number of PCF taps, at least 2.
fn pcf_side(taps: i64) -> Option<u32> {
    let side = (taps as f64).sqrt().round() as i64;
    (side * side == taps && side >= 2).then_some(side as u32)
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// Hard (Williams 78): one texel, one comparison per pixel.
    None,
    /// PCF (Reeves 87): `side`² comparisons on a texel grid around the point.
    Pcf { side: u32 },
    /// Poisson-disk PCF, rotated per pixel (trading banding for noise): `taps` comparisons
    /// within `radius` texels.
    Poisson { taps: u32, radius: f32 },
    /// The comparison sampler's bilinear 2×2 PCF: one filtered fetch.
    Hardware,
    /// PCSS (Fernando 05): `taps` blocker-search reads, then `taps` Poisson PCF taps over the
    /// penumbra the mean blocker depth predicts for the light's size.
    Pcss { taps: u32 },
    /// Variance shadow maps (Donnelly & Lauritzen 06): Chebyshev's bound on the prefiltered
    /// (d, d²), with light-bleeding reduction (Lauritzen 07), blurred over `radius` texels.
    Vsm { radius: u32 },
    /// Exponential shadow maps (Annen et al. 08): the prefiltered exp(c·d), blurred over
    /// `radius` texels.
    Esm { radius: u32 },
}

impl Filter {
    /// The filter the parameters ask for ([`TAPS_RULE`] has checked `taps`).
    pub fn from_params(params: &Params) -> Filter {
        let taps = params.int("taps");
        let radius = params.float("radius");
        match params.choice("filter") {
            FilterKind::None => Filter::None,
            FilterKind::Pcf => Filter::Pcf { side: pcf_side(taps).expect("checked by TAPS_RULE") },
            FilterKind::Poisson => Filter::Poisson { taps: taps as u32, radius: radius as f32 },
            FilterKind::Hardware => Filter::Hardware,
            FilterKind::Pcss => Filter::Pcss { taps: taps as u32 },
            FilterKind::Vsm => Filter::Vsm { radius: radius.round() as u32 },
            FilterKind::Esm => Filter::Esm { radius: radius.round() as u32 },
        }
    }

    pub fn kind(&self) -> FilterKind {
        match self {
            Filter::None => FilterKind::None,
            Filter::Pcf { .. } => FilterKind::Pcf,
            Filter::Poisson { .. } => FilterKind::Poisson,
            Filter::Hardware => FilterKind::Hardware,
            Filter::Pcss { .. } => FilterKind::Pcss,
            Filter::Vsm { .. } => FilterKind::Vsm,
            Filter::Esm { .. } => FilterKind::Esm,
        }
    }

    /// The WGSL override constants FILTER (a `FILTER_*` code) and TAPS.
    pub fn constants(&self) -> [(&'static str, f64); 2] {
        let taps = match *self {
            Filter::Pcf { side } => side * side,
            Filter::Poisson { taps, .. } | Filter::Pcss { taps } => taps,
            Filter::None | Filter::Hardware | Filter::Vsm { .. } | Filter::Esm { .. } => 1,
        };
        [("FILTER", code(self.kind()) as f64), ("TAPS", taps as f64)]
    }

    /// The Poisson disk's radius or the moments' blur radius, in texels; 0 for the others.
    pub fn kernel_radius_texels(&self) -> f32 {
        match *self {
            Filter::Poisson { radius, .. } => radius,
            Filter::Vsm { radius } | Filter::Esm { radius } => radius as f32,
            _ => 0.0,
        }
    }

    /// How far past a texel the kernel reads, in texels: the margin a face keeps around the
    /// region it covers so that kernels at its edge stay inside it.
    pub fn reach_texels(&self) -> f32 {
        match *self {
            Filter::None => 1.0,
            Filter::Pcf { side } => 0.5 * (side - 1) as f32 + 1.0,
            Filter::Poisson { radius, .. } => radius + 1.0,
            Filter::Hardware => 1.5,
            // PCSS kernels reach up to an eighth of the map: a cube's faces continue into each
            // other (lookup.wgsl's texel_depths); a spot map's edge is the cone's, where no
            // light reaches; a directional map's kernels past its edge read lit.
            Filter::Pcss { .. } => 1.0,
            Filter::Vsm { radius } | Filter::Esm { radius } => radius as f32 + 1.0,
        }
    }
}

/// `count` points in the unit disk by Mitchell's best candidate (Mitchell 91), a deterministic
/// Poisson-disk approximation: each point is the farthest from the others of 32 candidates.
pub fn poisson_disk(count: usize) -> Vec<Vec2> {
    let mut state = 0x853c_49e6_748f_ea9bu64;
    let mut random = move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((state >> 40) as f32) / (1u64 << 24) as f32
    };
    let mut points: Vec<Vec2> = Vec::with_capacity(count);
    while points.len() < count {
        let mut best = (Vec2::ZERO, -1.0f32);
        for _ in 0..32 {
            // Uniform in the disk: sqrt of a uniform radius.
            let (r, phi) = (random().sqrt(), std::f32::consts::TAU * random());
            let c = Vec2::new(r * phi.cos(), r * phi.sin());
            let d = points.iter().map(|p| p.distance(c)).fold(f32::INFINITY, f32::min);
            if d > best.1 {
                best = (c, d);
            }
        }
        points.push(best.0);
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poisson_taps_are_spread_over_the_unit_disk() {
        for count in [8, 16, 32] {
            let points = poisson_disk(count);
            assert_eq!(points.len(), count);
            assert!(points.iter().all(|p| p.length() <= 1.0));
            let min = (0..count)
                .flat_map(|i| (i + 1..count).map(move |j| (i, j)))
                .map(|(i, j)| points[i].distance(points[j]))
                .fold(f32::INFINITY, f32::min);
            // A perfect packing of n disks in the unit disk has spacing about 1.9/√n.
            assert!(min > 0.75 / (count as f32).sqrt(), "{count} taps: closest pair {min}");
            let mean = points.iter().copied().sum::<Vec2>() / count as f32;
            assert!(mean.length() < 0.2, "{count} taps centred at {mean}");
        }
    }
}
