//! Shadow bias: what keeps a lit surface from shadowing itself (acne) without detaching shadows
//! from their casters (peter-panning). Four terms, all on by default:
//!
//! - receiver plane (after Isidoro 06, but exact): each depth texel is compared with the
//!   receiver's tangent plane evaluated at that texel's centre, not with the pixel's own depth,
//!   so a plane never shadows itself however steep it is in the map;
//! - normal offset (Holbert 11): the lookup point moves `normal_offset` texels along the normal,
//!   scaled by sin θ, which covers curved and faceted receivers the tangent plane misses;
//! - slope-scaled and constant rasterizer depth bias (`DepthBiasState`), pushing casters away
//!   from the light in the map itself;
//! - a constant relative depth bias in the comparison, for float rounding.

use crate::params::Params;
use penumbra_gpu::wgpu;

/// `bias`: the automatic terms, or the four manual parameters.
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub enum BiasMode {
    Auto,
    Manual,
}

/// The bias terms of one technique instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bias {
    /// Relative depth tolerance in the comparison (reversed-Z float depth is relative).
    pub relative: f32,
    /// Rasterizer slope-scaled bias, in units of the caster's depth slope.
    pub slope: f32,
    /// Rasterizer constant bias, in units of the depth format's precision at the caster.
    pub constant: i32,
    /// Normal offset in texels at the receiver.
    pub normal_offset_texels: f32,
    pub receiver_plane: bool,
}

impl Bias {
    /// `bias=auto` (no acne and no visible peter-panning on the built-in scenes at any map
    /// size the tests use) or `bias=manual` with the `*_bias`, `normal_offset` and
    /// `receiver_plane` parameters.
    pub fn from_params(params: &Params) -> Bias {
        match params.choice("bias") {
            BiasMode::Manual => Bias {
                relative: params.float("constant_bias") as f32,
                slope: params.float("slope_bias") as f32,
                constant: 0,
                normal_offset_texels: params.float("normal_offset") as f32,
                receiver_plane: params.flag("receiver_plane"),
            },
            BiasMode::Auto => Bias::AUTO,
        }
    }

    pub const AUTO: Bias = Bias { relative: 2e-5, slope: 1.0, constant: 4, normal_offset_texels: 1.0, receiver_plane: true };

    /// The caster pass's depth bias. Reversed-Z: nearer is larger, so pushing a caster away
    /// from the light makes its depth smaller and the bias negative.
    pub fn rasterizer(&self) -> wgpu::DepthBiasState {
        wgpu::DepthBiasState { constant: -self.constant, slope_scale: -self.slope, clamp: 0.0 }
    }
}
