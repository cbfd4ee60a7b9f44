//! Constants shared by Rust and WGSL, written once in Rust: a module's `const` declarations
//! are generated from the Rust values and composed in front of its source, so the two sides
//! cannot drift apart.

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

#[cfg(test)]
mod tests {
    use super::*;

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
