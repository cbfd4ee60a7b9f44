//! penumbra-gpu: the wgpu context (headless adapter selection with a clear error when there is
//! none), texture readback, per-pass timing, and the GPU helpers every pass shares (textures and
//! buffers, layout entries, full-screen pipelines, WGSL constants and structs generated from
//! Rust), and a private runtime folder for the drivers when the environment has none.
//! Techniques and the frame live in `penumbra`.

mod context;
mod fullscreen;
pub mod layout;
mod profiler;
mod readback;
mod resources;
mod runtime_dir;
pub mod wgsl;

pub use context::GpuContext;
pub use fullscreen::{FULLSCREEN_WGSL, Fullscreen, color_attachment, color_pass, draw_fullscreen, fullscreen_pipeline, shader_module};
pub use profiler::{PassProfiler, PassTime, PassTimestamps, TimingSource};
pub use readback::{map_read, read_f32_layer, read_texture_layer};
pub use resources::{TARGET_USAGE, buffer_init, layer_view, render_target, texture_2d, uniform_buffer};
pub use runtime_dir::{RuntimeDir, ensure_runtime_dir, remove_made_runtime_dir};
pub use wgpu;

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("{0}")]
    NoAdapter(String),
    #[error("cannot open the GPU device: {0}")]
    Device(String),
    #[error("image size {width}x{height} is not supported: width and height must be between 1 and {max} (this device's largest 2D texture)")]
    ImageSize { width: u32, height: u32, max: u32 },
    #[error("GPU validation error: {0}")]
    Validation(String),
    #[error("reading back from the GPU failed: {0}")]
    Readback(String),
    /// A request the device could not meet for want of memory (wgpu's out-of-memory error).
    #[error("the GPU ran out of memory in {what}: {message}; a smaller image, smaller maps (the technique's resolution or size parameters) or a smaller scene need less")]
    OutOfMemory { what: String, message: String },
    /// The device is gone (a driver reset, a removed GPU, `destroy`): nothing more can run.
    #[error("the GPU device was lost in {what} ({reason}); nothing more can run on it, so penumbra stops here")]
    DeviceLost { what: String, reason: String },
}
