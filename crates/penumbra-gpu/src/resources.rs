//! Textures and buffers: the few shapes every pass allocates, in one place.

use wgpu::util::DeviceExt;

/// A 2D texture (an array of `layers` when more than one), one mip level, no multisampling.
pub fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    [width, height]: [u32; 2],
    layers: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: layers },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// What a render target is used for: drawn into, then read by a later pass.
pub const TARGET_USAGE: wgpu::TextureUsages = wgpu::TextureUsages::RENDER_ATTACHMENT.union(wgpu::TextureUsages::TEXTURE_BINDING);

/// A render target that a later pass reads: `texture_2d` with `TARGET_USAGE`, and its view.
pub fn render_target(device: &wgpu::Device, label: &str, size: [u32; 2], format: wgpu::TextureFormat) -> wgpu::TextureView {
    texture_2d(device, label, size, 1, format, TARGET_USAGE).create_view(&Default::default())
}

/// Layer `layer` of a 2D array texture, viewed as a plain 2D texture (a render attachment).
pub fn layer_view(texture: &wgpu::Texture, layer: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("layer"),
        dimension: Some(wgpu::TextureViewDimension::D2),
        base_array_layer: layer,
        array_layer_count: Some(1),
        ..Default::default()
    })
}

/// A buffer holding `data`. Never empty: wgpu forbids zero-sized bindings, so an empty slice
/// gives one zeroed element (at least 16 bytes), which shaders index by counts that are 0.
pub fn buffer_init<T: bytemuck::Pod>(device: &wgpu::Device, label: &str, data: &[T], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let bytes: &[u8] = bytemuck::cast_slice(data);
    let padding;
    let contents = if bytes.is_empty() {
        padding = vec![0u8; std::mem::size_of::<T>().max(16)];
        &padding[..]
    } else {
        bytes
    };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
}

/// A uniform buffer holding one `#[repr(C)]` value.
pub fn uniform_buffer<T: bytemuck::Pod>(device: &wgpu::Device, label: &str, value: &T) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::bytes_of(value),
        usage: wgpu::BufferUsages::UNIFORM,
    })
}
