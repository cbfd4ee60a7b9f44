//! The viewer's loop: one renderer per scene, camera and viewport size, one technique per
//! choice of technique and parameters over it, and a window frame per turn.

use crate::camera::{Mode, ViewerCamera};
use crate::display::{Source, SourceKind, Viewport};
use crate::lights::LightEdits;
use crate::reference_error::{FrameKey, Job};
use crate::split::{self, Split};
use crate::timings::TimingChart;
use crate::widgets::{AoValues, ParamValues, parameter_widgets};
use crate::window::Window;
use crate::{ViewConfig, shell_word};
use penumbra::ambient_occlusion::BuiltAo;
use penumbra::{BuiltTechnique, FrameSettings, REGISTRY, Renderer};
use penumbra_gpu::wgpu;
use penumbra_gpu::GpuContext;
use penumbra_scene::look::Look;
use penumbra_scene::{Bounds, Camera, Scene};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The controls panel's width in points; the viewport is the rest of the window.
const PANEL_WIDTH: f32 = 320.0;

/// What the viewport shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    Radiance,
    /// S_l of one light, as grey.
    Visibility(usize),
    /// One of the technique's debug AOVs, its first channel scaled to its range.
    DebugAov(&'static str),
    /// ΔS against the reference for one light, traced in the background.
    Error(usize),
    /// AO of the ambient sky, as grey (1 without an ambient-occlusion method).
    AmbientOcclusion,
}

/// The viewer's state that outlives renderers: what the user chose.
struct Model {
    scene_arg: String,
    base_camera: Camera,
    ws_bounds: Bounds,
    /// The lights of the renderer on screen (some may be switched off).
    light_count: usize,
    lights: LightEdits,
    camera: ViewerCamera,
    values: ParamValues,
    /// The parameters the technique on screen was built from.
    built: Option<ParamValues>,
    /// The ambient-occlusion method chosen, and the one on screen was built from.
    ao: AoValues,
    ao_built: Option<AoValues>,
    /// The uniform sky's radiance (`--ambient`); a change makes a new renderer.
    ambient: f32,
    error: Option<String>,
    message: Option<String>,
    exposure: f32,
    view: View,
    continuous: bool,
    /// A second technique right of a divider, on the same frame.
    split: Option<Split>,
    /// The reference traced for the error view, and what it found.
    job: Option<Job>,
    error_status: Option<String>,
    timings: TimingChart,
    /// The viewport in window pixels, as the last UI pass laid it out.
    viewport_origin: [u32; 2],
    viewport_size: [u32; 2],
    requests: Requests,
}

/// What the UI asked for during one pass, handled after it.
#[derive(Default)]
struct Requests {
    rebuild_technique: bool,
    rebuild_ao: bool,
    rerender: bool,
    screenshot: bool,
    load: Option<PathBuf>,
}

/// Why a renderer's loop ended.
enum Next {
    Quit,
    /// The camera or the viewport changed: a new renderer over the same scene.
    Rebuild,
    /// A file was dropped on the window.
    Load(PathBuf),
}

/// Frame times, for the report `--frames` prints: the viewer's whole frame against the bare
/// `Renderer::render` inside it.
#[derive(Default)]
struct Stats {
    rendered: u32,
    viewer_ms: Vec<f64>,
    bare_ms: Vec<f64>,
    /// Events and the egui pass.
    ui_ms: Vec<f64>,
    /// Painting the viewport and the panel, and presenting.
    present_ms: Vec<f64>,
    /// Making a renderer and building the technique over it: what a camera move costs.
    rebuild_ms: Vec<f64>,
}

impl Stats {
    fn summary(&self, model: &Model) -> Option<String> {
        // The first frames compile shaders (Mesa compiles at the first draw).
        let skip = |v: &[f64]| -> Option<f64> {
            let mut v: Vec<f64> = v.iter().copied().skip(if v.len() > 3 { 2 } else { 0 }).collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied()
        };
        let (viewer, bare) = (skip(&self.viewer_ms)?, skip(&self.bare_ms)?);
        let (ui, present) = (skip(&self.ui_ms)?, skip(&self.present_ms)?);
        // Each frame's own overhead: on a loaded machine the two medians come from different
        // frames, and their difference is mostly the noise of the bare frame.
        let overhead: Vec<f64> = self.viewer_ms.iter().zip(&self.bare_ms).map(|(v, b)| v - b).collect();
        let overhead = skip(&overhead)?;
        // The first build also compiles the pipelines' shaders; later ones may find them cached.
        let rebuild = self.rebuild_ms.first().copied().unwrap_or(0.0);
        let [w, h] = model.viewport_size;
        Some(format!(
            "viewer: {} frames of {w}x{h}, {} on {}: viewer frame {viewer:.1} ms ({:.1} fps), bare frame (Renderer::render) {bare:.1} ms, UI overhead {overhead:.1} ms = {:.1} % of the bare frame (medians; events + egui {ui:.1} ms, paint + present {present:.1} ms); renderer + technique build {rebuild:.0} ms",
            self.rendered,
            model.values.desc.name,
            model.scene_arg,
            1000.0 / viewer,
            100.0 * overhead / bare
        ))
    }
}

pub fn run(mut config: ViewConfig) -> anyhow::Result<()> {
    // The technique and its parameters are checked before any window or device opens, with
    // the command line's errors.
    let desc = penumbra::registry::find(&config.technique)?;
    let params = desc.parse(&config.sets)?;
    desc.check(&params, &config.scene)?;
    if let Some(path) = &config.screenshot
        && !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        anyhow::bail!("--screenshot {}: the screenshot must be a .png file", path.display());
    }
    let event_loop = Window::open_event_loop()?;
    let gpu = GpuContext::new()?;
    gpu.check_image_size(config.viewport[0], config.viewport[1])?;
    let inner = [config.viewport[0] + PANEL_WIDTH as u32, config.viewport[1]];
    let mut window = Window::new(event_loop, &gpu, "penumbra view", inner)?;
    // The config keeps the rest; the scene is the loop's, replaced by dropped files.
    let mut scene = std::mem::take(&mut config.scene);
    let camera_index = config.settings.camera;
    let ao_desc = penumbra::ambient_occlusion::find(&config.ao)?;
    ao_desc.parse(&config.ao_sets)?;
    let values = ParamValues::new(desc, &config.sets);
    let mut model = Model::new(&scene, camera_index, config.scene_arg.clone(), values, config.initial_look, config.exposure, config.viewport);
    model.ao = AoValues::new(ao_desc, &config.ao_sets);
    let mut stats = Stats::default();
    let mut fitted = false;
    loop {
        scene.cameras[camera_index] = model.frame_camera();
        scene.lights = model.lights.lights();
        scene.ambient = glam::Vec3::splat(model.ambient);
        match frames(&mut window, &gpu, &scene, &mut model, &config, &mut stats, &mut fitted)? {
            Next::Quit => break,
            Next::Rebuild => {}
            Next::Load(path) => load_dropped(&config.load, &path, &mut scene, &mut model, camera_index),
        }
    }
    if config.frames.is_some()
        && let Some(summary) = stats.summary(&model)
    {
        println!("{summary}");
    }
    Ok(())
}

/// A file dropped on the window: the scene it holds, loaded as `--scene` loads one, or the
/// loader's error in the panel with the scene kept.
fn load_dropped(load: &crate::SceneLoader, path: &Path, scene: &mut Scene, model: &mut Model, camera_index: usize) {
    match load(path) {
        Ok(loaded) if loaded.cameras.len() > camera_index => {
            model.message = Some(format!("loaded {}", path.display()));
            model.error = None;
            *scene = loaded;
            model.new_scene(scene, camera_index, path.display().to_string());
        }
        Ok(loaded) => model.error = Some(format!("error: {}: --camera {camera_index}: the scene has {} camera(s)", path.display(), loaded.cameras.len())),
        Err(e) => model.error = Some(format!("error: {}: {e:#}", path.display())),
    }
}

impl Model {
    fn new(scene: &Scene, camera: usize, scene_arg: String, values: ParamValues, initial: Option<Look>, exposure: f32, viewport: [u32; 2]) -> Model {
        let base_camera = scene.cameras[camera].clone();
        let ws_bounds = scene.bounds();
        Model {
            scene_arg,
            camera: ViewerCamera::new(&base_camera, ws_bounds, initial),
            base_camera,
            ws_bounds,
            light_count: scene.lights.len(),
            lights: LightEdits::new(&scene.lights),
            values,
            built: None,
            ao: AoValues::new(&penumbra::ambient_occlusion::AO_REGISTRY[0], &[]),
            ao_built: None,
            ambient: scene.ambient.max_element(),
            error: None,
            message: None,
            exposure,
            view: View::Radiance,
            continuous: true,
            split: None,
            job: None,
            error_status: None,
            timings: TimingChart::default(),
            viewport_origin: [PANEL_WIDTH as u32, 0],
            viewport_size: viewport,
            requests: Requests::default(),
        }
    }

    fn new_scene(&mut self, scene: &Scene, camera: usize, scene_arg: String) {
        self.base_camera = scene.cameras[camera].clone();
        self.ws_bounds = scene.bounds();
        self.light_count = scene.lights.len();
        self.lights = LightEdits::new(&scene.lights);
        self.camera = ViewerCamera::new(&self.base_camera, self.ws_bounds, None);
        self.scene_arg = scene_arg;
        self.built = None;
        self.ao_built = None;
        if let View::Visibility(l) | View::Error(l) = self.view
            && l >= self.light_count
        {
            self.view = View::Radiance;
        }
    }

    /// What the error view's reference is traced for: the frame on screen.
    fn frame_key(&self, look: Option<Look>, lights: u64, size: [u32; 2]) -> FrameKey {
        let values = self.built.as_ref().unwrap_or(&self.values);
        FrameKey { scene: self.scene_arg.clone(), look, lights, size, technique: format!("{} {:?}", values.desc.name, values.assignments()) }
    }

    /// The scene camera the next renderer renders from: the user's look applied to the scene's
    /// camera as `render --look-from --look-at --fov` applies it.
    fn frame_camera(&self) -> Camera {
        match self.camera.look() {
            Some(look) => look.apply(&self.base_camera, &self.ws_bounds).unwrap_or_else(|_| self.base_camera.clone()),
            None => self.base_camera.clone(),
        }
    }

    /// Builds the chosen technique over `renderer`, or shows why not (the command line's
    /// error text) and keeps the previous one.
    fn build<'r>(&mut self, renderer: &'r Renderer<'_>) -> Option<BuiltTechnique<'r>> {
        let desc = self.values.desc;
        let built = desc.parse(&self.values.assignments()).map_err(penumbra::Error::from).and_then(|params| desc.build(params, renderer));
        match built {
            Ok(technique) => {
                self.built = Some(self.values.clone());
                self.error = None;
                if let View::DebugAov(name) = self.view
                    && desc.debug_aov(name).is_none()
                {
                    self.view = View::Radiance;
                }
                Some(technique)
            }
            Err(e) => {
                self.error = Some(format!("error: {e}"));
                None
            }
        }
    }

    /// Builds the chosen ambient-occlusion method over `renderer`, or shows why not and
    /// renders without one.
    fn build_ao<'a>(&mut self, renderer: &Renderer<'a>) -> BuiltAo<'a> {
        match renderer.build_ambient_occlusion(self.ao.desc.name, &self.ao.assignments()) {
            Ok(ao) => {
                self.ao_built = Some(self.ao.clone());
                ao
            }
            Err(e) => {
                self.error = Some(format!("error: {e}"));
                self.ao_built = None;
                BuiltAo::none()
            }
        }
    }

    /// `penumbra render` of the frame on screen (the technique as it was built, the
    /// renderer's camera `look`), written to `out`.
    fn render_command(&self, config: &ViewConfig, look: Option<Look>, out: &Path) -> String {
        let values = self.built.as_ref().unwrap_or(&self.values);
        let mut words: Vec<String> = ["penumbra", "render", "--scene", &self.scene_arg, "--technique", values.desc.name].map(String::from).to_vec();
        for (key, value) in values.assignments() {
            words.extend(["--set".to_string(), format!("{key}={value}")]);
        }
        if self.ambient != 0.0 {
            words.extend(["--ambient".to_string(), self.ambient.to_string()]);
        }
        if let Some(ao) = self.ao_built.as_ref().filter(|ao| ao.desc.construct.is_some()) {
            words.extend(["--ao".to_string(), ao.desc.name.to_string()]);
            for (key, value) in ao.assignments() {
                words.extend(["--set".to_string(), format!("ao.{key}={value}")]);
            }
        }
        words.extend(config.reproduce.iter().cloned());
        if self.exposure != 1.0 {
            words.extend(["--exposure".to_string(), self.exposure.to_string()]);
        }
        let [w, h] = self.viewport_size;
        words.extend(["--width".to_string(), w.to_string(), "--height".to_string(), h.to_string()]);
        if let Some(look) = look {
            let point = |p: glam::Vec3| format!("{},{},{}", p.x, p.y, p.z);
            words.extend(["--look-from".to_string(), point(look.ws_eye), "--look-at".to_string(), point(look.ws_target)]);
            if let Some(fov) = look.fov_degrees {
                words.extend(["--fov".to_string(), fov.to_string()]);
            }
        }
        words.extend(["--out".to_string(), out.display().to_string()]);
        words.iter().map(|w| shell_word(w)).collect::<Vec<_>>().join(" ")
    }
}

/// What the viewport draws from while a renderer lives, as views made once.
struct Shown {
    radiance: wgpu::TextureView,
    /// The shown light's S_l as the frame reads it back (with its local term: 0 where the
    /// light cannot reach, as `--aov visibility` writes it), uploaded each frame it is shown.
    visibility: Option<wgpu::TextureView>,
    /// The technique's own radiance (reference, radiosity), uploaded each frame.
    replaced: Option<wgpu::TextureView>,
    /// The debug AOV on screen, uploaded each frame it is shown.
    aov: Option<wgpu::TextureView>,
    /// Split view: the left technique's radiance, kept aside (the texture lives as long as the
    /// renderer), this frame's left view, and the right technique's own radiance.
    left: Option<(wgpu::Texture, wgpu::TextureView)>,
    left_view: Option<wgpu::TextureView>,
    replaced_right: Option<wgpu::TextureView>,
    /// The error view's heat map, for the light it shows.
    error: Option<(usize, wgpu::TextureView)>,
}

impl Shown {
    fn new(renderer: &Renderer<'_>) -> Shown {
        Shown {
            radiance: renderer.targets.radiance.create_view(&Default::default()),
            visibility: None,
            replaced: None,
            aov: None,
            left: None,
            left_view: None,
            replaced_right: None,
            error: None,
        }
    }

    /// The chosen view of the live frame; `split_column`, the divider's viewport column when
    /// the split view is on.
    fn source(&self, view: View, exposure: f32, split_column: Option<u32>) -> Option<Source> {
        if let (View::Radiance, Some(left), Some(column)) = (view, &self.left_view, split_column) {
            let right = self.replaced_right.as_ref().unwrap_or(&self.radiance).clone();
            return Some(Source { view: left.clone(), kind: SourceKind::Radiance, exposure, split: Some((right, column)) });
        }
        let (view, kind) = match view {
            View::Radiance => (self.replaced.as_ref().unwrap_or(&self.radiance), SourceKind::Radiance),
            View::Visibility(_) | View::AmbientOcclusion => (self.visibility.as_ref()?, SourceKind::Grey),
            View::DebugAov(_) => (self.aov.as_ref()?, SourceKind::Grey),
            // The live frame until the reference is traced.
            View::Error(l) => match &self.error {
                Some((shown, map)) if *shown == l => (map, SourceKind::Encoded),
                _ => (self.replaced.as_ref().unwrap_or(&self.radiance), SourceKind::Radiance),
            },
        };
        Some(Source { view: view.clone(), kind, exposure, split: None })
    }
}

/// One renderer's life: frames until the camera, the viewport or the scene changes.
fn frames(window: &mut Window, gpu: &GpuContext, scene: &Scene, model: &mut Model, config: &ViewConfig, stats: &mut Stats, fitted: &mut bool) -> anyhow::Result<Next> {
    let size = model.viewport_size;
    let settings = FrameSettings { width: size[0], height: size[1], ..config.settings.clone() };
    let frame_look = model.camera.look();
    let frame_lights = model.lights.version;
    model.light_count = scene.lights.len();
    let building = Instant::now();
    if let View::Visibility(l) | View::Error(l) = model.view
        && l >= model.light_count
    {
        model.view = View::Radiance;
    }
    let renderer = match Renderer::new(gpu, scene, &settings) {
        Ok(renderer) => Some(renderer),
        Err(e) => {
            model.error = Some(format!("error: {e}"));
            None
        }
    };
    let mut technique = renderer.as_ref().and_then(|r| model.build(r));
    let mut ao = renderer.as_ref().map_or_else(BuiltAo::none, |r| model.build_ao(r));
    let frame_ambient = model.ambient.to_bits();
    stats.rebuild_ms.push(building.elapsed().as_secs_f64() * 1000.0);
    let mut right_technique: Option<BuiltTechnique<'_>> = None;
    let mut shown = renderer.as_ref().map(Shown::new);
    let mut dirty = true;
    // What the held frame was encoded from.
    let mut encoded = None;
    let mut last = Instant::now();
    loop {
        let started = Instant::now();
        let seconds = started.duration_since(last).as_secs_f32().min(0.25);
        last = started;
        let wait = if dirty || model.continuous { Duration::ZERO } else { Duration::from_millis(50) };
        window.pump(gpu, wait);
        if window.close_requested {
            return Ok(Next::Quit);
        }
        let mut ui = window.run_ui(|ui| draw_ui(ui, model, seconds));
        let ui_ms = started.elapsed().as_secs_f64() * 1000.0;
        if !*fitted {
            // Once, make the window's viewport the asked size whatever the panel's real width.
            *fitted = true;
            let [w, h] = window.size();
            let want = [w as i64 + config.viewport[0] as i64 - model.viewport_size[0] as i64, h as i64 + config.viewport[1] as i64 - model.viewport_size[1] as i64];
            if want != [w as i64, h as i64] && want[0] > 0 && want[1] > 0 {
                let _ = window.window.request_inner_size(winit::dpi::PhysicalSize::new(want[0] as u32, want[1] as u32));
            }
        }
        if std::mem::take(&mut model.requests.rebuild_technique)
            && let Some(renderer) = &renderer
            && let Some(rebuilt) = model.build(renderer)
        {
            technique = Some(rebuilt);
            dirty = true;
        }
        if std::mem::take(&mut model.requests.rebuild_ao)
            && let Some(renderer) = &renderer
        {
            // The old method's targets go before the new one's are made.
            drop(std::mem::replace(&mut ao, BuiltAo::none()));
            ao = model.build_ao(renderer);
            dirty = true;
        }
        match (&mut model.split, &renderer) {
            (None, _) => right_technique = None,
            (Some(split), Some(renderer)) if split.rebuild || right_technique.is_none() && split.error.is_none() => {
                if let Some(built) = split.build(renderer) {
                    right_technique = Some(built);
                }
                dirty = true;
            }
            _ => {}
        }
        dirty |= std::mem::take(&mut model.requests.rerender);
        if let (View::Error(light), Some(renderer), Some(built), Some(shown)) = (model.view, &renderer, technique.as_mut(), shown.as_mut()) {
            let key = model.frame_key(frame_look, frame_lights, size);
            error_view(gpu, scene, renderer, built, model, shown, key, light, config.settings.seed);
        }
        let mut bare_ms = None;
        let mut new_image = false;
        if let (Some(renderer), Some(built), Some(shown)) = (&renderer, technique.as_mut(), shown.as_mut())
            && (dirty || model.continuous)
        {
            let start = Instant::now();
            match render(gpu, renderer, built, right_technique.as_mut(), &mut ao, model, shown) {
                Ok(()) => {
                    bare_ms = Some(start.elapsed().as_secs_f64() * 1000.0);
                    stats.rendered += 1;
                    // Re-rendering an unchanged frame (live timings) makes the same image.
                    new_image = dirty;
                    dirty = false;
                }
                Err(e) => {
                    model.error = Some(format!("error: {e}"));
                    technique = None;
                }
            }
        }
        // The live frame while a technique is built over this renderer, else the held one.
        let split_column = model.split.as_ref().map(|s| s.column(size[0]));
        let live = technique.as_ref().and(shown.as_ref()).and_then(|s| s.source(model.view, model.exposure, split_column));
        // The window shows the held frame, encoded (tone-mapped) once per new image rather
        // than every window frame; it stays when the renderer goes.
        let encoding = (model.view, model.exposure.to_bits(), split_column, shown.as_ref().and_then(|s| s.error.as_ref().map(|(l, _)| *l)));
        if let Some(source) = &live
            && (new_image || encoded != Some(encoding))
        {
            window.display.hold(gpu, source, size);
            encoded = Some(encoding);
        }
        let source = live.map(|s| (s, size)).or_else(|| window.display.held());
        let viewport = window.display.held().map(|(source, _)| Viewport { source, origin: model.viewport_origin, size: model.viewport_size });
        let finished = config.frames.is_some_and(|n| stats.rendered >= n);
        screenshots(window, gpu, model, config, finished, source.as_ref().map(|(s, _)| s), viewport.as_ref(), &mut ui, frame_look)?;
        let presenting = Instant::now();
        window.present(gpu, viewport.as_ref(), ui)?;
        if let Some(bare) = bare_ms {
            let frame_ms = started.elapsed().as_secs_f64() * 1000.0;
            model.timings.record_viewer_frame(frame_ms);
            stats.viewer_ms.push(frame_ms);
            stats.bare_ms.push(bare);
            stats.ui_ms.push(ui_ms);
            stats.present_ms.push(presenting.elapsed().as_secs_f64() * 1000.0);
        }
        if finished {
            return Ok(Next::Quit);
        }
        if config.frames.is_some() && technique.is_none() && model.requests.load.is_none() {
            // Nothing will render: a scripted run fails with the panel's error.
            let error = model.error.clone().unwrap_or_else(|| "nothing could be rendered".into());
            anyhow::bail!("{}", error.trim_start_matches("error: "));
        }
        let next = if let Some(path) = model.requests.load.take() {
            Some(Next::Load(path))
        } else if model.camera.look() != frame_look || model.lights.version != frame_lights || model.viewport_size != size || model.ambient.to_bits() != frame_ambient {
            Some(Next::Rebuild)
        } else {
            None
        };
        if let Some(next) = next {
            return Ok(next);
        }
    }
}

/// The scripted run's screenshot (`--screenshot`, after `--frames`), or the screenshot key's
/// `penumbra-N.png`; each prints the `penumbra render` command of the same frame.
#[allow(clippy::too_many_arguments)]
fn screenshots(
    window: &mut Window,
    gpu: &GpuContext,
    model: &mut Model,
    config: &ViewConfig,
    finished: bool,
    source: Option<&Source>,
    viewport: Option<&Viewport>,
    ui: &mut crate::window::Ui,
    frame_look: Option<Look>,
) -> anyhow::Result<()> {
    if finished && let Some(path) = &config.screenshot {
        let (rgba, shot_size) = if config.screenshot_ui {
            window.screenshot_ui(gpu, viewport, ui)?
        } else {
            let source = source.ok_or_else(|| anyhow::anyhow!("nothing rendered to take a screenshot of"))?;
            (window.display.screenshot(gpu, source, model.viewport_size)?, model.viewport_size)
        };
        write_png(path, &rgba, shot_size)?;
        println!("{}", model.render_command(config, frame_look, path));
    } else if std::mem::take(&mut model.requests.screenshot)
        && let Some(source) = source
    {
        let path = next_screenshot_path();
        match window.display.screenshot(gpu, source, model.viewport_size).and_then(|rgba| write_png(&path, &rgba, model.viewport_size)) {
            Ok(()) => {
                let command = model.render_command(config, frame_look, &path);
                println!("{command}");
                let caveat = if model.lights.edited() { " (but with the scene's own lights: the command line cannot edit them)" } else { "" };
                model.message = Some(format!("wrote {}; the same frame{caveat}: {command}", path.display()));
            }
            Err(e) => model.error = Some(format!("error: {e:#}")),
        }
    }
    Ok(())
}

/// Renders one frame and uploads what the viewport needs beyond the frame's own targets.
/// `right`, the split view's second technique, renders after the first's radiance is kept.
fn render(gpu: &GpuContext, renderer: &Renderer<'_>, technique: &mut BuiltTechnique<'_>, right: Option<&mut BuiltTechnique<'_>>, ao: &mut BuiltAo<'_>, model: &mut Model, shown: &mut Shown) -> anyhow::Result<()> {
    let frame = renderer.render_with(technique, ao)?;
    model.timings.record(&frame.timings);
    let size = [renderer.targets.width, renderer.targets.height];
    let upload = |radiance: &[glam::Vec3]| {
        let rgba: Vec<f32> = radiance.iter().flat_map(|c| [c.x, c.y, c.z, 1.0]).collect();
        upload_rgba32f(gpu, "replaced radiance", size, &rgba).create_view(&Default::default())
    };
    shown.replaced = frame.replaced_radiance().map(upload);
    shown.visibility = None;
    if let View::Visibility(_) | View::AmbientOcclusion = model.view {
        let images = renderer.read_images(frame)?;
        let grey = match model.view {
            View::Visibility(l) => images.visibility.get(l),
            _ => Some(&images.ambient_occlusion),
        };
        if let Some(s) = grey {
            let rgba: Vec<f32> = s.iter().flat_map(|&v| [v, v, v, 1.0]).collect();
            shown.visibility = Some(upload_rgba32f(gpu, "S_l or AO", size, &rgba).create_view(&Default::default()));
        }
    }
    shown.left_view = None;
    shown.replaced_right = None;
    if let (Some(right), View::Radiance, Some(split)) = (right, model.view, model.split.as_mut()) {
        shown.left_view = Some(match &shown.replaced {
            Some(view) => view.clone(),
            None => split::keep_left(gpu, renderer, &mut shown.left),
        });
        match renderer.render_with(right, ao) {
            Ok(frame) => shown.replaced_right = frame.replaced_radiance().map(upload),
            Err(e) => {
                split.error = Some(format!("error: {e}"));
                shown.left_view = None;
            }
        }
    }
    shown.aov = None;
    if let View::DebugAov(name) = model.view {
        let images = renderer.debug_aovs(technique, &[name])?;
        if let Some(image) = images.into_iter().find(|i| i.name == name)
            && let Some((_, samples)) = image.channels.first()
        {
            let size = image.size.unwrap_or((renderer.targets.width, renderer.targets.height));
            let rgba = scaled_to_range(samples);
            shown.aov = Some(upload_rgba32f(gpu, name, [size.0, size.1], &rgba).create_view(&Default::default()));
        }
    }
    Ok(())
}

/// A channel scaled from its finite range to [0, 1], as grey RGBA (infinities at the ends).
fn scaled_to_range(samples: &[f32]) -> Vec<f32> {
    let finite = samples.iter().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let span = if hi > lo { hi - lo } else { 1.0 };
    samples.iter().flat_map(|&v| {
        let s = if v.is_finite() { (v - lo) / span } else if v > 0.0 { 1.0 } else { 0.0 };
        [s, s, s, 1.0]
    }).collect()
}

fn upload_rgba32f(gpu: &GpuContext, label: &str, [width, height]: [u32; 2], rgba: &[f32]) -> wgpu::Texture {
    let texture = penumbra_gpu::texture_2d(&gpu.device, label, [width, height], 1, wgpu::TextureFormat::Rgba32Float, wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST);
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
        bytemuck::cast_slice(rgba),
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(16 * width), rows_per_image: Some(height) },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    texture
}

fn write_png(path: &Path, rgba: &[u8], [width, height]: [u32; 2]) -> anyhow::Result<()> {
    let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    penumbra_metrics::write_rgb8_png(path, &rgb, width, height).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// `penumbra-<n>.png` in the working folder, the first that does not exist.
fn next_screenshot_path() -> PathBuf {
    (1..).map(|n| PathBuf::from(format!("penumbra-{n}.png"))).find(|p| !p.exists()).expect("some name is free")
}

/// The error view's turn: starts the reference for this frame when none is traced for it
/// (cancelling a stale one), and shows its heat map once it is done.
#[allow(clippy::too_many_arguments)]
fn error_view(gpu: &GpuContext, scene: &Scene, renderer: &Renderer<'_>, technique: &mut BuiltTechnique<'_>, model: &mut Model, shown: &mut Shown, key: FrameKey, light: usize, seed: u64) {
    if model.job.as_ref().is_none_or(|job| job.key != key) {
        shown.error = None;
        model.error_status = None;
        // The technique's S_l with the frame's local term, as `compare` measures it.
        let started = renderer.render(technique).map_err(anyhow::Error::from).and_then(|frame| Ok(renderer.read_images(frame)?)).and_then(|images| Job::start(key, scene, renderer, images, seed));
        match started {
            Ok(job) => model.job = Some(job),
            Err(e) => {
                model.job = None;
                model.error_status = Some(format!("error: {e:#}"));
                return;
            }
        }
    }
    let Some(job) = model.job.as_mut() else { return };
    if !job.poll() || shown.error.as_ref().is_some_and(|(l, _)| *l == light) {
        return;
    }
    match job.error_map(light).expect("polled done") {
        Ok(map) => {
            model.error_status = Some(format!("misclassified (|ΔS| > 0.5): {:.3} % of surface pixels over {} light(s)", 100.0 * map.misclassified, map.lights));
            let rgba: Vec<f32> = map.rgba.iter().map(|&c| c as f32 / 255.0).collect();
            shown.error = Some((light, upload_rgba32f(gpu, "error map", map.size, &rgba).create_view(&Default::default())));
        }
        Err(e) => model.error_status = Some(format!("error: the reference: {e}")),
    }
}

#[path = "panel.rs"]
mod panel;
use panel::draw_ui;

#[cfg(test)]
#[path = "app_tests.rs"]
mod tests;
