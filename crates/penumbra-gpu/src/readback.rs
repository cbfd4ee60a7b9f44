//! Copies of GPU textures back to the CPU.

use crate::{GpuContext, GpuError};

/// Reads one layer of a 2D (array) texture into tightly packed rows of `bytes_per_texel`.
/// The copy goes through a staging buffer whose rows are padded to wgpu's 256-byte alignment.
pub fn read_texture_layer(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    layer: u32,
    bytes_per_texel: u32,
) -> Result<Vec<u8>, GpuError> {
    let (width, height) = (texture.width(), texture.height());
    let row_bytes = width * bytes_per_texel;
    let padded_row = row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback staging"),
        size: padded_row as u64 * height as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded_row), rows_per_image: Some(height) },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    ctx.queue.submit([encoder.finish()]);
    let bytes = map_read(ctx, &staging)?;
    let mut packed = Vec::with_capacity((row_bytes * height) as usize);
    for row in bytes.chunks_exact(padded_row as usize) {
        packed.extend_from_slice(&row[..row_bytes as usize]);
    }
    Ok(packed)
}

/// Reads a `width`×`height` layer of 32-bit float texels with `channels` channels.
pub fn read_f32_layer(ctx: &GpuContext, texture: &wgpu::Texture, layer: u32, channels: u32) -> Result<Vec<f32>, GpuError> {
    let bytes = read_texture_layer(ctx, texture, layer, 4 * channels)?;
    Ok(bytemuck::pod_collect_to_vec(&bytes))
}

/// Maps a MAP_READ buffer, waits for it, and copies its bytes out.
pub fn map_read(ctx: &GpuContext, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    ctx.check_device("a readback")?;
    let (sender, receiver) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |result| {
        let _ = sender.send(result);
    });
    ctx.wait_idle()?;
    receiver
        .recv()
        .map_err(|_| GpuError::Readback("the map callback never ran".into()))?
        .map_err(|e| GpuError::Readback(e.to_string()))?;
    let bytes = buffer.get_mapped_range(..).map_err(|e| GpuError::Readback(e.to_string()))?.to_vec();
    buffer.unmap();
    Ok(bytes)
}
