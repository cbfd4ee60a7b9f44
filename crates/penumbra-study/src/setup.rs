//! A scene made renderable from a request: loaded (a built-in name or a file), then given a
//! camera, its extra lights, an ambient term and a moved camera, and validated. `render`,
//! `compare`, `bench` and the Python `Renderer` all go through [`prepare`], in this order, so
//! that one request is one scene everywhere.

use penumbra_scene::look::{self, Look};
use penumbra_scene::{Camera, Light, LoadOptions, Projection, Scene};

/// What `--look-from`/`--look-at`/`--fov` (Python: `Renderer.look`) ask of the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LookRequest {
    /// Move it (and maybe change its field of view).
    Look(Look),
    /// Only change its field of view.
    Fov(f32),
}

/// The request of an eye, a target and a field of view (degrees), checked: both points or
/// neither, a field of view in (0, 180); `None` when nothing is asked.
pub fn look_request(ws_eye: Option<glam::Vec3>, ws_target: Option<glam::Vec3>, fov_degrees: Option<f32>) -> anyhow::Result<Option<LookRequest>> {
    if let Some(fov) = fov_degrees
        && !(fov.is_finite() && fov > 0.0 && fov < 180.0)
    {
        anyhow::bail!("--fov: '{fov}' is not a number of degrees in (0, 180)");
    }
    for (flag, point) in [("--look-from", ws_eye), ("--look-at", ws_target)] {
        if let Some(p) = point
            && !p.is_finite()
        {
            anyhow::bail!("{flag}: ({}, {}, {}) is not a finite point", p.x, p.y, p.z);
        }
    }
    match (ws_eye, ws_target) {
        (None, None) => Ok(fov_degrees.map(LookRequest::Fov)),
        (Some(ws_eye), Some(ws_target)) => Ok(Some(LookRequest::Look(Look { ws_eye, ws_target, fov_degrees }))),
        (Some(_), None) => anyhow::bail!("--look-from needs --look-at (the point the camera looks at)"),
        (None, Some(_)) => anyhow::bail!("--look-at needs --look-from (the point the camera looks from)"),
    }
}

impl LookRequest {
    /// `camera` with this request applied, for a scene with bounds `ws_bounds`.
    pub fn apply(&self, camera: &Camera, ws_bounds: &penumbra_scene::Bounds) -> anyhow::Result<Camera> {
        let look = match *self {
            LookRequest::Look(look) => look,
            // The camera keeps its pose (its roll too) and depth range.
            LookRequest::Fov(fov) => {
                let mut kept = camera.clone();
                match &mut kept.projection {
                    Projection::Perspective { yfov, .. } => *yfov = fov.to_radians(),
                    Projection::Orthographic { .. } => anyhow::bail!("--fov: {}", look::LookError::Orthographic(camera.name.clone())),
                }
                return Ok(kept);
            }
        };
        look.apply(camera, ws_bounds).map_err(|e| anyhow::anyhow!("--look-from/--look-at/--fov: {e}"))
    }
}

/// Loads a built-in scene by name or a scene file; `opaque` renders every material opaque
/// (`--opaque`).
pub fn load(name_or_path: &str, options: &LoadOptions, opaque: bool) -> anyhow::Result<Scene> {
    let mut scene = penumbra_scene::load_named_or_path_with(name_or_path, options)?;
    if opaque {
        scene.make_opaque();
    }
    Ok(scene)
}

/// How a loaded scene is made renderable.
#[derive(Clone, Debug, Default)]
pub struct Prepare {
    /// The camera that renders (`--camera`).
    pub camera: usize,
    /// Constant ambient radiance, over the scene's own (`--ambient`).
    pub ambient: Option<f32>,
    /// Lights added to the scene's own, in the `--light` grammar.
    pub lights: Vec<String>,
    pub look: Option<LookRequest>,
}

/// Checks one `--light` spec, as [`prepare`] will read it.
pub fn parse_light(spec: &str) -> anyhow::Result<penumbra_scene::LightKind> {
    penumbra_scene::light_spec::parse(spec).map_err(|e| anyhow::anyhow!("--light {spec}: {e}"))
}

/// Adds the `--light` specs to `scene`'s lights, named `--light 0`, `--light 1`, ….
pub fn push_lights(scene: &mut Scene, specs: &[String]) -> anyhow::Result<()> {
    for (i, spec) in specs.iter().enumerate() {
        let kind = parse_light(spec)?;
        scene.lights.push(Light { name: format!("--light {i}"), kind });
    }
    Ok(())
}

/// An ambient-occlusion method by name with its parameters (`ao.` keys, prefix removed),
/// checked before any device opens; [`AoRequest::build`] makes it for a renderer.
#[derive(Clone, Debug)]
pub struct AoRequest {
    pub desc: &'static penumbra::ambient_occlusion::AoDesc,
    pub sets: Vec<(String, String)>,
}

impl AoRequest {
    /// `--ao NAME` with the `ao.KEY=VALUE` assignments of `sets` (other keys are ignored: the
    /// technique's), checked. Messages name the flags.
    pub fn parse(name: &str, sets: &[(String, String)]) -> anyhow::Result<AoRequest> {
        let desc = penumbra::ambient_occlusion::find(name).map_err(|e| anyhow::anyhow!("--ao {name}: {e}"))?;
        let (_, sets) = penumbra::ambient_occlusion::split_sets(sets);
        desc.parse(&sets)?;
        Ok(AoRequest { desc, sets })
    }

    /// Builds it for `renderer`, for its `render_with`.
    pub fn build<'a>(&self, renderer: &penumbra::Renderer<'a>) -> anyhow::Result<penumbra::ambient_occlusion::BuiltAo<'a>> {
        Ok(renderer.build_ambient_occlusion(self.desc.name, &self.sets)?)
    }
}

/// Makes `scene` (loaded as `name_or_path`, which messages name) renderable from camera
/// `request.camera`: an automatic framing when it has no camera, the ambient term, the extra
/// lights after its own, a default sun (with a warning) when it then has neither a light nor
/// an ambient term (the ambient sky counts as light; the sun is placed from the
/// camera before the look moves it, so moving the camera never moves that light), the camera
/// moved, and the whole validated.
pub fn prepare(mut scene: Scene, name_or_path: &str, request: &Prepare) -> anyhow::Result<Scene> {
    let camera = request.camera;
    if scene.cameras.is_empty() {
        log::info!("{name_or_path} has no camera; framing it automatically");
        let auto = penumbra_scene::builtin::auto_camera(&scene);
        scene.cameras.push(auto);
    }
    let Some(eye) = scene.cameras.get(camera).cloned() else {
        anyhow::bail!("--camera {camera}: the scene has {} camera(s)", scene.cameras.len());
    };
    if let Some(ambient) = request.ambient {
        if !(ambient.is_finite() && ambient >= 0.0) {
            anyhow::bail!("--ambient must be a finite radiance ≥ 0, got {ambient}");
        }
        scene.ambient = glam::Vec3::splat(ambient);
    }
    push_lights(&mut scene, &request.lights)?;
    if scene.lights.is_empty() && scene.ambient == glam::Vec3::ZERO {
        log::warn!(
            "{name_or_path} has no lights: lighting it with a default sun from above and behind the camera \
             (add lights with --light, see --help)"
        );
        scene.lights.push(penumbra_scene::light_spec::default_light(&eye));
    }
    if let Some(look) = request.look {
        let bounds = scene.bounds();
        scene.cameras[camera] = look.apply(&scene.cameras[camera], &bounds)?;
    }
    Ok(penumbra_scene::validate::validate(scene)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_look_needs_both_points_and_a_field_of_view_in_range() {
        let p = Some(glam::Vec3::ONE);
        assert_eq!(look_request(None, None, None).unwrap(), None);
        assert_eq!(look_request(None, None, Some(30.0)).unwrap(), Some(LookRequest::Fov(30.0)));
        assert!(look_request(p, None, None).unwrap_err().to_string().contains("--look-from needs --look-at"));
        assert!(look_request(None, p, None).unwrap_err().to_string().contains("--look-at needs --look-from"));
        for fov in [0.0, 180.0, f32::NAN, -5.0] {
            assert!(look_request(None, None, Some(fov)).unwrap_err().to_string().starts_with("--fov: "), "{fov}");
        }
        let e = look_request(Some(glam::Vec3::splat(f32::INFINITY)), p, None).unwrap_err().to_string();
        assert!(e.starts_with("--look-from: ") && e.contains("finite"), "{e}");
    }

    #[test]
    fn prepare_adds_lights_after_the_scene_own_and_names_a_missing_camera() {
        let scene = load("plane-sphere", &LoadOptions::default(), false).unwrap();
        let own = scene.lights.len();
        let request = Prepare { lights: vec!["point:0,3,0:10".into()], ..Default::default() };
        let prepared = prepare(scene.clone(), "plane-sphere", &request).unwrap();
        assert_eq!(prepared.lights.len(), own + 1);
        assert_eq!(prepared.lights[own].name, "--light 0");
        let e = prepare(scene.clone(), "plane-sphere", &Prepare { camera: 7, ..Default::default() }).unwrap_err().to_string();
        assert!(e.starts_with("--camera 7: the scene has"), "{e}");
        let e = prepare(scene, "plane-sphere", &Prepare { lights: vec!["lamp:1".into()], ..Default::default() }).unwrap_err().to_string();
        assert!(e.starts_with("--light lamp:1: "), "{e}");
    }

    #[test]
    fn the_ambient_sky_counts_as_light_and_ao_requests_are_checked() {
        let mut scene = load("plane-sphere", &LoadOptions::default(), false).unwrap();
        scene.lights.clear();
        let lit = |ambient| prepare(scene.clone(), "plane-sphere", &Prepare { ambient, ..Default::default() }).unwrap().lights.len();
        assert_eq!(lit(None), 1, "a default sun without any light");
        assert_eq!(lit(Some(0.5)), 0, "no sun under an ambient sky");
        let sets = |k: &str, v: &str| vec![(k.to_string(), v.to_string()), ("bias".to_string(), "0.1".to_string())];
        assert_eq!(AoRequest::parse("reference", &sets("ao.samples", "16")).unwrap().sets, vec![("samples".to_string(), "16".to_string())]);
        for (name, k, v) in [("hemisphere", "ao.samples", "1"), ("reference", "ao.samples", "0"), ("reference", "ao.radius", "-1"), ("reference", "ao.radius", "nan"), ("none", "ao.samples", "4")] {
            let e = AoRequest::parse(name, &sets(k, v)).unwrap_err().to_string();
            assert!(e.contains("ao") && !e.contains('\n'), "{name} {k}={v}: {e}");
        }
    }
}
