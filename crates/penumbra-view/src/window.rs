//! The window: winit's event loop pumped by the viewer's own loop (so the renderer and the
//! technique, which borrow the scene, live on that loop's stack rather than in a callback's
//! state), the wgpu surface on penumbra's own device, and egui drawn over the viewport.

use crate::display::{Display, Source, SourceKind, Viewport};
use std::hash::{Hash, Hasher};
use anyhow::{Context, anyhow};
use penumbra_gpu::GpuContext;
use penumbra_gpu::wgpu;
use std::sync::Arc;
use std::time::Duration;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::platform::pump_events::{EventLoopExtPumpEvents, PumpStatus};
use winit::window::{Window as WinitWindow, WindowAttributes, WindowId};

/// Collects what winit reports between two viewer frames.
struct Handler {
    attributes: WindowAttributes,
    window: Option<Arc<WinitWindow>>,
    create_error: Option<String>,
    events: Vec<WindowEvent>,
}

impl ApplicationHandler for Handler {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() && self.create_error.is_none() {
            match event_loop.create_window(self.attributes.clone()) {
                Ok(window) => self.window = Some(Arc::new(window)),
                Err(e) => self.create_error = Some(e.to_string()),
            }
        }
    }

    fn window_event(&mut self, _: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        self.events.push(event);
    }
}

/// The panel as last drawn by egui, premultiplied, window-sized: drawn again only when egui's
/// output changes (on llvmpipe egui's pass cost a 1280×720 viewer a sixth of its frame).
struct UiCache {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    /// Of the tessellated output it holds, and the window size.
    hash: u64,
}

/// One egui pass's output, ready to paint.
pub struct Ui {
    jobs: Vec<egui::ClippedPrimitive>,
    textures: egui::TexturesDelta,
    pixels_per_point: f32,
}

pub struct Window {
    event_loop: EventLoop<()>,
    handler: Handler,
    pub window: Arc<WinitWindow>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    pub egui: egui::Context,
    egui_input: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    pub display: Display,
    ui_cache: Option<UiCache>,
    pub close_requested: bool,
}

impl Window {
    /// Opens the display (an error, not a panic, without one) and a window of `inner_size`
    /// physical pixels.
    pub fn open_event_loop() -> anyhow::Result<EventLoop<()>> {
        EventLoop::new().map_err(|e| anyhow!("cannot open a window: {e} (penumbra view needs a display: set DISPLAY, or run it under Xvfb)"))
    }

    pub fn new(mut event_loop: EventLoop<()>, gpu: &GpuContext, title: &str, inner_size: [u32; 2]) -> anyhow::Result<Window> {
        let attributes = WinitWindow::default_attributes()
            .with_title(title)
            .with_inner_size(winit::dpi::PhysicalSize::new(inner_size[0], inner_size[1]));
        let mut handler = Handler { attributes, window: None, create_error: None, events: Vec::new() };
        // The window is made in `resumed`, on the first pumps.
        for _ in 0..100 {
            if let PumpStatus::Exit(code) = event_loop.pump_app_events(Some(Duration::from_millis(10)), &mut handler) {
                anyhow::bail!("the window system closed the event loop (status {code})");
            }
            if handler.window.is_some() || handler.create_error.is_some() {
                break;
            }
        }
        if let Some(e) = handler.create_error.take() {
            anyhow::bail!("cannot open a window: {e}");
        }
        let window = handler.window.clone().context("the window system made no window")?;
        let surface = gpu.instance().create_surface(window.clone()).map_err(|e| anyhow!("cannot draw into the window: {e}"))?;
        let capabilities = surface.get_capabilities(gpu.adapter());
        let format = crate::display::surface_format(&capabilities.formats)
            .with_context(|| format!("{} cannot present to this window in an 8-bit unorm format (it offers {:?})", gpu.describe(), capabilities.formats))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(gpu.adapter(), size.width.max(1), size.height.max(1))
            .with_context(|| format!("{} cannot present to this window", gpu.describe()))?;
        config.format = format;
        // Frames as fast as they render: the viewer reports its frame rate.
        config.present_mode = wgpu::PresentMode::AutoNoVsync;
        // Copies into the window image (where the surface allows them) are memcpys on a
        // software rasteriser, where a full-window shader pass costs milliseconds.
        config.usage = wgpu::TextureUsages::RENDER_ATTACHMENT | (capabilities.usages & wgpu::TextureUsages::COPY_DST);
        gpu.scoped(|| surface.configure(&gpu.device, &config))?;
        let egui = egui::Context::default();
        let max_texture_side = gpu.device.limits().max_texture_dimension_2d as usize;
        let egui_input = egui_winit::State::new(egui.clone(), egui::ViewportId::ROOT, &window, Some(window.scale_factor() as f32), None, Some(max_texture_side));
        let egui_renderer = egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        let display = Display::new(gpu, format);
        Ok(Window { event_loop, handler, window, surface, config, egui, egui_input, egui_renderer, display, ui_cache: None, close_requested: false })
    }

    /// Hands winit's pending events to egui; waits up to `wait` for one when there is nothing
    /// to render.
    pub fn pump(&mut self, gpu: &GpuContext, wait: Duration) {
        if let PumpStatus::Exit(_) = self.event_loop.pump_app_events(Some(wait), &mut self.handler) {
            self.close_requested = true;
        }
        for event in std::mem::take(&mut self.handler.events) {
            match &event {
                WindowEvent::CloseRequested | WindowEvent::Destroyed => self.close_requested = true,
                WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                    self.config.width = size.width;
                    self.config.height = size.height;
                    self.surface.configure(&gpu.device, &self.config);
                }
                _ => {}
            }
            let _ = self.egui_input.on_window_event(&self.window, &event);
        }
    }

    /// One egui pass over the whole window.
    pub fn run_ui(&mut self, mut draw: impl FnMut(&mut egui::Ui)) -> Ui {
        let input = self.egui_input.take_egui_input(&self.window);
        let output = self.egui.run_ui(input, |ui| draw(ui));
        self.egui_input.handle_platform_output(&self.window, output.platform_output);
        let jobs = self.egui.tessellate(output.shapes, output.pixels_per_point);
        Ui { jobs, textures: output.textures_delta, pixels_per_point: output.pixels_per_point }
    }

    /// The window's size in physical pixels.
    pub fn size(&self) -> [u32; 2] {
        [self.config.width, self.config.height]
    }

    /// Uploads the font atlas and images the UI pass changed (once, whether or not the frame is
    /// presented).
    fn update_textures(&mut self, gpu: &GpuContext, ui: &mut Ui) {
        for (id, deltas) in std::mem::take(&mut ui.textures.set) {
            for delta in &deltas {
                self.egui_renderer.update_texture(&gpu.device, &gpu.queue, id, delta);
            }
        }
    }

    /// The viewport, then the panel from its cache, redrawn by egui into the cache only when
    /// its output changed.
    fn paint_cached(&mut self, gpu: &GpuContext, target_texture: &wgpu::Texture, size: [u32; 2], viewport: Option<&Viewport>, ui: &Ui, textures_changed: bool) {
        let target = &target_texture.create_view(&Default::default());
        let hash = ui_hash(ui, size);
        let device = &gpu.device;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer") });
        let mut callbacks = Vec::new();
        if textures_changed || self.ui_cache.as_ref().is_none_or(|c| c.hash != hash) {
            let reuse = self.ui_cache.as_ref().is_some_and(|c| [c.texture.width(), c.texture.height()] == size);
            if !reuse {
                let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
                let texture = penumbra_gpu::texture_2d(device, "panel cache", size, 1, self.display.format, usage);
                let view = texture.create_view(&Default::default());
                self.ui_cache = Some(UiCache { texture, view, hash });
            }
            let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: size, pixels_per_point: ui.pixels_per_point };
            callbacks = self.egui_renderer.update_buffers(device, &gpu.queue, &mut encoder, &ui.jobs, &screen);
            let cache = self.ui_cache.as_mut().expect("made above");
            cache.hash = hash;
            let mut pass = penumbra_gpu::color_pass(&mut encoder, "panel", &cache.view, wgpu::Color::TRANSPARENT, None).forget_lifetime();
            self.egui_renderer.render(&mut pass, &ui.jobs, &screen);
        }
        let bounds = ui_bounds(ui, size);
        // An encoded viewport (the held frame) is already the window's pixels.
        let copies = target_texture.usage().contains(wgpu::TextureUsages::COPY_DST) && viewport.is_none_or(|v| v.source.kind == SourceKind::Encoded);
        // The panel strip left of the viewport is the cache's own (opaque) pixels; egui's
        // pixels over the viewport (popups, the panel's edge) are blended over it.
        let strip = viewport.map_or(0, |v| v.origin[0]);
        {
            let mut pass = penumbra_gpu::color_pass(&mut encoder, "viewer", target, wgpu::Color::BLACK, None);
            if !copies && let Some(viewport) = viewport {
                self.display.draw(gpu, &mut pass, &viewport.source, viewport.origin, viewport.size);
            }
        }
        if copies {
            if let Some(viewport) = viewport {
                copy_region(&mut encoder, viewport.source.view.texture(), target_texture, [0, 0], viewport.origin, viewport.size);
            }
            if let Some(cache) = &self.ui_cache
                && strip > 0
            {
                copy_region(&mut encoder, &cache.texture, target_texture, [0, 0], [0, 0], [strip, size[1]]);
            }
        }
        if let (Some(cache), Some([x, y, w, h])) = (&self.ui_cache, bounds) {
            // With copies, only what lies right of the strip still needs drawing.
            let x0 = if copies { x.max(strip) } else { x };
            if x + w > x0 {
                let mut pass = encoder
                    .begin_render_pass(&wgpu::RenderPassDescriptor {
                        label: Some("panel overlay"),
                        color_attachments: &[Some(penumbra_gpu::color_attachment(target, wgpu::LoadOp::Load))],
                        depth_stencil_attachment: None,
                        timestamp_writes: None,
                        occlusion_query_set: None,
                        multiview_mask: None,
                    });
                let panel = Source { view: cache.view.clone(), kind: SourceKind::Overlay, exposure: 1.0, split: None };
                self.display.draw_clipped(gpu, &mut pass, &panel, [0, 0], size, Some([x0, y, x + w - x0, h]));
            }
        }
        gpu.queue.submit(callbacks.into_iter().chain([encoder.finish()]));
    }

    /// Paints and presents one frame; the UI's textures are freed after.
    pub fn present(&mut self, gpu: &GpuContext, viewport: Option<&Viewport>, mut ui: Ui) -> anyhow::Result<()> {
        let textures_changed = !ui.textures.set.is_empty();
        self.update_textures(gpu, &mut ui);
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame) | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => frame,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                self.free(ui);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(&gpu.device, &self.config);
                self.free(ui);
                return Ok(());
            }
            other @ (wgpu::CurrentSurfaceTexture::Lost | wgpu::CurrentSurfaceTexture::Validation) => anyhow::bail!("the window's surface failed: {other:?}"),
        };
        let size = [frame.texture.width(), frame.texture.height()];
        // A pass the device refuses is an error, not a black window.
        gpu.scoped(|| self.paint_cached(gpu, &frame.texture, size, viewport, &ui, textures_changed))?;
        gpu.queue.present(frame);
        self.free(ui);
        Ok(())
    }

    /// The window with its panels as the next frame would show it, as RGBA8 rows.
    pub fn screenshot_ui(&mut self, gpu: &GpuContext, viewport: Option<&Viewport>, ui: &mut Ui) -> anyhow::Result<(Vec<u8>, [u32; 2])> {
        let textures_changed = !ui.textures.set.is_empty();
        self.update_textures(gpu, ui);
        let size = self.size();
        // The window image's usages, so the screenshot is painted as the window is.
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC | (self.config.usage & wgpu::TextureUsages::COPY_DST);
        let texture = penumbra_gpu::texture_2d(&gpu.device, "window screenshot", size, 1, self.display.format, usage);
        gpu.scoped(|| self.paint_cached(gpu, &texture, size, viewport, ui, textures_changed))?;
        Ok((crate::display::read_rgba8(gpu, &texture, self.display.format)?, size))
    }

    fn free(&mut self, mut ui: Ui) {
        for id in std::mem::take(&mut ui.textures.free) {
            self.egui_renderer.free_texture(&id);
        }
        ui.textures.clear();
    }
}

/// A hash of everything egui drew (and the window size): equal hashes, the same panel.
fn ui_hash(ui: &Ui, size: [u32; 2]) -> u64 {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    (size, ui.pixels_per_point.to_bits(), ui.jobs.len()).hash(&mut hasher);
    for job in &ui.jobs {
        let r = job.clip_rect;
        [r.min.x, r.min.y, r.max.x, r.max.y].map(f32::to_bits).hash(&mut hasher);
        match &job.primitive {
            egui::epaint::Primitive::Mesh(mesh) => {
                mesh.texture_id.hash(&mut hasher);
                bytemuck::cast_slice::<egui::epaint::Vertex, u8>(&mesh.vertices).hash(&mut hasher);
                mesh.indices.hash(&mut hasher);
            }
            egui::epaint::Primitive::Clear(rect) => [rect.min.x, rect.min.y, rect.max.x, rect.max.y].map(f32::to_bits).hash(&mut hasher),
            // No paint callbacks in the viewer's panel; redraw if one ever appears.
            egui::epaint::Primitive::Callback(_) => std::time::Instant::now().hash(&mut hasher),
        }
    }
    hasher.finish()
}

/// The pixels egui drew on (its meshes' bounds within their clip rects), as x, y, w, h: the
/// panel, and any popup over the viewport.
fn ui_bounds(ui: &Ui, size: [u32; 2]) -> Option<[u32; 4]> {
    let mut bounds = egui::Rect::NOTHING;
    for job in &ui.jobs {
        if let egui::epaint::Primitive::Mesh(mesh) = &job.primitive {
            let mesh_bounds = mesh.vertices.iter().fold(egui::Rect::NOTHING, |r, v| r.union(egui::Rect::from_min_max(v.pos, v.pos)));
            bounds = bounds.union(mesh_bounds.intersect(job.clip_rect));
        }
    }
    if !bounds.is_positive() {
        return None;
    }
    let ppp = ui.pixels_per_point;
    let (x0, y0) = (((bounds.min.x * ppp).floor().max(0.0) as u32).min(size[0]), ((bounds.min.y * ppp).floor().max(0.0) as u32).min(size[1]));
    let (x1, y1) = (((bounds.max.x * ppp).ceil().max(0.0) as u32).min(size[0]), ((bounds.max.y * ppp).ceil().max(0.0) as u32).min(size[1]));
    (x1 > x0 && y1 > y0).then_some([x0, y0, x1 - x0, y1 - y0])
}

/// Copies `size` texels from `from` at `src` to `to` at `dst`, clipped to both textures.
fn copy_region(encoder: &mut wgpu::CommandEncoder, from: &wgpu::Texture, to: &wgpu::Texture, src: [u32; 2], dst: [u32; 2], size: [u32; 2]) {
    let width = size[0].min(from.width().saturating_sub(src[0])).min(to.width().saturating_sub(dst[0]));
    let height = size[1].min(from.height().saturating_sub(src[1])).min(to.height().saturating_sub(dst[1]));
    if width == 0 || height == 0 {
        return;
    }
    let at = |texture, [x, y]: [u32; 2]| wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d { x, y, z: 0 }, aspect: wgpu::TextureAspect::All };
    encoder.copy_texture_to_texture(at(from, src), at(to, dst), wgpu::Extent3d { width, height, depth_or_array_layers: 1 });
}
