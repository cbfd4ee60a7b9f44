//! The CPU half of every technique's setup, without a device: what a scene reaches before any
//! GPU work once it validates. Each stage calls the function the technique's `construct` calls,
//! at the technique's default parameters (from the registry), so a scene that breaks a stage
//! here breaks the technique there. The `setup` fuzz target (fuzz/) hands every scene it makes
//! to [`run`]; a stage's `Err` is a clean refusal, a panic or a hang is a bug.

use crate::{Error, registry};
use penumbra_scene::{LightKind, Scene};
use penumbra_trace::{PixelCamera, ReferenceScene, ReferenceSettings, TracedSettings};
use std::sync::atomic::AtomicBool;

/// The image the reference stage traces: a few pixels, enough to run every light's estimator.
const REFERENCE_SIZE: u32 = 8;

/// How one stage ended: `Ok` holds a count that says what it made.
pub struct Outcome {
    pub stage: &'static str,
    pub result: Result<usize, Error>,
    pub ms: f64,
}

/// Runs every stage on `scene` (validated; without a camera, the CLI's fallback
/// `builtin::auto_camera`) and says how each ended.
pub fn run(scene: &Scene) -> Vec<Outcome> {
    let camera = scene.cameras.first().cloned().unwrap_or_else(|| penumbra_scene::builtin::auto_camera(scene));
    let defaults = |technique: &str| registry::find(technique).and_then(|desc| Ok(desc.parse(&[])?));
    let view = crate::frame::View::new(&camera, 1.0);
    let stages: [(&'static str, &dyn Fn() -> Result<usize, Error>); 7] = [
        ("reference", &|| reference(scene, &camera)),
        ("shadow_volume", &|| defaults("shadow_volume").map(|p| crate::shadow_volume::cpu_setup(scene, &view, &p))),
        ("planar_projection", &|| defaults("planar_projection").and_then(|p| planar_projection(scene, &p))),
        ("area_subdivision", &|| defaults("area_subdivision").and_then(|p| area_subdivision(scene, &p))),
        ("light_map", &|| defaults("light_map").and_then(|p| light_map(scene, &p).map_err(Error::Invalid))),
        ("radiosity", &|| defaults("radiosity").and_then(|p| Ok(crate::radiosity::mesh_scene(scene, &p)?.display_triangles().len()))),
        ("multi_point", &|| defaults("multi_point").map(|p| emitter_points(scene, &p))),
    ];
    (stages.into_iter())
        .map(|(stage, run)| {
            let start = std::time::Instant::now();
            let result = run();
            Outcome { stage, result, ms: start.elapsed().as_secs_f64() * 1e3 }
        })
        .collect()
}

/// The BVH build and every light's estimator at a few traced pixels (`reference`, and what
/// `ray_traced` uploads).
fn reference(scene: &Scene, camera: &penumbra_scene::Camera) -> Result<usize, Error> {
    let reference = ReferenceScene::new(scene).map_err(|e| Error::Invalid(e.to_string()))?;
    let settings = TracedSettings { spp: 1, reference: ReferenceSettings { light_samples: 4, seed: 0 }, terminator: Default::default(), ambient_occlusion: None };
    let camera = PixelCamera::from_camera(camera, REFERENCE_SIZE, REFERENCE_SIZE);
    let image = penumbra_trace::render_traced(&reference, &camera, &settings, &|_| {}, &AtomicBool::new(false)).map_err(|e| Error::Invalid(e.to_string()))?;
    Ok(image.radiance.len())
}

/// The planar receivers and each mesh's cast (`planar_projection`).
fn planar_projection(scene: &Scene, params: &crate::Params) -> Result<usize, Error> {
    use crate::planar_projection::receivers::{ReceiverSettings, Selection, find_receivers};
    let settings = ReceiverSettings { angle_tolerance: (params.float("angle_tolerance") as f32).to_radians(), min_fraction: params.float("min_fraction") as f32 };
    let found = find_receivers(scene, &Selection::parse(params.text("receivers")), &settings).map_err(Error::Invalid)?;
    let abilities = crate::alpha_casters::Abilities { textured_translucency: true, blending: true };
    crate::alpha_casters::mesh_casts(scene, "planar_projection", abilities);
    Ok(found.len())
}

/// The casters' BVH, cut-outs' polygons and every light's exact shadow polygons
/// (`area_subdivision`).
fn area_subdivision(scene: &Scene, params: &crate::Params) -> Result<usize, Error> {
    let casters = crate::area_subdivision::Casters::new(scene, true, params.int("cutout_triangles") as usize)?;
    let mut receivers = 0;
    for light in 0..scene.lights.len() {
        receivers += crate::area_subdivision::subdivide_light(scene, &casters, light)?.0.len();
    }
    Ok(receivers)
}

/// The charts, from the file's TEXCOORD_1 or generated, and the texels they cover
/// (`light_map`; the bake is the reference's estimator, run by the reference stage).
fn light_map(scene: &Scene, params: &crate::Params) -> Result<usize, String> {
    let (density, max_size) = (params.float("texels_per_metre") as f32, params.int("max_size") as u32);
    let atlas = match crate::light_map::from_file(scene, density, max_size) {
        Some(atlas) => atlas,
        None => crate::light_map::atlas(scene, density, max_size)?,
    };
    Ok(crate::light_map::coverage(&atlas).iter().filter(|&&c| c).count())
}

/// Every area light's points (`multi_point`, `layered_attenuation`, `reference light_points`).
fn emitter_points(scene: &Scene, params: &crate::Params) -> usize {
    let (count, pattern) = (params.int("samples") as u32, params.choice("pattern"));
    (scene.lights.iter().enumerate())
        .filter_map(|(l, light)| match &light.kind {
            LightKind::Area(area) => Some(penumbra_trace::emitter_points::emitter_points(scene, area, l, count, pattern, 0).len()),
            _ => None,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every stage runs on built-in scenes with each kind of light and makes something. (Not
    /// `foliage`: area_subdivision's polygons of its 280 cut-out leaves take minutes.)
    #[test]
    fn every_stage_runs_on_the_built_in_scenes() {
        for name in ["plane-sphere", "cornell", "spot-room", "area-light"] {
            let scene = penumbra_scene::validate::validate(penumbra_scene::builtin::by_name(name).unwrap()).unwrap();
            for Outcome { stage, result, .. } in run(&scene) {
                let made = result.unwrap_or_else(|e| panic!("{name}: {stage}: {e}"));
                assert!(made > 0 || stage == "multi_point" || stage == "planar_projection", "{name}: {stage} made nothing");
            }
        }
    }
}
