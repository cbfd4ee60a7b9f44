//! The wgpu device every pass runs on, chosen headless (no window, no surface).

use crate::GpuError;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// Optional features penumbra uses when the adapter has them; nothing here is required.
const WANTED_FEATURES: wgpu::Features = wgpu::Features::TIMESTAMP_QUERY
    .union(wgpu::Features::DEPTH_CLIP_CONTROL)
    .union(wgpu::Features::FLOAT32_FILTERABLE)
    .union(wgpu::Features::DEPTH32FLOAT_STENCIL8)
    .union(wgpu::Features::PRIMITIVE_INDEX)
    .union(wgpu::Features::FLOAT32_BLENDABLE);

/// The adapter, device and queue, plus what the frame needs to know about them.
pub struct GpuContext {
    pub adapter_info: wgpu::AdapterInfo,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// GPU timestamp queries work on this device (else timings fall back to wall clock).
    pub has_timestamps: bool,
    /// Kept for a window's surface (the viewer): it must come from the device's own instance
    /// and be configured for its adapter.
    instance: wgpu::Instance,
    adapter: wgpu::Adapter,
    /// Why the device was lost, once it is (its lost callback writes it).
    lost: Arc<Mutex<Option<String>>>,
    /// The most GPU memory seen held (see [`GpuContext::peak_memory_bytes`]).
    peak_memory: AtomicU64,
}

impl GpuContext {
    /// Picks an adapter (honouring `WGPU_BACKEND`, e.g. `vulkan` or `gl`, and
    /// `WGPU_ADAPTER_NAME`, a case-insensitive substring of the adapter's name), preferring real
    /// GPUs over software ones and native APIs over GL, and opens a device on it.
    pub fn new() -> Result<Self, GpuError> {
        pollster::block_on(Self::new_async(None))
    }

    /// [`GpuContext::new`] with the device's limits those of the adapter as `lower` changes them,
    /// kept at or below the adapter's: a device like a smaller GPU, the tests' way to make a
    /// technique's requests exceed what the device allows.
    pub fn with_limits(lower: impl Fn(&mut wgpu::Limits)) -> Result<Self, GpuError> {
        pollster::block_on(Self::new_async(Some(&lower)))
    }

    async fn new_async(lower: Option<&dyn Fn(&mut wgpu::Limits)>) -> Result<Self, GpuError> {
        // Native APIs first, GL only when they offer no adapter (or WGPU_BACKEND asks for it):
        // starting GL where it has no driver logs EGL errors on every run.
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
        if std::env::var_os("WGPU_BACKEND").is_none() {
            descriptor.backends = wgpu::Backends::PRIMARY;
        }
        let mut instance = wgpu::Instance::new(descriptor.with_env());
        let mut adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
        if adapters.is_empty() && std::env::var_os("WGPU_BACKEND").is_none() {
            let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
            descriptor.backends = wgpu::Backends::SECONDARY;
            instance = wgpu::Instance::new(descriptor.with_env());
            adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
        }
        if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
            let wanted = wanted.to_lowercase();
            let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&wanted));
            if adapters.is_empty() {
                return Err(GpuError::NoAdapter(format!(
                    "WGPU_ADAPTER_NAME={wanted} matches none of the adapters found: [{}]",
                    names.join(", ")
                )));
            }
        }
        // Adapters below WebGPU's baseline (GL on llvmpipe, old GLES drivers) cannot render
        // to the G-buffer's float targets; say so instead of failing in the first frame.
        let unable: Vec<String> = adapters
            .iter()
            .filter(|a| !a.get_downlevel_capabilities().is_webgpu_compliant())
            .map(|a| format!("{} ({:?})", a.get_info().name, a.get_info().backend))
            .collect();
        adapters.retain(|a| a.get_downlevel_capabilities().is_webgpu_compliant());
        if adapters.is_empty() && !unable.is_empty() {
            return Err(GpuError::NoAdapter(format!(
                "no GPU adapter found that penumbra can use: [{}] lack WebGPU's baseline (float render \
                 targets, compute); on Linux without a GPU install mesa-vulkan-drivers \
                 (apt-get install mesa-vulkan-drivers), or check WGPU_BACKEND",
                unable.join(", ")
            )));
        }
        adapters.sort_by_key(|a| adapter_rank(&a.get_info()));
        let adapter = adapters.into_iter().next().ok_or_else(|| {
            GpuError::NoAdapter(
                "no GPU adapter found; on Linux without a GPU install mesa-vulkan-drivers \
                 (apt-get install mesa-vulkan-drivers), or check WGPU_BACKEND"
                    .to_string(),
            )
        })?;
        let adapter_info = adapter.get_info();
        let features = adapter.features() & WANTED_FEATURES;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("penumbra"),
                required_features: features,
                // The G-buffer needs more colour-attachment bytes per sample than WebGPU's
                // default 32; ask for everything the adapter offers.
                required_limits: match lower {
                    Some(lower) => {
                        let mut limits = adapter.limits();
                        lower(&mut limits);
                        limits.or_worse_values_from(&adapter.limits())
                    }
                    None => adapter.limits(),
                },
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::Device(format!("{} ({:?}): {e}", adapter_info.name, adapter_info.backend)))?;
        // Errors are collected with error scopes around each frame; anything that escapes one
        // is logged instead of aborting the process.
        device.on_uncaptured_error(Arc::new(|e| log::error!("wgpu: {e}")));
        let lost = Arc::new(Mutex::new(None));
        let lost_by_callback = Arc::clone(&lost);
        device.set_device_lost_callback(move |reason, message| {
            let reason = match reason {
                wgpu::DeviceLostReason::Destroyed => "destroyed".to_string(),
                wgpu::DeviceLostReason::Unknown => "the driver lost it".to_string(),
            };
            *lost_by_callback.lock().unwrap_or_else(|e| e.into_inner()) = Some(if message.is_empty() { reason } else { format!("{reason}: {message}") });
        });
        log::info!("GPU: {} ({:?}, {:?})", adapter_info.name, adapter_info.backend, adapter_info.device_type);
        Ok(GpuContext {
            adapter_info,
            has_timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            device,
            queue,
            instance,
            adapter,
            lost,
            peak_memory: AtomicU64::new(0),
        })
    }

    /// The instance the device was opened on, to make a window's surface with.
    pub fn instance(&self) -> &wgpu::Instance {
        &self.instance
    }

    /// The adapter the device was opened on, to ask a surface what it supports.
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.adapter
    }

    /// One line naming the device, for logs and reports.
    pub fn describe(&self) -> String {
        let i = &self.adapter_info;
        format!("{} ({:?}, {:?}, driver {} {})", i.name, i.backend, i.device_type, i.driver, i.driver_info)
    }

    /// Checks an image size against the device before anything is allocated.
    pub fn check_image_size(&self, width: u32, height: u32) -> Result<(), GpuError> {
        let max = self.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(GpuError::ImageSize { width, height, max });
        }
        Ok(())
    }

    /// Runs `f` with validation and out-of-memory errors captured, returning them as errors.
    pub fn scoped<T>(&self, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        self.scoped_as("GPU work", f)
    }

    /// [`GpuContext::scoped`], its errors naming `what` (a pass, a technique's setup): out of
    /// memory as [`GpuError::OutOfMemory`], a lost device as [`GpuError::DeviceLost`], anything
    /// else wgpu refused as [`GpuError::Validation`]. Scopes nest: the innermost names the error.
    pub fn scoped_as<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        self.check_device(what)?;
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let validation = pollster::block_on(validation.pop());
        let oom = pollster::block_on(oom.pop());
        // A lost device fails every call after it: the loss is the error to report. Its
        // callback runs when the device is polled; a poll that does not wait lets it run here.
        let _ = self.device.poll(wgpu::PollType::Poll);
        self.check_device(what)?;
        self.peak_memory.fetch_max(self.memory_bytes(), Ordering::Relaxed);
        match (oom, validation) {
            (Some(e), _) => Err(GpuError::OutOfMemory { what: what.to_string(), message: error_text(&e) }),
            (None, Some(e)) => Err(GpuError::Validation(format!("{what}: {}", error_text(&e)))),
            (None, None) => Ok(out),
        }
    }

    /// The GPU memory wgpu-hal holds now for buffers and textures, in bytes (what it allocated
    /// for them, alignment and all; on lavapipe this is host memory, part of the resident set).
    pub fn memory_bytes(&self) -> u64 {
        let hal = self.device.get_internal_counters().hal;
        (hal.buffer_memory.read().max(0) + hal.texture_memory.read().max(0)) as u64
    }

    /// The most [`GpuContext::memory_bytes`] seen at the end of a scope ([`GpuContext::scoped_as`]:
    /// every labelled pass, every technique's build), or now if more.
    pub fn peak_memory_bytes(&self) -> u64 {
        self.peak_memory.fetch_max(self.memory_bytes(), Ordering::Relaxed).max(self.memory_bytes())
    }

    /// An error naming `what` when the device has been lost.
    pub fn check_device(&self, what: &str) -> Result<(), GpuError> {
        match &*self.lost.lock().unwrap_or_else(|e| e.into_inner()) {
            Some(reason) => Err(GpuError::DeviceLost { what: what.to_string(), reason: reason.clone() }),
            None => Ok(()),
        }
    }

    /// Blocks until the GPU has finished all submitted work.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        self.wait_idle_as("waiting for the GPU")
    }

    /// [`GpuContext::wait_idle`] after `what` (a pass) was submitted: a device lost meanwhile is
    /// found here, and named after it.
    pub fn wait_idle_as(&self, what: &str) -> Result<(), GpuError> {
        let waited = self.device.poll(wgpu::PollType::wait_indefinitely());
        self.check_device(what)?;
        waited.map(|_| ()).map_err(|e| GpuError::Device(format!("{what}: {e}")))
    }
}

/// An error's text on one line: wgpu's validation errors carry their cause chain on further
/// lines, which an `error:` line joins.
fn error_text(e: &wgpu::Error) -> String {
    e.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Lower is better: real GPUs first, then software rasterisers; native APIs before GL.
fn adapter_rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let device = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    (device, backend)
}
