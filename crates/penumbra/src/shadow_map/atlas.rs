//! The depth atlas: every face of one light side by side, drawn in one caster pass with a
//! viewport per face (3 × 2 for a cube, 2 × 1 for a paraboloid, 2 × 2 for up to four
//! cascades, one face otherwise), sized for the light with the most faces.

use super::pipelines::SHADOW_FORMAT;
use crate::Error;
use penumbra_gpu::wgpu;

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

    /// The depth texture, after checking that the device holds it.
    pub fn depth_texture(&self, device: &wgpu::Device) -> Result<wgpu::TextureView, Error> {
        let limit = device.limits().max_texture_dimension_2d;
        if self.size[0].max(self.size[1]) > limit {
            return Err(Error::Invalid(format!(
                "shadow_map: size={} needs a {}×{} atlas; this device allows {limit}",
                self.face, self.size[0], self.size[1]
            )));
        }
        Ok(penumbra_gpu::render_target(device, "shadow_map atlas", self.size, SHADOW_FORMAT))
    }
}
