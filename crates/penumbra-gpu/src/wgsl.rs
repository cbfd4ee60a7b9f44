//! Constants and structs shared by Rust and WGSL, written once in Rust: a module's `const`
//! declarations are generated from the Rust values, and a [`gpu_struct!`]'s WGSL declaration
//! from its Rust one, and composed in front of its source, so the two sides cannot drift apart.

use std::fmt::Write;

/// A WGSL constant's value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    U32(u32),
    I32(i32),
    F32(f32),
}

/// `const NAME: TYPE = VALUE;` lines for `constants`, in order.
pub fn constants(constants: &[(&str, Value)]) -> String {
    let mut out = String::new();
    for (name, value) in constants {
        let (ty, literal) = match *value {
            Value::U32(v) => ("u32", format!("{v}u")),
            Value::I32(v) => ("i32", format!("{v}i")),
            Value::F32(v) => {
                assert!(v.is_finite(), "WGSL constant {name} = {v} has no literal");
                // Rust's shortest round-trip form, which WGSL parses to the same f32.
                let text = format!("{v:?}");
                ("f32", if text.contains(['.', 'e']) { text } else { format!("{text}.0") })
            }
        };
        writeln!(out, "const {name}: {ty} = {literal};").expect("writing to a String");
    }
    out
}

/// A `#[repr(C)]` `Pod` struct that shaders read too, declared once with [`gpu_struct!`].
pub trait GpuStruct: bytemuck::Pod {
    /// The struct's name in WGSL.
    const WGSL_NAME: &'static str;
    /// Each field's name, byte offset on the Rust side and WGSL type (`None`: Rust's alone,
    /// padding), in order.
    fn fields() -> Vec<(&'static str, usize, Option<String>)>;

    /// `struct WGSL_NAME { field: type, ... };`, to compose in front of the modules that read it.
    fn wgsl() -> String {
        let mut out = format!("// `{}` is declared in Rust (gpu_struct!).\nstruct {} {{\n", std::any::type_name::<Self>().rsplit("::").next().unwrap_or_default(), Self::WGSL_NAME);
        for (field, _, wgsl_type) in Self::fields() {
            if let Some(wgsl_type) = wgsl_type {
                writeln!(out, "    {field}: {wgsl_type},").expect("writing to a String");
            }
        }
        out + "};\n"
    }
}

/// The WGSL type of a Rust field type of a [`gpu_struct!`]: scalars, `[T; 2..=4]` vectors,
/// `[f32; 16]` a column-major mat4x4, and arrays of those.
pub trait WgslType {
    fn wgsl_type() -> String;
}

impl WgslType for u32 {
    fn wgsl_type() -> String {
        "u32".into()
    }
}

impl WgslType for i32 {
    fn wgsl_type() -> String {
        "i32".into()
    }
}

impl WgslType for f32 {
    fn wgsl_type() -> String {
        "f32".into()
    }
}

/// `[f32; 16]` is a matrix (glam's `to_cols_array`), `[S; 2..=4]` of a scalar a vector, `[T; N]`
/// otherwise an array.
impl<T: WgslType, const N: usize> WgslType for [T; N] {
    fn wgsl_type() -> String {
        let element = T::wgsl_type();
        match (element.as_str(), N) {
            ("f32", 16) => "mat4x4<f32>".into(),
            ("u32" | "i32" | "f32", 2..=4) => format!("vec{N}<{element}>"),
            _ => format!("array<{element}, {N}>"),
        }
    }
}

/// Declares `#[repr(C)]`, `Pod` structs that shaders read too, and gives each [`GpuStruct`]: its
/// WGSL declaration (each field's type from [`WgslType`]), to compose in front of the modules
/// that read it, so that the two sides are one declaration. Fields named `_pad…` are Rust's
/// alone: WGSL's alignment rules place what follows them, and round the struct's size up.
/// [`check_layout`] compares the two layouts: a field Rust places where WGSL would not (a
/// scalar before a vec3, a missing `_pad`) fails it.
///
/// ```
/// use penumbra_gpu::wgsl::{GpuStruct, check_layout};
///
/// penumbra_gpu::gpu_struct! {
///     /// `Sun` in sun.wgsl.
///     struct GpuSun as "Sun" {
///         ws_direction: [f32; 3],
///         irradiance: f32,
///     }
/// }
///
/// assert!(GpuSun::wgsl().contains("struct Sun {\n    ws_direction: vec3<f32>,\n    irradiance: f32,\n};"));
/// assert_eq!(check_layout::<GpuSun>(), Ok(()));
/// ```
#[macro_export]
macro_rules! gpu_struct {
    ($(
        $(#[$meta:meta])*
        $vis:vis struct $name:ident as $wgsl_name:literal {
            $( $(#[$field_meta:meta])* $field:ident : $ty:ty ),* $(,)?
        }
    )+) => {$(
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
        $vis struct $name {
            $( $(#[$field_meta])* $field: $ty, )*
        }

        impl $crate::wgsl::GpuStruct for $name {
            const WGSL_NAME: &'static str = $wgsl_name;
            fn fields() -> Vec<(&'static str, usize, Option<String>)> {
                let field = |name: &'static str, offset: usize, wgsl_type: String| (name, offset, (!name.starts_with("_pad")).then_some(wgsl_type));
                vec![ $( field(stringify!($field), ::core::mem::offset_of!($name, $field), <$ty as $crate::wgsl::WgslType>::wgsl_type()), )* ]
            }
        }
    )+};
}

/// Whether `T`'s WGSL declaration has the Rust struct's layout: naga's offset of every member
/// (WGSL's alignment rules, as for uniform and storage buffers) equals the Rust field's, and
/// the WGSL struct's size the Rust struct's, or falls within Rust's trailing `_pad` (where the
/// buffer wants more bytes than the struct). The error names the first field that differs.
pub fn check_layout<T: GpuStruct>() -> Result<(), String> {
    let source = T::wgsl();
    let module = naga::front::wgsl::parse_str(&source).map_err(|e| e.emit_to_string(&source))?;
    let (members, span) = module
        .types
        .iter()
        .find_map(|(_, ty)| match &ty.inner {
            naga::TypeInner::Struct { members, span } if ty.name.as_deref() == Some(T::WGSL_NAME) => Some((members, *span)),
            _ => None,
        })
        .ok_or_else(|| format!("no struct {} in {source}", T::WGSL_NAME))?;
    let fields = T::fields();
    let in_wgsl: Vec<_> = fields.iter().filter(|(_, _, wgsl_type)| wgsl_type.is_some()).collect();
    for (member, &&(field, offset, _)) in members.iter().zip(&in_wgsl) {
        if member.offset as usize != offset {
            return Err(format!("{}.{field}: offset {offset} in Rust, {} in WGSL", T::WGSL_NAME, member.offset));
        }
    }
    // Where WGSL's struct may end: at Rust's end, or anywhere in its trailing padding.
    let size = std::mem::size_of::<T>();
    let tail = fields.iter().rev().take_while(|(_, _, wgsl_type)| wgsl_type.is_none()).last();
    let wgsl_end = tail.map_or(size, |&(_, offset, _)| offset);
    if !(wgsl_end..=size).contains(&(span as usize)) {
        return Err(format!("{}: {size} bytes in Rust ({wgsl_end} before its padding), {span} in WGSL", T::WGSL_NAME));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::gpu_struct! {
        /// A struct laid out as WGSL lays it out.
        struct Aligned as "Aligned" {
            ws_position: [f32; 3],
            radius: f32,
            view_from_world: [[f32; 16]; 2],
            extent: [f32; 2],
            count: u32,
            _pad: u32,
        }
    }

    crate::gpu_struct! {
        /// A scalar before a vec3: Rust packs the vec3 at 4, WGSL aligns it to 16.
        struct Misaligned as "Misaligned" { count: u32, ws_position: [f32; 3] }
        /// A vec4 then a scalar: WGSL rounds the struct up to 32 bytes; Rust pads to it.
        struct Padded as "Padded" { ws_plane: [f32; 4], count: u32, _pad: [u32; 3] }
        /// Scalars: WGSL's struct ends at 8 bytes; Rust pads it to 16 for the buffer.
        struct BufferPadded as "BufferPadded" { radius: i32, sigma: f32, _pad: [f32; 2] }
        /// Padded's without its padding: 20 bytes in Rust, 32 in WGSL.
        struct Unpadded as "Unpadded" { ws_plane: [f32; 4], count: u32 }
    }

    #[test]
    fn gpu_structs_declare_their_wgsl_twin_and_its_layout_is_checked() {
        assert_eq!(check_layout::<Aligned>(), Ok(()));
        let wgsl = Aligned::wgsl();
        assert!(wgsl.contains("struct Aligned {\n    ws_position: vec3<f32>,\n    radius: f32,\n    view_from_world: array<mat4x4<f32>, 2>,\n    extent: vec2<f32>,\n    count: u32,\n};"), "{wgsl}");
        assert_eq!(Aligned::fields()[2], ("view_from_world", 16, Some("array<mat4x4<f32>, 2>".into())));
        assert_eq!([<[[f32; 4]; 3]>::wgsl_type(), <[u32; 2]>::wgsl_type(), <[f32; 16]>::wgsl_type(), <[i32; 7]>::wgsl_type()], ["array<vec4<f32>, 3>", "vec2<u32>", "mat4x4<f32>", "array<i32, 7>"]);
        assert_eq!(check_layout::<Misaligned>(), Err("Misaligned.ws_position: offset 4 in Rust, 16 in WGSL".into()));
        assert_eq!(check_layout::<Padded>(), Ok(()));
        assert!(!Padded::wgsl().contains("_pad"), "{}", Padded::wgsl());
        assert_eq!(check_layout::<Unpadded>(), Err("Unpadded: 20 bytes in Rust (20 before its padding), 32 in WGSL".into()));
        assert_eq!(check_layout::<BufferPadded>(), Ok(()));
    }

    #[test]
    fn constants_round_trip_through_naga() {
        let values = [("A", Value::U32(7)), ("B", Value::I32(-3)), ("C", Value::F32(2e-5)), ("D", Value::F32(80.0)), ("E", Value::F32(0.1))];
        let source = constants(&values);
        let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        assert_eq!(module.constants.len(), values.len());
        for ((_, c), (name, value)) in module.constants.iter().zip(values) {
            assert_eq!(c.name.as_deref(), Some(name));
            let literal = match &module.global_expressions[c.init] {
                naga::Expression::Literal(l) => *l,
                other => panic!("{name}: {other:?}"),
            };
            let parsed = match literal {
                naga::Literal::U32(v) => Value::U32(v),
                naga::Literal::I32(v) => Value::I32(v),
                naga::Literal::F32(v) => Value::F32(v),
                other => panic!("{name}: {other:?}"),
            };
            assert_eq!(parsed, value, "{name}");
        }
    }
}
