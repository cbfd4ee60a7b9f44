//! GPU memory accounting (issue 26): what `penumbra bench` and bench/memory.sh report as the
//! most GPU memory held.

use penumbra_gpu::{GpuContext, wgpu};

#[test]
fn gpu_memory_counts_a_buffer_while_it_lives_and_keeps_its_peak_after() {
    const SIZE: u64 = 16 << 20;
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe in CI)");
    let before = gpu.memory_bytes();
    let descriptor = wgpu::BufferDescriptor { label: Some("memory test"), size: SIZE, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false };
    let buffer = gpu.scoped_as("a test buffer", || gpu.device.create_buffer(&descriptor)).unwrap();
    let held = gpu.memory_bytes();
    assert!(held >= before + SIZE, "{before} bytes before a {SIZE}-byte buffer, {held} with it");
    buffer.destroy();
    drop(buffer);
    gpu.wait_idle().unwrap();
    let after = gpu.memory_bytes();
    assert!(after < held, "{after} bytes still held after the buffer was destroyed ({held} with it)");
    assert!(gpu.peak_memory_bytes() >= held, "the peak forgot the buffer");
}
