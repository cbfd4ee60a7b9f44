//! The frame's buffers on the CPU, and their files: PNG for people, EXR for tools.

use super::{FrameTargets, View};
use crate::Error;
use glam::Vec3;
use penumbra_gpu::{GpuContext, read_f32_layer};
use std::path::Path;

/// A frame read back from the GPU. Rows run top to bottom; all values are linear.
#[derive(Clone, Debug)]
pub struct FrameImages {
    pub width: u32,
    pub height: u32,
    /// Linear RGB radiance [W/(m²·sr)].
    pub radiance: Vec<Vec3>,
    /// S_l per light: `visibility[l][pixel]`.
    pub visibility: Vec<Vec<f32>>,
    /// World-space surface point per pixel; `None` for background.
    pub ws_position: Vec<Option<Vec3>>,
    /// World-space unit normal (zero for background).
    pub ws_normal: Vec<Vec3>,
    /// Camera distance (+inf for background).
    pub depth: Vec<f32>,
    /// AO(x) per pixel, the frame's ambient-occlusion method's (1 at the background and where
    /// no method ran).
    pub ambient_occlusion: Vec<f32>,
}

/// The G-buffer read back to the CPU, for CPU techniques. Rows run top to bottom.
#[derive(Clone, Debug)]
pub struct CpuGbuffer {
    pub width: u32,
    pub height: u32,
    /// World-space surface point per pixel; `None` for background.
    pub ws_position: Vec<Option<Vec3>>,
    /// World-space unit shading normal, facing the camera (zero for background).
    pub ws_normal: Vec<Vec3>,
    /// The shadow offset h: shadows are decided at `ws_position + h · ws_normal`
    /// (`--terminator`, penumbra_scene::terminator); 0 with `raw` and on flat triangles.
    pub shadow_offset: Vec<f32>,
    pub albedo: Vec<Vec3>,
    /// Emitted radiance toward the camera.
    pub emission: Vec<Vec3>,
}

fn rgb(texels: Vec<f32>) -> Vec<Vec3> {
    texels.chunks_exact(4).map(|t| Vec3::new(t[0], t[1], t[2])).collect()
}

impl CpuGbuffer {
    pub fn read(gpu: &GpuContext, targets: &FrameTargets) -> Result<CpuGbuffer, Error> {
        let positions = read_f32_layer(gpu, &targets.gbuffer[0], 0, 4)?;
        let normals = read_f32_layer(gpu, &targets.gbuffer[1], 0, 4)?;
        Ok(CpuGbuffer {
            width: targets.width,
            height: targets.height,
            ws_position: positions.chunks_exact(4).map(|t| (t[3] > 0.5).then(|| Vec3::new(t[0], t[1], t[2]))).collect(),
            shadow_offset: normals.chunks_exact(4).map(|t| t[3]).collect(),
            ws_normal: rgb(normals),
            albedo: rgb(read_f32_layer(gpu, &targets.gbuffer[2], 0, 4)?),
            emission: rgb(read_f32_layer(gpu, &targets.gbuffer[3], 0, 4)?),
        })
    }
}

impl FrameImages {
    /// The frame's buffers, with `visibility` (S_l per light) and `ambient_occlusion` (`None`:
    /// no method ran, AO = 1) read by the caller.
    pub(super) fn read(gpu: &GpuContext, targets: &FrameTargets, view: &View, visibility: Vec<Vec<f32>>, ambient_occlusion: Option<Vec<f32>>) -> Result<FrameImages, Error> {
        let gbuffer = CpuGbuffer::read(gpu, targets)?;
        let depth = gbuffer.ws_position.iter().map(|p| p.map_or(f32::INFINITY, |p| view.distance(p))).collect();
        Ok(FrameImages {
            width: targets.width,
            height: targets.height,
            radiance: rgb(read_f32_layer(gpu, &targets.radiance, 0, 4)?),
            visibility,
            ws_normal: gbuffer.ws_normal,
            ambient_occlusion: ambient_occlusion.unwrap_or_else(|| vec![1.0; gbuffer.ws_position.len()]),
            ws_position: gbuffer.ws_position,
            depth,
        })
    }

    pub fn pixel_index(&self, x: u32, y: u32) -> usize {
        (y * self.width + x) as usize
    }

    /// Linear radiance × exposure, clamped, sRGB-encoded to 8 bits.
    pub fn write_png(&self, path: &Path, exposure: f32) -> Result<(), Error> {
        Ok(penumbra_metrics::write_radiance_png(path, &self.radiance, self.width, self.height, exposure)?)
    }

    pub fn write_radiance_exr(&self, path: &Path) -> Result<(), Error> {
        let channel = |i: usize| self.radiance.iter().map(|c| c[i]).collect::<Vec<_>>();
        write_exr(path, self.width, self.height, vec![("R".into(), channel(0)), ("G".into(), channel(1)), ("B".into(), channel(2))])
    }

    pub fn write_normal_exr(&self, path: &Path) -> Result<(), Error> {
        let channel = |i: usize| self.ws_normal.iter().map(|c| c[i]).collect::<Vec<_>>();
        write_exr(path, self.width, self.height, vec![("R".into(), channel(0)), ("G".into(), channel(1)), ("B".into(), channel(2))])
    }

    pub fn write_depth_exr(&self, path: &Path) -> Result<(), Error> {
        write_exr(path, self.width, self.height, vec![("Z".into(), self.depth.clone())])
    }

    /// AO(x) in one channel, `ao` (the AOV `ambient_occlusion`).
    pub fn write_ambient_occlusion_exr(&self, path: &Path) -> Result<(), Error> {
        write_exr(path, self.width, self.height, vec![("ao".into(), self.ambient_occlusion.clone())])
    }

    /// One channel per light, `light0`, `light1`, …, holding S_l.
    pub fn write_visibility_exr(&self, path: &Path) -> Result<(), Error> {
        let channels = self.visibility.iter().enumerate().map(|(l, s)| (format!("light{l}"), s.clone())).collect();
        write_exr(path, self.width, self.height, channels)
    }
}

/// Writes 32-bit float channels (row-major, top row first) to an EXR file.
pub fn write_exr(path: &Path, width: u32, height: u32, channels: Vec<(String, Vec<f32>)>) -> Result<(), Error> {
    use exr::prelude::*;
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> =
        channels.into_iter().map(|(name, samples)| AnyChannel::new(name.as_str(), FlatSamples::F32(samples))).collect();
    let layer = Layer::new(
        (width as usize, height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    Image::from_layer(layer)
        .write()
        .to_file(path)
        .map_err(|e| crate::Error::Output { path: path.to_path_buf(), message: e.to_string() })
}

/// Reads every channel of a single-layer EXR as f32: (width, height, [(name, samples)]).
pub fn read_exr(path: &Path) -> Result<(u32, u32, Vec<(String, Vec<f32>)>), Error> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| crate::Error::Input { path: path.to_path_buf(), message: e.to_string() })?;
    let size = image.layer_data.size;
    let channels = image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    Ok((size.0 as u32, size.1 as u32, channels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_channels_round_trip() {
        let dir = std::env::temp_dir().join(format!("penumbra-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.exr");
        let a = vec![0.0, 0.25, 1.0, f32::INFINITY, -2.0, 1e-7];
        let b = vec![1.0; 6];
        write_exr(&path, 3, 2, vec![("light0".into(), a.clone()), ("light1".into(), b.clone())]).unwrap();
        let (w, h, channels) = read_exr(&path).unwrap();
        assert_eq!((w, h), (3, 2));
        assert_eq!(channels, vec![("light0".to_string(), a), ("light1".to_string(), b)]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
