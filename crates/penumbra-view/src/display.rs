//! Drawing a frame's buffer into the viewport: radiance tone-mapped exactly as `penumbra
//! render`'s PNG (blit.wgsl), S_l as grey, and the last good frame kept past the renderer it
//! came from, so a failed rebuild leaves it on screen.

use bytemuck::{Pod, Zeroable};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::Value;
use penumbra_gpu::{GpuContext, layout};

/// What the viewport's source texture holds, and how it is drawn (`VIEW_*` in blit.wgsl).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceKind {
    /// Linear radiance (Rgba32Float): × exposure, clamped, sRGB-encoded.
    Radiance = 0,
    /// A [0, 1] value in the red channel (S_l, a debug AOV scaled to its range): grey, as
    /// `write_visibility_png` writes S_l.
    Grey = 1,
    /// Already the target's encoded colours (the held frame).
    Encoded = 2,
    /// Encoded colours with premultiplied alpha, blended over the target (the cached panel).
    Overlay = 3,
}

impl SourceKind {
    const ALL: [SourceKind; 4] = [SourceKind::Radiance, SourceKind::Grey, SourceKind::Encoded, SourceKind::Overlay];

    fn wgsl_name(self) -> &'static str {
        match self {
            SourceKind::Radiance => "VIEW_RADIANCE",
            SourceKind::Grey => "VIEW_GREY",
            SourceKind::Encoded => "VIEW_ENCODED",
            SourceKind::Overlay => "VIEW_OVERLAY",
        }
    }
}

/// `Blit` in blit.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuBlit {
    origin: [i32; 2],
    exposure: f32,
    mode: u32,
    split: i32,
    _pad: [u32; 3],
}

impl GpuBlit {
    fn to_gpu(origin: [u32; 2], source: &Source) -> GpuBlit {
        let split = source.split.as_ref().map_or(i32::MAX, |(_, x)| *x as i32);
        GpuBlit { origin: [origin[0] as i32, origin[1] as i32], exposure: source.exposure, mode: source.kind as u32, split, _pad: [0; 3] }
    }
}

const BLIT_WGSL: &str = include_str!("blit.wgsl");

/// The blit pass for one target format.
pub struct Display {
    pub format: wgpu::TextureFormat,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    /// `Overlay` sources, blended.
    overlay: wgpu::RenderPipeline,
    /// [`srgb8_thresholds`], binding 3.
    thresholds: wgpu::Buffer,
    /// The last frame shown, encoded, at its own size.
    held: Option<(wgpu::Texture, wgpu::TextureView)>,
}

/// The composed WGSL of the blit (for validation).
pub fn source() -> String {
    let kinds: Vec<(&str, Value)> = SourceKind::ALL.iter().map(|&k| (k.wgsl_name(), Value::U32(k as u32))).collect();
    [penumbra_gpu::FULLSCREEN_WGSL, &penumbra_gpu::wgsl::constants(&kinds), BLIT_WGSL].join("\n")
}

/// One draw of the viewport: a source texture, what it holds, the exposure.
#[derive(Clone)]
pub struct Source {
    pub view: wgpu::TextureView,
    pub kind: SourceKind,
    pub exposure: f32,
    /// Split view: the other technique's texture, shown from this viewport column on.
    pub split: Option<(wgpu::TextureView, u32)>,
}

/// Where the viewport lies in the window, in pixels, and what it shows.
#[derive(Clone)]
pub struct Viewport {
    pub source: Source,
    pub origin: [u32; 2],
    pub size: [u32; 2],
}

impl Display {
    pub fn new(gpu: &GpuContext, format: wgpu::TextureFormat) -> Display {
        let device = &gpu.device;
        let stages = wgpu::ShaderStages::FRAGMENT;
        let texture = |binding| layout::float_texture(binding, stages, wgpu::TextureViewDimension::D2);
        let layout = layout::bind_group_layout(device, "viewport blit", &[layout::uniform(0, stages), texture(1), texture(2), layout::uniform(3, stages)]);
        let thresholds = penumbra_gpu::uniform_buffer(device, "sRGB level thresholds", &srgb8_thresholds());
        let module = penumbra_gpu::shader_module(device, "viewport blit", &source());
        let pipeline = |label, blend| {
            let targets = [Some(wgpu::ColorTargetState { format, blend, write_mask: wgpu::ColorWrites::ALL })];
            penumbra_gpu::fullscreen_pipeline(device, &penumbra_gpu::Fullscreen { label, module: &module, fragment: "fs_blit", groups: &[Some(&layout)], targets: &targets, constants: &[] })
        };
        // egui draws premultiplied alpha.
        let (overlay, pipeline) = (pipeline("panel overlay", Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING)), pipeline("viewport blit", None));
        Display { format, layout, pipeline, overlay, thresholds, held: None }
    }

    /// Records the blit of `source` into `pass`, its top-left texel at `origin` (pixels) of the
    /// pass's target, drawn over `size` pixels.
    pub fn draw(&self, gpu: &GpuContext, pass: &mut wgpu::RenderPass<'_>, source: &Source, origin: [u32; 2], size: [u32; 2]) {
        self.draw_clipped(gpu, pass, source, origin, size, None);
    }

    /// [`Display::draw`] limited to `clip` (x, y, width, height in pixels).
    pub fn draw_clipped(&self, gpu: &GpuContext, pass: &mut wgpu::RenderPass<'_>, source: &Source, origin: [u32; 2], size: [u32; 2], clip: Option<[u32; 4]>) {
        let uniform = penumbra_gpu::uniform_buffer(&gpu.device, "viewport blit", &GpuBlit::to_gpu(origin, source));
        let right = source.split.as_ref().map_or(&source.view, |(view, _)| view);
        let group = layout::bind_group(&gpu.device, "viewport blit", &self.layout, &[uniform.as_entire_binding(), wgpu::BindingResource::TextureView(&source.view), wgpu::BindingResource::TextureView(right), self.thresholds.as_entire_binding()]);
        pass.set_viewport(origin[0] as f32, origin[1] as f32, size[0] as f32, size[1] as f32, 0.0, 1.0);
        pass.set_pipeline(if source.kind == SourceKind::Overlay { &self.overlay } else { &self.pipeline });
        pass.set_bind_group(0, &group, &[]);
        if let Some([x, y, w, h]) = clip {
            pass.set_scissor_rect(x, y, w, h);
        }
        pass.draw(0..3, 0..1);
        if clip.is_some() {
            pass.set_scissor_rect(origin[0], origin[1], size[0], size[1]);
        }
    }

    /// `source` drawn alone into a texture of `size` of the target format, as RGBA8 rows top
    /// to bottom: the viewport screenshot, and the held frame.
    fn draw_to_texture(&self, gpu: &GpuContext, source: &Source, size: [u32; 2], usage: wgpu::TextureUsages) -> wgpu::Texture {
        let texture = penumbra_gpu::texture_2d(&gpu.device, "viewport", size, 1, self.format, wgpu::TextureUsages::RENDER_ATTACHMENT | usage);
        let view = texture.create_view(&Default::default());
        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewport") });
        {
            let mut pass = penumbra_gpu::color_pass(&mut encoder, "viewport", &view, wgpu::Color::BLACK, None);
            self.draw(gpu, &mut pass, source, [0, 0], size);
        }
        gpu.queue.submit([encoder.finish()]);
        texture
    }

    /// The viewport alone at `size`, as RGBA8 rows top to bottom.
    pub fn screenshot(&self, gpu: &GpuContext, source: &Source, size: [u32; 2]) -> anyhow::Result<Vec<u8>> {
        let texture = self.draw_to_texture(gpu, source, size, wgpu::TextureUsages::COPY_SRC);
        read_rgba8(gpu, &texture, self.format)
    }

    /// Encodes `source` into the held frame, which the window shows: encoded once per new
    /// image rather than every window frame, and kept when the renderer goes (a failed
    /// rebuild leaves it on screen).
    pub fn hold(&mut self, gpu: &GpuContext, source: &Source, size: [u32; 2]) {
        let reuse = self.held.as_ref().is_some_and(|(t, _)| [t.width(), t.height()] == size);
        if !reuse {
            // Drawn, or copied, into the window.
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
            let texture = penumbra_gpu::texture_2d(&gpu.device, "held frame", size, 1, self.format, usage);
            let view = texture.create_view(&Default::default());
            self.held = Some((texture, view));
        }
        let (_, view) = self.held.as_ref().expect("made above");
        let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("held frame") });
        {
            let mut pass = penumbra_gpu::color_pass(&mut encoder, "held frame", view, wgpu::Color::BLACK, None);
            self.draw(gpu, &mut pass, source, [0, 0], size);
        }
        gpu.queue.submit([encoder.finish()]);
    }

    /// The held frame, to draw as it is, with its size.
    pub fn held(&self) -> Option<(Source, [u32; 2])> {
        self.held.as_ref().map(|(t, view)| (Source { view: view.clone(), kind: SourceKind::Encoded, exposure: 1.0, split: None }, [t.width(), t.height()]))
    }
}

/// For each 8-bit level b in 1..=255 the least f32 that `penumbra_metrics::linear_to_srgb8`
/// encodes as b or more (entry 0 is 0): the encoding is monotonic, so a value's level is the
/// number of thresholds at or below it, and blit.wgsl finds it by binary search, exactly the
/// CPU's levels whatever the GPU's pow() would round to.
pub fn srgb8_thresholds() -> [[f32; 4]; 64] {
    let mut thresholds = [0.0f32; 256];
    for (level, threshold) in thresholds.iter_mut().enumerate().skip(1) {
        // Non-negative floats order like their bits: bisect on the bits of [0, 1].
        let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if (penumbra_metrics::linear_to_srgb8(f32::from_bits(mid)) as usize) < level { lo = mid + 1 } else { hi = mid }
        }
        *threshold = f32::from_bits(lo);
    }
    let mut rows = [[0.0; 4]; 64];
    for (i, t) in thresholds.iter().enumerate() {
        rows[i / 4][i % 4] = *t;
    }
    rows
}

/// A texture of an 8-bit RGBA or BGRA format read back as RGBA8.
pub fn read_rgba8(gpu: &GpuContext, texture: &wgpu::Texture, format: wgpu::TextureFormat) -> anyhow::Result<Vec<u8>> {
    let mut bytes = penumbra_gpu::read_texture_layer(gpu, texture, 0, 4)?;
    match format {
        wgpu::TextureFormat::Rgba8Unorm => {}
        wgpu::TextureFormat::Bgra8Unorm => bytes.chunks_exact_mut(4).for_each(|p| p.swap(0, 2)),
        other => anyhow::bail!("cannot read back a {other:?} screenshot"),
    }
    Ok(bytes)
}

/// The window format the blit and egui draw into: 8-bit unorm, not sRGB, so that the blit
/// stores its own sRGB encoding (the PNG's) and egui blends in gamma space as it expects.
pub fn surface_format(formats: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
    [wgpu::TextureFormat::Bgra8Unorm, wgpu::TextureFormat::Rgba8Unorm].into_iter().find(|f| formats.contains(f))
}

#[cfg(test)]
mod tests {
    /// The level a value gets from the thresholds, as blit.wgsl searches them.
    fn level(thresholds: &[[f32; 4]; 64], linear: f32) -> u8 {
        let t = |l: usize| thresholds[l / 4][l % 4];
        if !(linear >= t(1)) {
            return 0;
        }
        let mut level = 1;
        let mut step = 128;
        while step > 0 {
            if level + step <= 255 && t(level + step) <= linear {
                level += step;
            }
            step /= 2;
        }
        level as u8
    }

    #[test]
    fn the_threshold_search_is_the_cpu_encoding() {
        let thresholds = super::srgb8_thresholds();
        let flat: Vec<f32> = thresholds.iter().flatten().copied().collect();
        // Every threshold and its neighbours, and a sweep of values across the range.
        let mut values: Vec<f32> = flat.iter().flat_map(|&t| [f32::from_bits(t.to_bits().saturating_sub(1)), t, f32::from_bits(t.to_bits() + 1)]).collect();
        values.extend((0..=200_000).map(|i| i as f32 / 100_000.0 - 0.5));
        values.extend([f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 1e-40, 1.0, 1.0000001]);
        for v in values {
            assert_eq!(level(&thresholds, v), penumbra_metrics::linear_to_srgb8(v), "{v:e}");
        }
    }

    #[test]
    fn the_blit_validates_with_naga() {
        let source = super::source();
        let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
    }
}
