//! The tables the front ends print as JSON: every technique with its parameters
//! (`penumbra techniques --json`, Python `penumbra.techniques()`) and the facts of a scene
//! (`penumbra scene info --json`, Python `Scene.info()`).

use penumbra::{ParamKind, REGISTRY};
use penumbra_scene::{AlphaMode, LightKind, Material, Scene};
use serde_json::{Value, json};

/// One row per technique of the registry, in its order: name, description, quick settings,
/// parameters (key, type, accepts, default, doc, range or choices), rules, frame inputs, what
/// it does with cut-outs and translucent casters, debug AOVs.
pub fn techniques_json() -> Value {
    let rows: Vec<Value> = REGISTRY
        .iter()
        .map(|t| {
            json!({
                "name": t.name,
                "description": t.description,
                "quick": t.quick,
                "params": t.params.iter().map(param_json).collect::<Vec<_>>(),
                "rules": t.rules.iter().map(|r| json!({ "keys": r.keys, "doc": r.doc })).collect::<Vec<_>>(),
                "frame_inputs": t.frame_inputs.iter().map(|f| f.name()).collect::<Vec<_>>(),
                "materials": { "cutouts": t.materials.cutouts, "translucent": t.materials.translucent },
                "debug_aovs": t.debug_aovs.iter().map(|a| json!({ "name": a.name, "doc": a.doc })).collect::<Vec<_>>(),
            })
        })
        .collect();
    Value::Array(rows)
}

/// One row per ambient-occlusion method of `penumbra::ambient_occlusion::AO_REGISTRY`, in its
/// order (`penumbra techniques --ao --json`, Python `penumbra.ao_methods()`): name,
/// description, parameters (keys as `--set ao.KEY` takes them, without the prefix), rules,
/// frame inputs, what its occluders make of cut-outs and translucent surfaces. An infinite range
/// end is `null`.
pub fn ao_methods_json() -> Value {
    let rows: Vec<Value> = penumbra::ambient_occlusion::AO_REGISTRY
        .iter()
        .map(|m| {
            json!({
                "name": m.name,
                "description": m.description,
                "params": m.params.iter().map(param_json).collect::<Vec<_>>(),
                "rules": m.rules.iter().map(|r| json!({ "keys": r.keys, "doc": r.doc })).collect::<Vec<_>>(),
                "frame_inputs": m.frame_inputs.iter().map(|f| f.name()).collect::<Vec<_>>(),
                "materials": { "cutouts": m.materials.cutouts, "translucent": m.materials.translucent },
            })
        })
        .collect();
    Value::Array(rows)
}

fn param_json(p: &penumbra::ParamDesc) -> Value {
    let mut row = json!({
        "key": p.key,
        "type": match p.kind {
            ParamKind::Int { .. } => "int",
            ParamKind::Float { .. } => "float",
            ParamKind::Bool => "bool",
            ParamKind::Choice(_) => "choice",
            ParamKind::Text => "text",
        },
        "accepts": p.kind.to_string(),
        "default": p.default,
        "doc": p.doc,
    });
    match p.kind {
        ParamKind::Int { min, max } => {
            row["min"] = min.into();
            row["max"] = max.into();
        }
        ParamKind::Float { min, max } => {
            row["min"] = min.into();
            row["max"] = max.into();
        }
        ParamKind::Choice(words) => row["choices"] = words.into(),
        ParamKind::Bool | ParamKind::Text => {}
    }
    row
}

/// The kind of a light, as `scene info` names it.
pub fn light_kind(kind: &LightKind) -> &'static str {
    match kind {
        LightKind::Directional { .. } => "directional",
        LightKind::Point { .. } => "point",
        LightKind::Spot { .. } => "spot",
        LightKind::Area(_) => "area",
    }
}

/// Counts of meshes, triangles, materials (each with its alpha mode, cutoff, alpha and
/// texture), images, lights and cameras, and the bounds.
pub fn scene_info_json(scene: &Scene) -> Value {
    let bounds = scene.bounds();
    json!({
        "name": scene.name,
        "meshes": scene.meshes.len(),
        "triangles": scene.triangle_count(),
        "materials": scene.materials.len(),
        "material_details": scene.materials.iter().map(|m| material_json(scene, m)).collect::<Vec<_>>(),
        "images": scene.images.iter().map(|i| json!({"name": i.name, "width": i.width, "height": i.height})).collect::<Vec<_>>(),
        "lights": scene.lights.iter().map(|l| json!({"name": l.name, "kind": light_kind(&l.kind)})).collect::<Vec<_>>(),
        "cameras": scene.cameras.len(),
        "bounds": {"min": bounds.min.to_array().map(round), "max": bounds.max.to_array().map(round)},
    })
}

/// glTF's name of an alpha mode.
pub fn mode_name(mode: AlphaMode) -> &'static str {
    match mode {
        AlphaMode::Opaque => "OPAQUE",
        AlphaMode::Mask => "MASK",
        AlphaMode::Blend => "BLEND",
    }
}

fn material_json(scene: &Scene, material: &Material) -> Value {
    let texture = material.base_color_texture.as_ref().map(|t| {
        json!({
            "image": t.image,
            "image_name": scene.images[t.image].name,
            "tex_coord": t.tex_coord,
            "transformed": t.transform != glam::Affine2::IDENTITY,
        })
    });
    json!({
        "name": material.name,
        "alpha_mode": mode_name(material.alpha_mode),
        "alpha_cutoff": round(material.alpha_cutoff),
        "alpha": round(material.alpha),
        "double_sided": material.double_sided,
        "texture": texture,
    })
}

/// A coordinate rounded to 6 significant digits, so that f32 noise (0.30000001) does not show.
pub fn round(x: f32) -> f64 {
    format!("{x:.6e}").parse().expect("a number formats and parses")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_technique_has_a_row_with_its_parameters() {
        let rows = techniques_json();
        let rows = rows.as_array().unwrap();
        assert_eq!(rows.len(), REGISTRY.len());
        for (row, t) in rows.iter().zip(REGISTRY) {
            assert_eq!(row["name"], t.name);
            assert_eq!(row["params"].as_array().unwrap().len(), t.params.len());
        }
    }

    #[test]
    fn scene_info_counts_what_the_scene_holds() {
        let scene = penumbra_scene::builtin::by_name("foliage").unwrap();
        let info = scene_info_json(&scene);
        assert_eq!(info["triangles"], scene.triangle_count());
        assert_eq!(info["lights"].as_array().unwrap().len(), scene.lights.len());
        assert!(info["material_details"].as_array().unwrap().iter().any(|m| m["alpha_mode"] == "MASK"));
    }
}
