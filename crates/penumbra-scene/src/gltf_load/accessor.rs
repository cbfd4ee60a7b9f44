//! Bounds-checked accessor reads. The gltf crate's own reader slices buffers without checking
//! that an accessor fits its view and a view its buffer, and panics on malformed files; this
//! reader checks both first (glTF 2.0 §3.6.2.4) and returns an error naming the accessor.

use gltf::accessor::{Accessor, DataType, Dimensions};

/// glTF's names for component types and element types, for messages.
fn component_name(data_type: DataType) -> &'static str {
    match data_type {
        DataType::I8 => "BYTE",
        DataType::U8 => "UNSIGNED_BYTE",
        DataType::I16 => "SHORT",
        DataType::U16 => "UNSIGNED_SHORT",
        DataType::U32 => "UNSIGNED_INT",
        DataType::F32 => "FLOAT",
    }
}

fn type_name(dimensions: Dimensions) -> &'static str {
    match dimensions {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

/// Reads a float accessor of `N` components per element (`N` = 2 or 3). Integer components
/// are converted, and normalized ones scaled to [0, 1] or [-1, 1] (glTF 2.0 §3.11), as
/// `KHR_mesh_quantization` files need.
pub(super) fn read_floats<const N: usize>(
    accessor: &Accessor,
    buffers: &[Vec<u8>],
    what: &str,
) -> Result<Vec<[f32; N]>, String> {
    let expected = if N == 2 { Dimensions::Vec2 } else { Dimensions::Vec3 };
    let elements = elements(accessor, buffers, what, expected)?;
    let data_type = accessor.data_type();
    let normalized = accessor.normalized();
    let component_size = data_type.size();
    Ok(elements
        .map(|bytes| std::array::from_fn(|k| component_as_f32(&bytes[k * component_size..], data_type, normalized)))
        .collect())
}

/// Reads an index accessor (unsigned byte, short or int scalars).
pub(super) fn read_indices(accessor: &Accessor, buffers: &[Vec<u8>], what: &str) -> Result<Vec<u32>, String> {
    let data_type = accessor.data_type();
    if !matches!(data_type, DataType::U8 | DataType::U16 | DataType::U32) {
        return Err(format!(
            "{what}: index accessor {} has component type {}; indices must be unsigned integers.",
            accessor.index(),
            component_name(data_type)
        ));
    }
    Ok(elements(accessor, buffers, what, Dimensions::Scalar)?
        .map(|bytes| match data_type {
            DataType::U8 => u32::from(bytes[0]),
            DataType::U16 => u32::from(u16::from_le_bytes([bytes[0], bytes[1]])),
            _ => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        })
        .collect())
}

/// The bytes of each element, after checking that every element lies inside the buffer view
/// and the view inside its buffer. An accessor without a view reads as zeros (glTF 2.0 §3.6.2.1).
fn elements<'b>(
    accessor: &Accessor,
    buffers: &'b [Vec<u8>],
    what: &str,
    expected: Dimensions,
) -> Result<Box<dyn Iterator<Item = &'b [u8]> + 'b>, String> {
    let index = accessor.index();
    if accessor.sparse().is_some() {
        return Err(format!("{what}: accessor {index} is sparse, which penumbra does not support."));
    }
    if accessor.dimensions() != expected {
        return Err(format!("{what}: accessor {index} has type {}, expected {}.", type_name(accessor.dimensions()), type_name(expected)));
    }
    let element_size = accessor.size();
    let count = accessor.count();
    let Some(view) = accessor.view() else {
        const ZEROS: [u8; 16] = [0; 16];
        return Ok(Box::new(std::iter::repeat_n(&ZEROS[..element_size], count)));
    };
    let stride = view.stride().unwrap_or(element_size);
    if stride < element_size {
        return Err(format!(
            "{what}: accessor {index} has {element_size}-byte elements but buffer view {} has a {stride}-byte stride.",
            view.index()
        ));
    }
    let offset = accessor.offset();
    // offset + (count - 1) * stride + element size, the last byte the accessor reads.
    let needed = match count {
        0 => Some(offset),
        _ => (count - 1)
            .checked_mul(stride)
            .and_then(|n| n.checked_add(offset))
            .and_then(|n| n.checked_add(element_size)),
    };
    needed.filter(|&n| n <= view.length()).ok_or_else(|| {
        format!(
            "{what}: accessor {index} (offset {offset}, {count} elements, stride {stride}) reads past the end of \
             buffer view {} ({} bytes).",
            view.index(),
            view.length()
        )
    })?;
    let buffer_index = view.buffer().index();
    let buffer = &buffers[buffer_index];
    let view_end = view.offset().checked_add(view.length()).filter(|&end| end <= buffer.len()).ok_or_else(|| {
        format!(
            "{what}: buffer view {} (offset {}, {} bytes) reaches past the end of buffer {buffer_index} ({} bytes).",
            view.index(),
            view.offset(),
            view.length(),
            buffer.len()
        )
    })?;
    let bytes = &buffer[view.offset() + offset..view_end];
    Ok(Box::new((0..count).map(move |i| &bytes[i * stride..i * stride + element_size])))
}

fn component_as_f32(bytes: &[u8], data_type: DataType, normalized: bool) -> f32 {
    let (value, scale) = match data_type {
        DataType::F32 => return f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        DataType::I8 => (f32::from(bytes[0] as i8), 127.0),
        DataType::U8 => (f32::from(bytes[0]), 255.0),
        DataType::I16 => (f32::from(i16::from_le_bytes([bytes[0], bytes[1]])), 32767.0),
        DataType::U16 => (f32::from(u16::from_le_bytes([bytes[0], bytes[1]])), 65535.0),
        DataType::U32 => (u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f32, u32::MAX as f32),
    };
    // Signed normalized values clamp at -1 (glTF 2.0 §3.11: c = max(i / 127, -1)).
    if normalized { (value / scale).max(-1.0) } else { value }
}
