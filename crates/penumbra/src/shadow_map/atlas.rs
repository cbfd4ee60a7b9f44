//! The depth atlas: every face of one light side by side, drawn in one caster pass with a
//! viewport per face (3 × 2 for a cube, 2 × 1 for a paraboloid, 2 × 2 for up to four
//! cascades, one face otherwise), sized for the light with the most faces.

use super::lights::Omni;
use super::pipelines::SHADOW_FORMAT;
use super::warp::Warp;
use crate::Error;
use crate::params::Params;
use crate::technique::MAX_TEXTURE_TEXELS;
use penumbra_gpu::wgpu;
use penumbra_scene::{LightKind, Scene};

/// Every light's faces, `columns` per row, each `face` texels square.
pub struct Atlas {
    pub columns: u32,
    pub size: [u32; 2],
    pub face: u32,
}

impl Atlas {
    pub fn new(max_faces: usize, face: u32) -> Atlas {
        let columns = match max_faces {
            0 | 1 => 1,
            2..=4 => 2,
            _ => 3,
        };
        let rows = max_faces.max(1).div_ceil(columns as usize) as u32;
        Atlas { columns, size: [columns * face, rows * face], face }
    }

    /// Face `i`'s texel origin.
    pub fn origin(&self, i: usize) -> [u32; 2] {
        [(i as u32 % self.columns) * self.face, (i as u32 / self.columns) * self.face]
    }

    /// The most faces any of `scene`'s lights gets under `params`: 6 for a cube, 2 for a
    /// paraboloid, the cascade count for a cascaded sun, 1 otherwise.
    pub fn max_faces(params: &Params, scene: &Scene) -> usize {
        let omni: Omni = params.choice("omni");
        let faces = |kind: &LightKind| match kind {
            LightKind::Directional { .. } => match Warp::from_params(params) {
                Warp::Cascades { count, .. } => count,
                _ => 1,
            },
            LightKind::Spot { .. } => 1,
            LightKind::Point { .. } | LightKind::Area(_) => match omni {
                Omni::Cube => 6,
                Omni::Paraboloid => 2,
            },
        };
        scene.lights.iter().map(|l| faces(&l.kind)).max().unwrap_or(1)
    }

    /// The depth texture, after checking that the device holds it (the error names `technique`).
    pub fn depth_texture(&self, device: &wgpu::Device, technique: &str) -> Result<wgpu::TextureView, Error> {
        let limit = device.limits().max_texture_dimension_2d;
        if self.size[0].max(self.size[1]) > limit {
            return Err(Error::Invalid(format!(
                "{technique}: size={} needs a {}×{} atlas; this device allows {limit}",
                self.face, self.size[0], self.size[1]
            )));
        }
        Ok(penumbra_gpu::render_target(device, "shadow_map atlas", self.size, SHADOW_FORMAT))
    }
}

/// The atlas for `scene`'s lights must fit [`MAX_TEXTURE_TEXELS`]: checked before any GPU work,
/// so that `size=8192` for a point light (a 24576 × 16384 cube atlas) fails at once.
pub fn check_scene(params: &Params, scene: &Scene) -> Result<(), String> {
    let size = params.int("size") as u32;
    let atlas = Atlas::new(Atlas::max_faces(params, scene), size);
    let side = atlas.size[0].max(atlas.size[1]);
    if side <= MAX_TEXTURE_TEXELS {
        return Ok(());
    }
    let columns = atlas.size[0] / size;
    let rows = atlas.size[1] / size;
    let largest = MAX_TEXTURE_TEXELS / columns.max(rows);
    Err(format!(
        "size={size} needs a {}×{} atlas ({columns} × {rows} faces) for this scene's lights, larger than {MAX_TEXTURE_TEXELS} texels; use size ≤ {largest}",
        atlas.size[0], atlas.size[1]
    ))
}
