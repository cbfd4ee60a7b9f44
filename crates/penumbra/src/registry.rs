//! The one list of techniques. `penumbra techniques`, `penumbra compare --techniques all`, the
//! shader validation test and the test matrix all read [`REGISTRY`]; nothing else lists
//! techniques. A technique adds its `DESC` here and nowhere else.

use crate::Error;
use crate::technique::TechniqueDesc;
use crate::{area_subdivision, layered_attenuation, light_map, multi_point, none, penumbra_map, planar_projection, projective_texture, radiosity, ray_traced, reference, shadow_map, shadow_volume};

/// Every technique penumbra has, by name; the reference first.
pub static REGISTRY: &[TechniqueDesc] =
    &[reference::DESC, none::DESC, planar_projection::DESC, projective_texture::DESC, shadow_volume::DESC, shadow_map::DESC, penumbra_map::DESC, multi_point::DESC, layered_attenuation::DESC, ray_traced::DESC, area_subdivision::DESC, light_map::DESC, radiosity::DESC];

/// Finds a technique by name; the error lists the known names.
pub fn find(name: &str) -> Result<&'static TechniqueDesc, Error> {
    REGISTRY.iter().find(|t| t.name == name).ok_or_else(|| Error::UnknownTechnique {
        name: name.to_string(),
        known: REGISTRY.iter().map(|t| t.name).collect::<Vec<_>>().join(", "),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_default_and_quick_setting_parses() {
        for (i, t) in REGISTRY.iter().enumerate() {
            assert!(REGISTRY[..i].iter().all(|u| u.name != t.name), "{} is registered twice", t.name);
            t.parse(&[]).unwrap_or_else(|e| panic!("{}: the defaults break a rule: {e}", t.name));
            t.quick_params().unwrap_or_else(|e| panic!("{}: the quick settings do not parse: {e}", t.name));
            for (j, p) in t.params.iter().enumerate() {
                assert!(t.params[..j].iter().all(|q| q.key != p.key), "{}.{} is declared twice", t.name, p.key);
            }
            for rule in t.rules {
                assert!(rule.keys.iter().all(|k| t.params.iter().any(|p| p.key == *k)), "{}: a rule names an undeclared key", t.name);
            }
        }
    }
}
