//! Bind-group layout entries by what they bind, and bind groups from resources in binding
//! order. Every entry names the shader stages that read it.

/// The stages of screen-space passes: full-screen fragment shaders and compute.
pub const SCREEN: wgpu::ShaderStages = wgpu::ShaderStages::FRAGMENT.union(wgpu::ShaderStages::COMPUTE);
/// Every stage that can read a binding.
pub const ALL_STAGES: wgpu::ShaderStages = wgpu::ShaderStages::VERTEX.union(SCREEN);

fn entry(binding: u32, visibility: wgpu::ShaderStages, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry { binding, visibility, ty, count: None }
}

fn buffer(binding: u32, visibility: wgpu::ShaderStages, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    entry(binding, visibility, wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None })
}

pub fn uniform(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    buffer(binding, visibility, wgpu::BufferBindingType::Uniform)
}

pub fn storage(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    buffer(binding, visibility, wgpu::BufferBindingType::Storage { read_only: true })
}

pub fn storage_read_write(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    buffer(binding, visibility, wgpu::BufferBindingType::Storage { read_only: false })
}

fn texture(binding: u32, visibility: wgpu::ShaderStages, sample_type: wgpu::TextureSampleType, view_dimension: wgpu::TextureViewDimension) -> wgpu::BindGroupLayoutEntry {
    entry(binding, visibility, wgpu::BindingType::Texture { sample_type, view_dimension, multisampled: false })
}

/// A float texture read with `textureLoad` (unfilterable, so Rgba32Float needs no feature).
pub fn float_texture(binding: u32, visibility: wgpu::ShaderStages, dimension: wgpu::TextureViewDimension) -> wgpu::BindGroupLayoutEntry {
    texture(binding, visibility, wgpu::TextureSampleType::Float { filterable: false }, dimension)
}

/// A 2D float texture read through a filtering sampler (a material's colour texture).
pub fn filterable_texture(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    texture(binding, visibility, wgpu::TextureSampleType::Float { filterable: true }, wgpu::TextureViewDimension::D2)
}

/// A 2D unsigned-integer texture (ids, a stencil aspect).
pub fn uint_texture(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    texture(binding, visibility, wgpu::TextureSampleType::Uint, wgpu::TextureViewDimension::D2)
}

/// A 2D depth texture (`texture_depth_2d`).
pub fn depth_texture(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    texture(binding, visibility, wgpu::TextureSampleType::Depth, wgpu::TextureViewDimension::D2)
}

/// A non-filtering sampler: nearest texels, as `textureGather` reads them.
pub fn non_filtering_sampler(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    entry(binding, visibility, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering))
}

/// A filtering sampler: bilinear or trilinear, as a material's sampler asks.
pub fn filtering_sampler(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    entry(binding, visibility, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering))
}

pub fn comparison_sampler(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    entry(binding, visibility, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison))
}

/// A layout and its entries, labelled.
pub fn bind_group_layout(device: &wgpu::Device, label: &str, entries: &[wgpu::BindGroupLayoutEntry]) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries })
}

/// A bind group whose resources take bindings 0, 1, 2, … in order.
pub fn bind_group(device: &wgpu::Device, label: &str, layout: &wgpu::BindGroupLayout, resources: &[wgpu::BindingResource<'_>]) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> =
        resources.iter().enumerate().map(|(i, resource)| wgpu::BindGroupEntry { binding: i as u32, resource: resource.clone() }).collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
}

/// A pipeline layout of `groups` in order (`None` for a group the pipeline does not use).
pub fn pipeline_layout(device: &wgpu::Device, label: &str, groups: &[Option<&wgpu::BindGroupLayout>]) -> wgpu::PipelineLayout {
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some(label), bind_group_layouts: groups, immediate_size: 0 })
}
