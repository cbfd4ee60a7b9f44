//! The window: winit's event loop pumped by the viewer's own loop (so the renderer and the
//! technique, which borrow the scene, live on that loop's stack rather than in a callback's
//! state), the wgpu surface on penumbra's own device, and egui drawn over the viewport.

use crate::display::{Display, Viewport};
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
        config.usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        gpu.scoped(|| surface.configure(&gpu.device, &config))?;
        let egui = egui::Context::default();
        let max_texture_side = gpu.device.limits().max_texture_dimension_2d as usize;
        let egui_input = egui_winit::State::new(egui.clone(), egui::ViewportId::ROOT, &window, Some(window.scale_factor() as f32), None, Some(max_texture_side));
        let egui_renderer = egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        let display = Display::new(gpu, format);
        Ok(Window { event_loop, handler, window, surface, config, egui, egui_input, egui_renderer, display, close_requested: false })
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

    /// Draws `source` into the viewport and `ui` over the whole of `target` (`size` pixels).
    fn paint(&mut self, gpu: &GpuContext, target: &wgpu::TextureView, size: [u32; 2], viewport: Option<&Viewport>, ui: &Ui) {
        let device = &gpu.device;
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: size, pixels_per_point: ui.pixels_per_point };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer") });
        let callbacks = self.egui_renderer.update_buffers(device, &gpu.queue, &mut encoder, &ui.jobs, &screen);
        {
            let mut pass = penumbra_gpu::color_pass(&mut encoder, "viewer", target, wgpu::Color::BLACK, None).forget_lifetime();
            if let Some(viewport) = viewport {
                self.display.draw(gpu, &mut pass, &viewport.source, viewport.origin, viewport.size);
            }
            pass.set_viewport(0.0, 0.0, size[0] as f32, size[1] as f32, 0.0, 1.0);
            self.egui_renderer.render(&mut pass, &ui.jobs, &screen);
        }
        gpu.queue.submit(callbacks.into_iter().chain([encoder.finish()]));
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

    /// Paints and presents one frame; the UI's textures are freed after.
    pub fn present(&mut self, gpu: &GpuContext, viewport: Option<&Viewport>, mut ui: Ui) -> anyhow::Result<()> {
        self.update_textures(gpu, &mut ui);
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame) | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => frame,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(self.free(ui)),
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(&gpu.device, &self.config);
                return Ok(self.free(ui));
            }
            other @ (wgpu::CurrentSurfaceTexture::Lost | wgpu::CurrentSurfaceTexture::Validation) => anyhow::bail!("the window's surface failed: {other:?}"),
        };
        let view = frame.texture.create_view(&Default::default());
        let size = [frame.texture.width(), frame.texture.height()];
        self.paint(gpu, &view, size, viewport, &ui);
        gpu.queue.present(frame);
        self.free(ui);
        Ok(())
    }

    /// The window with its panels as the next frame would show it, as RGBA8 rows.
    pub fn screenshot_ui(&mut self, gpu: &GpuContext, viewport: Option<&Viewport>, ui: &mut Ui) -> anyhow::Result<(Vec<u8>, [u32; 2])> {
        self.update_textures(gpu, ui);
        let size = self.size();
        let texture = penumbra_gpu::texture_2d(&gpu.device, "window screenshot", size, 1, self.display.format, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
        self.paint(gpu, &texture.create_view(&Default::default()), size, viewport, ui);
        Ok((crate::display::read_rgba8(gpu, &texture, self.display.format)?, size))
    }

    fn free(&mut self, mut ui: Ui) {
        for id in std::mem::take(&mut ui.textures.free) {
            self.egui_renderer.free_texture(&id);
        }
        ui.textures.clear();
    }
}
