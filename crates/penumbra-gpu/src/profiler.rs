//! Per-pass timing: GPU timestamp queries where the device has them, wall clock otherwise.
//!
//! Every labelled pass is recorded into its own command encoder and submitted at once, so the
//! same code path serves both sources: with timestamps the GPU stamps the start and end of the
//! pass; without, the profiler waits for the GPU after each pass and reads the clock.

use crate::{GpuContext, GpuError, map_read};
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingSource {
    /// GPU timestamp queries.
    Gpu,
    /// Host wall clock around a submit-and-wait (includes submission overhead).
    WallClock,
}

/// One timed pass.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTime {
    pub label: String,
    pub milliseconds: f64,
    pub source: TimingSource,
}

/// The timestamp slots of one pass, to put into its pass descriptor.
pub struct PassTimestamps<'a> {
    query_set: &'a wgpu::QuerySet,
    begin: u32,
}

impl<'a> PassTimestamps<'a> {
    pub fn render(&self) -> wgpu::RenderPassTimestampWrites<'a> {
        wgpu::RenderPassTimestampWrites {
            query_set: self.query_set,
            beginning_of_pass_write_index: Some(self.begin),
            end_of_pass_write_index: Some(self.begin + 1),
        }
    }
    pub fn compute(&self) -> wgpu::ComputePassTimestampWrites<'a> {
        wgpu::ComputePassTimestampWrites {
            query_set: self.query_set,
            beginning_of_pass_write_index: Some(self.begin),
            end_of_pass_write_index: Some(self.begin + 1),
        }
    }
}

pub struct PassProfiler {
    queries: Option<wgpu::QuerySet>,
    capacity: u32,
    labels: Vec<String>,
    /// Milliseconds measured on the host: per pass in wall-clock mode, for CPU sections in
    /// both modes, and times measured elsewhere ([`PassProfiler::add_measured`]).
    wall_ms: Vec<Option<(f64, TimingSource)>>,
    /// Put before every label recorded from here on ([`PassProfiler::set_prefix`]).
    prefix: String,
}

impl PassProfiler {
    /// A profiler for up to `capacity` passes.
    pub fn new(ctx: &GpuContext, capacity: u32) -> Self {
        let queries = ctx.has_timestamps.then(|| {
            ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * capacity,
            })
        });
        PassProfiler { queries, capacity, labels: Vec::new(), wall_ms: Vec::new(), prefix: String::new() }
    }

    /// Labels recorded from now on start with `prefix` (the frame's translucent layers run the
    /// technique's passes again, under `translucent1/` and so on); "" for none.
    pub fn set_prefix(&mut self, prefix: &str) {
        self.prefix = prefix.to_string();
    }

    pub fn source(&self) -> TimingSource {
        if self.queries.is_some() { TimingSource::Gpu } else { TimingSource::WallClock }
    }

    /// Records and submits one GPU pass. `record` must begin exactly one render or compute
    /// pass on the encoder, passing the timestamps it is given (when there are any) into its
    /// descriptor; it may add copies after the pass.
    pub fn gpu_pass<T>(
        &mut self,
        ctx: &GpuContext,
        label: &str,
        record: impl FnOnce(&mut wgpu::CommandEncoder, Option<PassTimestamps<'_>>) -> T,
    ) -> Result<T, GpuError> {
        let index = self.labels.len() as u32;
        if index >= self.capacity {
            return Err(GpuError::Validation(format!("profiler capacity {} exceeded at pass '{label}'", self.capacity)));
        }
        self.labels.push(format!("{}{label}", self.prefix));
        let start = Instant::now();
        let stamps = self.queries.as_ref().map(|query_set| PassTimestamps { query_set, begin: 2 * index });
        // Its own error scope, so that a failure (out of memory, a lost device) names the pass.
        let pass = format!("pass '{}{label}'", self.prefix);
        let out = ctx.scoped_as(&pass, || {
            let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
            let out = record(&mut encoder, stamps);
            ctx.queue.submit([encoder.finish()]);
            out
        })?;
        if self.queries.is_none() {
            ctx.wait_idle_as(&pass)?;
            self.wall_ms.push(Some((start.elapsed().as_secs_f64() * 1e3, TimingSource::WallClock)));
        } else {
            self.wall_ms.push(None);
        }
        Ok(out)
    }

    /// Times CPU work (a CPU technique, a readback) by the wall clock, after the GPU is idle so
    /// earlier passes are not counted in it.
    pub fn cpu_section<T, E: From<GpuError>>(
        &mut self,
        ctx: &GpuContext,
        label: &str,
        work: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E> {
        ctx.wait_idle()?;
        let start = Instant::now();
        let out = work()?;
        self.labels.push(format!("{}{label}", self.prefix));
        self.wall_ms.push(Some((start.elapsed().as_secs_f64() * 1e3, TimingSource::WallClock)));
        Ok(out)
    }

    /// Adds a time measured by another profiler (the sum of a group of passes a technique ran
    /// under its own profiler, so that the frame's table gets one line for the group).
    pub fn add_measured(&mut self, label: &str, milliseconds: f64, source: TimingSource) -> Result<(), GpuError> {
        if self.labels.len() as u32 >= self.capacity {
            return Err(GpuError::Validation(format!("profiler capacity {} exceeded at '{label}'", self.capacity)));
        }
        self.labels.push(format!("{}{label}", self.prefix));
        self.wall_ms.push(Some((milliseconds, source)));
        Ok(())
    }

    /// Resolves the timestamps and returns every pass's time, in recording order.
    pub fn finish(self, ctx: &GpuContext) -> Result<Vec<PassTime>, GpuError> {
        let gpu_ms = match &self.queries {
            Some(query_set) => resolve_timestamps(ctx, query_set, self.labels.len() as u32)?,
            None => Vec::new(),
        };
        Ok(self
            .labels
            .into_iter()
            .zip(self.wall_ms)
            .enumerate()
            .map(|(i, (label, wall))| match wall {
                Some((ms, source)) => PassTime { label, milliseconds: ms, source },
                None => PassTime { label, milliseconds: gpu_ms[i], source: TimingSource::Gpu },
            })
            .collect())
    }
}

fn resolve_timestamps(ctx: &GpuContext, query_set: &wgpu::QuerySet, passes: u32) -> Result<Vec<f64>, GpuError> {
    if passes == 0 {
        return Ok(Vec::new());
    }
    let size = 2 * passes as u64 * 8;
    let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("timestamp resolve"),
        size,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("timestamp staging"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("resolve timestamps") });
    encoder.resolve_query_set(query_set, 0..2 * passes, &resolve, 0);
    encoder.copy_buffer_to_buffer(&resolve, 0, &staging, 0, size);
    ctx.queue.submit([encoder.finish()]);
    let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&map_read(ctx, &staging)?);
    let ns_per_tick = ctx.queue.get_timestamp_period() as f64;
    Ok(ticks.chunks_exact(2).map(|t| t[1].saturating_sub(t[0]) as f64 * ns_per_tick * 1e-6).collect())
}
