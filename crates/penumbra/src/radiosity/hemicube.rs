//! Hemicube form factors on the GPU (Cohen & Greenberg 85, "The Hemi-Cube: A Radiosity Solution
//! for Complex Environments"), issue 16's `form_factors=hemicube`.
//!
//! From a differential area at a centre, every element is drawn through a z-buffer onto the five
//! faces of a half cube around the normal (z up, the faces at distance 1): the top face
//! (z = 1, x, y ∈ [−1, 1]), N × N texels, and the upper halves of the four side faces
//! (z ∈ [0, 1]), N × N/2 each. Each texel keeps the nearest element, which takes the texel's
//! delta form factor ΔF, the form factor from the differential area to the texel's square;
//! F(dA → A_j) is the sum of ΔF over the texels that element j holds.
//!
//! ΔF is each texel's exact form factor (Lambert's formula, `point_to_polygon`, once in `new`)
//! rather than Cohen & Greenberg's value at its centre, ΔA / (π (x² + y² + 1)²) on the top face
//! and z ΔA / (π (y² + z² + 1)²) on a side: the texels then sum to 1 to f32 rounding (the centre
//! values to 1 − O(1/N²)), so what is left is the z-buffer's own aliasing, each texel given
//! wholly to the element seen through its centre.
//!
//! Cost per call: one render pass drawing every triangle five times (one indexed draw per face,
//! each with its viewport in one N × 3N atlas), one copy of the 12 N² bytes of ids, one wait for
//! the device, and a CPU sum over the 3 N² texels. The triangles are uploaded once in `new`; a
//! call writes a 336-byte uniform. On lavapipe (2 cores, N = 128) a call takes about 1 ms for
//! 1 000 triangles and 20 ms for 100 000, where the vertex work dominates.

use crate::{Error, depth_pass};
use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Mat4, Vec3, Vec4};
use penumbra_gpu::wgsl::{Value, constants};
use penumbra_gpu::{GpuContext, GpuError, layout, wgpu};
use penumbra_trace::form_factor::point_to_polygon;
use rayon::prelude::*;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::{Mutex, PoisonError};

/// The top face, then the four sides.
const FACES: usize = 5;
/// Per texel the id of the nearest element + 1, 0 where nothing is seen.
const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

/// Each face's view in the hemicube's frame (z the normal): where it looks, its image's right
/// (forward × up) and its up. A side's up is the normal, so the upper half of its image is what
/// lies above the horizon.
const FACE_AXES: [(Vec3, Vec3, Vec3); FACES] = [
    (Vec3::Z, Vec3::NEG_X, Vec3::Y),
    (Vec3::X, Vec3::NEG_Y, Vec3::Z),
    (Vec3::NEG_X, Vec3::Y, Vec3::Z),
    (Vec3::Y, Vec3::X, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_X, Vec3::Z),
];

/// The composed WGSL source: `FACES` and hemicube.wgsl.
pub fn source() -> String {
    [constants(&[("FACES", Value::U32(FACES as u32))]), include_str!("hemicube.wgsl").to_string()].join("\n")
}

/// `Hemicube` in hemicube.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuHemicube {
    ws_center: [f32; 3],
    _pad: f32,
    clip_from_centred: [[f32; 16]; FACES],
}

/// Where a hemicube stands: its centre, unit normal and near plane.
struct Eye {
    ws_center: Vec3,
    ws_normal: Vec3,
    near: f32,
}

impl Eye {
    /// The hemicube's frame from the world's axes at the centre: rows tangent, bitangent,
    /// normal (glam's `any_orthonormal_pair`, Duff et al. 17: branchless and well conditioned
    /// for every normal). Which tangent does not matter but for the aliasing's pattern.
    fn hemi_from_centred(&self) -> Mat4 {
        let (tangent, bitangent) = self.ws_normal.any_orthonormal_pair();
        Mat4::from_cols(tangent.extend(0.0), bitangent.extend(0.0), self.ws_normal.extend(0.0), Vec4::W).transpose()
    }

    fn to_gpu(&self) -> GpuHemicube {
        let hemi_from_centred = self.hemi_from_centred();
        GpuHemicube {
            ws_center: self.ws_center.to_array(),
            _pad: 0.0,
            clip_from_centred: std::array::from_fn(|face| (clip_from_hemi(face, self.near) * hemi_from_centred).to_cols_array()),
        }
    }
}

/// Face `face`'s projection from the hemicube's frame: a 90° frustum along its axis, reversed-Z
/// with the near plane at `near` and the far plane at infinity (depth = near / distance, so
/// that nothing far is clipped and f32 keeps its relative precision at every distance). A
/// side's frustum is the upper half of a full face's, shifted to fill its viewport: up / distance
/// ∈ [0, 1] maps to NDC y ∈ [−1, 1], and what lies below the horizon is clipped.
fn clip_from_hemi(face: usize, near: f32) -> Mat4 {
    let (forward, right, up) = FACE_AXES[face];
    let up = if face == 0 { up } else { 2.0 * up - forward };
    Mat4::from_cols(right.extend(0.0), up.extend(0.0), Vec4::new(0.0, 0.0, 0.0, near), forward.extend(0.0)).transpose()
}

/// Face `face`'s rectangle `[x, y, width, height]` in the N × 3N atlas: the top face's N rows,
/// then each side's N/2, so that the atlas's rows are the faces' in order.
fn viewport(face: usize, n: u32) -> [u32; 4] {
    if face == 0 { [0, 0, n, n] } else { [0, n + (face as u32 - 1) * (n / 2), n, n / 2] }
}

/// Every atlas texel's ΔF in the atlas's row order: the exact form factor from the centre
/// (facing +z) to the texel's square on its face, by Lambert's formula in f64 (a texel's edge
/// terms nearly cancel).
fn texel_form_factors(n: u32) -> Vec<f32> {
    let face_texels = |face: usize| -> Vec<f32> {
        let [_, _, width, height] = viewport(face, n);
        let (forward, right, up) = FACE_AXES[face];
        // A texel corner's point on the face: NDC x along right; up is the top's NDC y and a
        // side's (y + 1) / 2 (clip_from_hemi); rows run down the image.
        let point = |column: u32, row: u32| {
            let x = -1.0 + 2.0 * column as f64 / width as f64;
            let y = 1.0 - 2.0 * row as f64 / height as f64;
            let v = if face == 0 { y } else { 0.5 * (y + 1.0) };
            forward.as_dvec3() + right.as_dvec3() * x + up.as_dvec3() * v
        };
        (0..width * height)
            .into_par_iter()
            .map(|i| {
                let (c, r) = (i % width, i / width);
                let texel = [point(c, r), point(c + 1, r), point(c + 1, r + 1), point(c, r + 1)];
                point_to_polygon(DVec3::ZERO, DVec3::Z, &texel, -forward.as_dvec3()) as f32
            })
            .collect()
    };
    let mut texels = face_texels(0);
    // The four sides are one image turned about the normal (FACE_AXES), which Lambert's
    // formula does not see: their texels' ΔF are equal.
    let side = face_texels(1);
    for _ in 1..FACES {
        texels.extend_from_slice(&side);
    }
    texels
}

/// A triangle corner as hemicube.wgsl's vs_hemicube reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuCorner {
    ws_position: [f32; 3],
    /// The element whose triangle starts here; only a triangle's first corner's is read.
    element: u32,
}

/// The triangles as an indexed mesh in which every triangle starts at a corner of its own that
/// carries its element (a flat attribute comes from a triangle's first vertex), so that no
/// per-triangle id is needed (nor primitive indices, an optional feature). Corners at the
/// same position are one vertex, shaded once per face rather than once per triangle: the
/// vertex work is most of a call on a software rasteriser (lavapipe: 100k triangles 4 ×
/// faster shared than as a soup). Each triangle, rotated (which keeps its winding), starts at
/// a corner no earlier triangle has claimed, or at a copy of its first corner when all three
/// are taken: about one vertex per triangle on a closed mesh. Element j's indices are
/// 3j..3j + 3.
fn provoking_mesh(ws_triangles: &[[Vec3; 3]]) -> (Vec<GpuCorner>, Vec<u32>) {
    const UNCLAIMED: u32 = u32::MAX;
    let mut vertex_at: HashMap<[u32; 3], u32> = HashMap::with_capacity(ws_triangles.len());
    let mut corners: Vec<GpuCorner> = Vec::with_capacity(2 * ws_triangles.len());
    let mut indices = Vec::with_capacity(3 * ws_triangles.len());
    for (element, triangle) in ws_triangles.iter().enumerate() {
        let mut shared = triangle.map(|p| {
            *vertex_at.entry(p.to_array().map(f32::to_bits)).or_insert_with(|| {
                corners.push(GpuCorner { ws_position: p.to_array(), element: UNCLAIMED });
                corners.len() as u32 - 1
            })
        });
        let first = (0..3).find(|&k| corners[shared[k] as usize].element == UNCLAIMED).unwrap_or_else(|| {
            corners.push(GpuCorner { ws_position: triangle[0].to_array(), element: UNCLAIMED });
            shared[0] = corners.len() as u32 - 1;
            0
        });
        corners[shared[first] as usize].element = element as u32;
        indices.extend([shared[first], shared[(first + 1) % 3], shared[(first + 2) % 3]]);
    }
    (corners, indices)
}

/// The index ranges one face draws: every element's three corners but `skip`'s.
fn index_ranges(elements: u32, skip: Option<u32>) -> [Range<u32>; 2] {
    match skip {
        Some(j) => [0..3 * j, 3 * (j + 1)..3 * elements],
        None => [0..3 * elements, 0..0],
    }
}

/// What every call writes and reads back, held by one call at a time.
struct Targets {
    uniform: wgpu::Buffer,
    group: wgpu::BindGroup,
    ids: wgpu::Texture,
    ids_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    /// The ids' copy, rows padded to wgpu's 256-byte alignment.
    staging: wgpu::Buffer,
    padded_row: u32,
}

/// Element triangles on the device and an N-texel hemicube to render them onto.
pub struct Hemicube {
    device: wgpu::Device,
    queue: wgpu::Queue,
    resolution: u32,
    elements: u32,
    pipeline: wgpu::RenderPipeline,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// Per atlas texel, in the order the ids are read back: its ΔF.
    texel_form_factors: Vec<f32>,
    targets: Mutex<Targets>,
}

impl Hemicube {
    /// Uploads the element triangles (world space) once. `resolution` = N: the top face is
    /// N × N texels, each of the four side faces N × N/2 (the half of a full face above the
    /// horizon). An error when N is 0 or odd, when the N × 3N atlas is larger than the device's
    /// largest texture side, or when there are more than u32::MAX / 3 triangles.
    pub fn new(gpu: &GpuContext, ws_triangles: &[[Vec3; 3]], resolution: u32) -> Result<Hemicube, Error> {
        let n = resolution;
        if n == 0 || n % 2 == 1 {
            return Err(Error::Invalid(format!("hemicube resolution {n}: must be even and at least 2 (the side faces are N × N/2 texels)")));
        }
        let max = gpu.device.limits().max_texture_dimension_2d;
        if 3 * u64::from(n) > u64::from(max) {
            return Err(Error::Invalid(format!(
                "hemicube resolution {n}: its {n} × {} atlas is larger than this device's largest texture side, {max} (at most resolution {})",
                3 * u64::from(n),
                (max / 3) & !1
            )));
        }
        let elements = u32::try_from(ws_triangles.len())
            .ok()
            .filter(|&e| e <= u32::MAX / 3)
            .ok_or_else(|| Error::Invalid(format!("{} hemicube elements: at most {} (three u32 indices each)", ws_triangles.len(), u32::MAX / 3)))?;
        let device = &gpu.device;
        let (corners, indices) = provoking_mesh(ws_triangles);
        let (pipeline, vertices, indices, targets) = gpu.scoped(|| {
            let group_layout = layout::bind_group_layout(device, "radiosity hemicube", &[layout::uniform(0, wgpu::ShaderStages::VERTEX)]);
            let vertices = penumbra_gpu::buffer_init(device, "radiosity hemicube: corners", &corners, wgpu::BufferUsages::VERTEX);
            let indices = penumbra_gpu::buffer_init(device, "radiosity hemicube: triangles", &indices, wgpu::BufferUsages::INDEX);
            let uniform = penumbra_gpu::buffer_init(device, "radiosity hemicube", &[GpuHemicube::zeroed()], wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
            let group = layout::bind_group(device, "radiosity hemicube", &group_layout, &[uniform.as_entire_binding()]);
            let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
            let ids = penumbra_gpu::texture_2d(device, "radiosity hemicube: ids", [n, 3 * n], 1, ID_FORMAT, attachment | wgpu::TextureUsages::COPY_SRC);
            let depth = penumbra_gpu::texture_2d(device, "radiosity hemicube: depth", [n, 3 * n], 1, depth_pass::DEPTH_FORMAT, attachment);
            let padded_row = (4 * n).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("radiosity hemicube: readback"),
                size: u64::from(padded_row) * u64::from(3 * n),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            let targets = Targets { uniform, group, ids_view: ids.create_view(&Default::default()), ids, depth_view: depth.create_view(&Default::default()), staging, padded_row };
            (pipeline(device, &group_layout), vertices, indices, targets)
        })?;
        Ok(Hemicube {
            device: gpu.device.clone(),
            queue: gpu.queue.clone(),
            resolution: n,
            elements,
            pipeline,
            vertices,
            indices,
            texel_form_factors: texel_form_factors(n),
            targets: Mutex::new(targets),
        })
    }

    /// F(dA → A_j) for every element j: the form factor from a differential area at
    /// `ws_center` facing the unit normal `ws_normal` to element j, with visibility by the
    /// z-buffer (each texel's ΔF goes to the nearest element there). `skip` = Some(j) leaves
    /// element j out of the render (the shooting element: it gets 0). `near` (metres) is the
    /// near plane: what lies within `near` of the centre is not seen, and nothing farther than
    /// √3 `near` is clipped (a face's frustum is 90° wide), so it should be under the distance
    /// to the nearest element that matters; reversed-Z keeps depth precise however small it is.
    /// One f32 per element, sums of ΔF: over an enclosing scene they sum to 1. GPU validation
    /// errors reach the caller's error scope ([`GpuContext::scoped`]).
    pub fn form_factors(&self, ws_center: Vec3, ws_normal: Vec3, skip: Option<u32>, near: f32) -> Result<Vec<f32>, Error> {
        let ws_normal = ws_normal.try_normalize().ok_or_else(|| Error::Invalid(format!("hemicube normal {ws_normal} has no direction")))?;
        if !ws_center.is_finite() {
            return Err(Error::Invalid(format!("hemicube centre {ws_center} is not finite")));
        }
        if !(near > 0.0 && near.is_finite()) {
            return Err(Error::Invalid(format!("hemicube near plane {near}: must be positive and finite")));
        }
        if let Some(j) = skip
            && j >= self.elements
        {
            return Err(Error::Invalid(format!("hemicube skip = {j}: there are {} elements", self.elements)));
        }
        let eye = Eye { ws_center, ws_normal, near };
        // One call at a time: the uniform, the targets and the staging buffer are shared.
        let targets = self.targets.lock().unwrap_or_else(PoisonError::into_inner);
        self.render(&targets, &eye, skip);
        let n = self.resolution as usize;
        let mut sums = vec![0.0f64; self.elements as usize];
        read_rows(&self.device, &targets.staging, |bytes| {
            for (row, texels) in bytes.chunks_exact(targets.padded_row as usize).zip(self.texel_form_factors.chunks_exact(n)) {
                let ids: &[u32] = bytemuck::cast_slice(&row[..4 * n]);
                for (&id, &form_factor) in ids.iter().zip(texels) {
                    if id != 0 {
                        sums[id as usize - 1] += f64::from(form_factor);
                    }
                }
            }
        })?;
        Ok(sums.into_iter().map(|f| f as f32).collect())
    }

    /// Draws the elements onto the atlas from `eye` and copies the ids to the staging buffer.
    fn render(&self, targets: &Targets, eye: &Eye, skip: Option<u32>) {
        self.queue.write_buffer(&targets.uniform, 0, bytemuck::bytes_of(&eye.to_gpu()));
        let n = self.resolution;
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("radiosity hemicube") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("radiosity hemicube"),
                color_attachments: &[Some(penumbra_gpu::color_attachment(&targets.ids_view, wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT)))],
                depth_stencil_attachment: Some(depth_pass::cleared(&targets.depth_view, wgpu::StoreOp::Discard)),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(2, &targets.group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            let ranges = index_ranges(self.elements, skip);
            for face in 0..FACES {
                let [x, y, width, height] = viewport(face, n);
                pass.set_viewport(x as f32, y as f32, width as f32, height as f32, 0.0, 1.0);
                // Clipping keeps each face inside its viewport in exact arithmetic; the scissor
                // keeps it there under guard-band rasterisers too.
                pass.set_scissor_rect(x, y, width, height);
                for range in ranges.iter().filter(|r| !r.is_empty()) {
                    pass.draw_indexed(range.clone(), 0, face as u32..face as u32 + 1);
                }
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture: &targets.ids, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            wgpu::TexelCopyBufferInfo {
                buffer: &targets.staging,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(targets.padded_row), rows_per_image: Some(3 * n) },
            },
            wgpu::Extent3d { width: n, height: 3 * n, depth_or_array_layers: 1 },
        );
        self.queue.submit([encoder.finish()]);
    }
}

/// The render pipeline: both faces of every triangle (visibility is by the nearest surface,
/// whichever way it faces), nearest wins, the element's id + 1 written.
fn pipeline(device: &wgpu::Device, group_layout: &wgpu::BindGroupLayout) -> wgpu::RenderPipeline {
    let module = penumbra_gpu::shader_module(device, "radiosity/hemicube", &source());
    let pipeline_layout = layout::pipeline_layout(device, "radiosity hemicube", &[None, None, Some(group_layout)]);
    let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Uint32];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("radiosity/hemicube"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_hemicube"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<GpuCorner>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &attributes })],
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(depth_pass::depth_test(Default::default(), true)),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module: &module, entry_point: Some("fs_hemicube"), compilation_options: Default::default(), targets: &[Some(ID_FORMAT.into())] }),
        multiview_mask: None,
        cache: None,
    })
}

/// Maps `staging` once the device is done, hands its bytes to `read` in place, and unmaps it.
fn read_rows(device: &wgpu::Device, staging: &wgpu::Buffer, read: impl FnOnce(&[u8])) -> Result<(), Error> {
    let (sender, receiver) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |result| {
        let _ = sender.send(result);
    });
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Device(format!("waiting for the GPU: {e}")))?;
    receiver
        .recv()
        .map_err(|_| GpuError::Readback("the map callback never ran".into()))?
        .map_err(|e| GpuError::Readback(e.to_string()))?;
    read(&staging.get_mapped_range(..).map_err(|e| GpuError::Readback(e.to_string()))?);
    staging.unmap();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use penumbra_trace::form_factor::{parallel_rectangles, perpendicular_rectangles, rectangle};

    const X: DVec3 = DVec3::X;
    const Y: DVec3 = DVec3::Y;
    const Z: DVec3 = DVec3::Z;

    /// `corner + [0, 1]² spanned by u and v` as k × k squares of two triangles each; a corner
    /// shared by squares is computed once, so the mesh is watertight.
    fn grid(corner: DVec3, u: DVec3, v: DVec3, k: u32) -> Vec<[Vec3; 3]> {
        let p = |i: u32, j: u32| (corner + u * (i as f64 / k as f64) + v * (j as f64 / k as f64)).as_vec3();
        (0..k).flat_map(|i| (0..k).flat_map(move |j| [[p(i, j), p(i + 1, j), p(i + 1, j + 1)], [p(i, j), p(i + 1, j + 1), p(i, j + 1)]])).collect()
    }

    /// `form_factors` inside an error scope, in f64.
    fn factors(gpu: &GpuContext, hemicube: &Hemicube, ws_center: DVec3, ws_normal: DVec3, skip: Option<u32>) -> Vec<f64> {
        let f = gpu.scoped(|| hemicube.form_factors(ws_center.as_vec3(), ws_normal.as_vec3(), skip, 1e-3)).unwrap().unwrap();
        f.into_iter().map(f64::from).collect()
    }

    /// F from a differential area to a parallel a × b rectangle, both in units of its distance,
    /// with one corner straight above the area (Howell's catalogue, B-3).
    fn corner_rectangle(a: f64, b: f64) -> f64 {
        let (sa, sb) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
        (a / sa * (b / sa).atan() + b / sb * (a / sb).atan()) / (2.0 * std::f64::consts::PI)
    }

    #[test]
    fn every_triangle_starts_at_a_corner_of_its_own() {
        // A closed mesh, and one triangle four times over (the fourth finds its corners taken).
        let repeated = vec![[Vec3::X, Vec3::Y, Vec3::Z]; 4];
        for triangles in [cube(4), repeated] {
            let (corners, indices) = provoking_mesh(&triangles);
            for (element, (triangle, three)) in triangles.iter().zip(indices.chunks_exact(3)).enumerate() {
                assert_eq!(corners[three[0] as usize].element, element as u32);
                let at = |k: usize| Vec3::from(corners[three[k] as usize].ws_position);
                let turns = (0..3).any(|r| (0..3).all(|k| at(k) == triangle[(k + r) % 3]));
                assert!(turns, "element {element}: {:?} is not a rotation of {triangle:?}", [at(0), at(1), at(2)]);
            }
            assert!(corners.len() <= triangles.len() + 3, "{} corners for {} triangles", corners.len(), triangles.len());
        }
    }

    #[test]
    fn the_texels_sum_to_one() {
        for n in [2, 32, 128] {
            let total: f64 = texel_form_factors(n).iter().map(|&f| f64::from(f)).sum();
            assert!((total - 1.0).abs() < 1e-6, "N = {n}: Σ ΔF = {total}");
        }
    }

    #[test]
    fn a_point_sees_a_coaxial_square_as_the_closed_form_says() {
        let gpu = GpuContext::new().unwrap();
        // Far from the origin and tilted: the centring and the tangent frame take part.
        let center = DVec3::new(10.0, -5.0, 3.0);
        let normal = DVec3::new(0.3, -0.5, 0.8).normalize();
        let (t, b) = normal.any_orthonormal_pair();
        // 0.8 wide at distance 1 lies on the top face; 3 wide reaches the sides.
        // Measured RMS: 7.8e-3, 1.2e-3, 8.6e-5 (0.8 m) and 1.5e-3, 4.0e-4, 4.0e-5 (3 m), as a
        // CPU model of the texels' aliasing gives; bounds about 1.5 ×.
        for (side, bounds) in [(0.8, [1.2e-2, 2e-3, 1.5e-4]), (3.0, [2.5e-3, 7e-4, 7e-5])] {
            let exact = 4.0 * corner_rectangle(side / 2.0, side / 2.0);
            let mut errors = Vec::new();
            for n in [32, 128, 512] {
                // Turned about the normal so that its edges cross the texels at angles: the
                // error is the aliasing along them (each texel all or nothing), which changes
                // sign and size with the angle, so its RMS over the angles is what falls.
                let relative: Vec<f64> = (1..=8)
                    .map(|step| {
                        let (sin, cos) = (5.0f64 * step as f64).to_radians().sin_cos();
                        let (u, v) = (t * cos + b * sin, b * cos - t * sin);
                        let triangles = grid(center + normal - (u + v) * (side / 2.0), u * side, v * side, 4);
                        let hemicube = Hemicube::new(&gpu, &triangles, n).unwrap();
                        factors(&gpu, &hemicube, center, normal, None).iter().sum::<f64>() / exact - 1.0
                    })
                    .collect();
                let rms = (relative.iter().map(|e| e * e).sum::<f64>() / relative.len() as f64).sqrt();
                let largest = relative.iter().fold(0.0f64, |m, e| m.max(e.abs()));
                eprintln!("{side} m square at 1 m (F = {exact:.6}), N = {n}: relative error RMS {rms:.2e}, largest {largest:.2e}");
                errors.push(rms);
            }
            for (n, (rms, bound)) in [32, 128, 512].iter().zip(errors.iter().zip(bounds)) {
                assert!(*rms < bound, "{side} m square, N = {n}: RMS relative error {rms}");
            }
            assert!(errors[0] > errors[1] && errors[1] > errors[2], "{side} m square: no convergence, {errors:?}");
        }
    }

    /// F from the unit square `receiver` (its m × m sub-squares' centres) to `source`, by the
    /// hemicube and by Lambert's formula at the same centres (the quadrature without the
    /// hemicube's error).
    fn surface_to_surface(gpu: &GpuContext, receiver: (DVec3, DVec3, DVec3), source: [DVec3; 4], n: u32, m: u32) -> (f64, f64) {
        let source_normal = (source[1] - source[0]).cross(source[3] - source[0]).normalize();
        // Facing the receiver: the side a source is seen from.
        let receiver_center = receiver.0 + 0.5 * (receiver.1 + receiver.2);
        let source_normal = if source_normal.dot(receiver_center - source[0]) < 0.0 { -source_normal } else { source_normal };
        let hemicube = Hemicube::new(gpu, &grid(source[0], source[1] - source[0], source[3] - source[0], 3), n).unwrap();
        let points = rectangle(receiver.0, receiver.1, receiver.2, m, false);
        let (mut by_hemicube, mut by_lambert) = (0.0, 0.0);
        for p in &points {
            by_hemicube += factors(gpu, &hemicube, p.ws_center, p.ws_normal, None).iter().sum::<f64>();
            by_lambert += point_to_polygon(p.ws_center, p.ws_normal, &source, source_normal);
        }
        (by_hemicube / points.len() as f64, by_lambert / points.len() as f64)
    }

    #[test]
    fn unit_squares_exchange_the_closed_forms() {
        let gpu = GpuContext::new().unwrap();
        // Facing squares one apart (0.19982), and a floor and a wall sharing an edge (0.20004).
        // Both turned and moved off the axes, so that no edge lies along the texels.
        let turn = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let place = |p: DVec3| turn * p + DVec3::new(3.0, -2.0, 5.0);
        let receiver = (place(DVec3::ZERO), turn * X, turn * Y);
        let facing = (receiver, [Z, Z + X, Z + X + Y, Z + Y].map(place), parallel_rectangles(1.0, 1.0, 1.0));
        let wall = (receiver, [DVec3::ZERO, Y, Y + Z, Z].map(place), perpendicular_rectangles(1.0, 1.0, 1.0));
        // The hemicube's part, against Lambert's formula at the same points, measured 1.3e-3,
        // 2.1e-5, 5.3e-6 (parallel) and 3.4e-4, 5.2e-6, 1.1e-6 (perpendicular) at N = 32, 128,
        // 512: averaging over the points cancels most of a single point's aliasing. The 8²-point
        // quadrature itself leaves 2.4e-3 and 5.9e-4 against the closed forms.
        let m = 8;
        for (name, (receiver, source, exact), bounds) in [("parallel", facing, [2.5e-3, 5e-5, 1.2e-5]), ("perpendicular", wall, [7e-4, 1.2e-5, 3e-6])] {
            for (n, bound) in [32, 128, 512].into_iter().zip(bounds) {
                let (f, quadrature) = surface_to_surface(&gpu, receiver, source, n, m);
                let (hemicube_error, total_error) = ((f / quadrature - 1.0).abs(), (f / exact - 1.0).abs());
                eprintln!("{name}, N = {n}, {m}² points: F = {f:.5} against {exact:.5} ({total_error:.2e}); the hemicube's part {hemicube_error:.2e}");
                assert!(hemicube_error < bound, "{name}, N = {n}: {f} against {quadrature} at the same points");
                assert!(total_error < 5e-3, "{name}, N = {n}: {f} against {exact}");
            }
        }
    }

    /// The faces of the cube [−1, 1]³: a corner and the two sides from it.
    fn cube_faces() -> [(DVec3, DVec3, DVec3); 6] {
        let (o, x, y, z) = (DVec3::splat(-1.0), 2.0 * X, 2.0 * Y, 2.0 * Z);
        [(o, x, y), (o + z, x, y), (o, x, z), (o + y, x, z), (o, y, z), (o + x, y, z)]
    }

    /// The cube as 6 · 2 k² triangles, face by face.
    fn cube(k: u32) -> Vec<[Vec3; 3]> {
        cube_faces().iter().flat_map(|&(corner, u, v)| grid(corner, u, v, k)).collect()
    }

    #[test]
    fn inside_a_closed_cube_the_form_factors_sum_to_one() {
        let gpu = GpuContext::new().unwrap();
        let triangles = cube(2);
        let hemicube = Hemicube::new(&gpu, &triangles, 128).unwrap();
        // The second near a corner; the third 5 mm from a wall it half faces, 5 near planes
        // away: nothing of it is clipped.
        let centres = [
            (DVec3::new(0.2, -0.3, 0.1), DVec3::new(1.0, 1.0, -2.0)),
            (DVec3::new(0.9, 0.85, -0.8), DVec3::new(-1.0, 0.2, 0.3)),
            (DVec3::new(0.995, 0.3, -0.2), DVec3::new(0.3, 0.5, 0.1)),
            (DVec3::ZERO, Z),
        ];
        for (center, normal) in centres {
            let normal = normal.normalize();
            let f = factors(&gpu, &hemicube, center, normal, None);
            let total: f64 = f.iter().sum();
            eprintln!("centre {center}: Σ F = {total:.7}");
            // Exact texel ΔF sum to 1 to f32 rounding; a crack between triangles would leave
            // texels empty, about 1e-4 each at N = 128.
            assert!((total - 1.0).abs() < 1e-5, "centre {center}: Σ F = {total}");
            // Face by face against Lambert's formula clipped to the horizon (in f32).
            for (&(corner, u, v), elements) in cube_faces().iter().zip(f.chunks_exact(8)) {
                let corners = [corner, corner + u, corner + u + v, corner + v].map(|c| c.as_vec3());
                let exact = penumbra_scene::radiometry::polygon_projected_solid_angle(center.as_vec3(), normal.as_vec3(), &corners) as f64 / std::f64::consts::PI;
                let sum: f64 = elements.iter().sum();
                assert!((sum - exact).abs() < 2e-3, "centre {center}, face at {corner}: {sum} against {exact}");
            }
        }
    }

    #[test]
    fn the_nearest_element_takes_the_texel_and_skip_leaves_one_out() {
        let gpu = GpuContext::new().unwrap();
        // A square 2 m above the centre, [−0.5, 0.5]², and a triangle 1 m above covering x < 0
        // of it; from straight below, the hemicube's frame is the world's, so the texel grid is
        // symmetric about x = 0 and the blocker takes exactly half of the square.
        let square = grid(DVec3::new(-0.5, -0.5, 2.0), X, Y, 2);
        let half = [Vec3::new(0.0, -10.0, 1.0), Vec3::new(0.0, 10.0, 1.0), Vec3::new(-10.0, 0.0, 1.0)];
        let everything = [Vec3::new(-10.0, -10.0, 0.5), Vec3::new(10.0, -10.0, 0.5), Vec3::new(0.0, 20.0, 0.5)];
        let behind = [Vec3::new(-10.0, -10.0, 3.0), Vec3::new(10.0, -10.0, 3.0), Vec3::new(0.0, 20.0, 3.0)];
        let received = |blocker: [Vec3; 3], first: bool, skip: bool| {
            let mut triangles = square.clone();
            let at = if first { 0 } else { triangles.len() };
            triangles.insert(at, blocker);
            let hemicube = Hemicube::new(&gpu, &triangles, 64).unwrap();
            let mut f = factors(&gpu, &hemicube, DVec3::ZERO, Z, skip.then_some(at as u32));
            let blocker = f.remove(at);
            (f.iter().sum::<f64>(), blocker)
        };
        let hemicube = Hemicube::new(&gpu, &square, 64).unwrap();
        let unoccluded: f64 = factors(&gpu, &hemicube, DVec3::ZERO, Z, None).iter().sum();
        for first in [true, false] {
            let (square, blocker) = received(half, first, false);
            assert!((square / unoccluded - 0.5).abs() < 1e-5, "blocker first: {first}: {square} of {unoccluded}");
            assert!(blocker > 0.25, "{blocker}");
            // Everything but a sliver at the horizon.
            let (square, blocker) = received(everything, first, false);
            assert_eq!(square, 0.0, "under a blocker over everything");
            assert!(blocker > 0.99, "{blocker}");
            assert_eq!(received(behind, first, false).0, unoccluded, "a blocker behind the square");
            let (square, blocker) = received(everything, first, true);
            assert_eq!((square, blocker), (unoccluded, 0.0), "the blocker skipped");
        }
    }

    #[test]
    fn bad_resolutions_and_eyes_are_errors() {
        let gpu = GpuContext::new().unwrap();
        let triangles = grid(Z, X, Y, 1);
        for n in [0, 7] {
            let message = Hemicube::new(&gpu, &triangles, n).err().expect("an error").to_string();
            assert!(message.contains("must be even"), "{message}");
        }
        let max = gpu.device.limits().max_texture_dimension_2d;
        let message = Hemicube::new(&gpu, &triangles, (max / 3 + 2) & !1).err().expect("an error").to_string();
        assert!(message.contains("largest texture side"), "{message}");
        let hemicube = Hemicube::new(&gpu, &triangles, 8).unwrap();
        assert!(hemicube.form_factors(Vec3::ZERO, Vec3::ZERO, None, 1e-3).is_err());
        assert!(hemicube.form_factors(Vec3::ZERO, Vec3::Z, None, 0.0).is_err());
        assert!(hemicube.form_factors(Vec3::ZERO, Vec3::Z, Some(2), 1e-3).is_err());
        // No elements: nothing to draw, and an empty answer.
        assert!(Hemicube::new(&gpu, &[], 8).unwrap().form_factors(Vec3::ZERO, Vec3::Z, None, 1e-3).unwrap().is_empty());
    }
}
