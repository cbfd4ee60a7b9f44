//! Scripted interaction: synthetic pointer events on the viewer's own panel (found through the
//! accessibility tree egui builds, by label), and the viewport's pixels after each, rendered by
//! the same functions the window's loop calls, on a headless device.

use super::*;
use crate::display::Display;
use egui::accesskit;

const SIZE: [u32; 2] = [96, 72];

/// The panel, the viewer state and a renderer of plane-sphere, without a window.
struct Script {
    ctx: egui::Context,
    model: Model,
}

impl Script {
    fn new(scene: &Scene, technique: &str) -> Script {
        let ctx = egui::Context::default();
        ctx.enable_accesskit();
        let values = ParamValues::new(penumbra::registry::find(technique).unwrap(), &[]);
        let model = Model::new(scene, 0, "plane-sphere".into(), values, None, 1.0, SIZE);
        Script { ctx, model }
    }

    /// One UI pass with `events`; every widget's label and value (a combo box's selected
    /// word; its label is its hover text), each with the widget's rect.
    fn pass(&mut self, events: Vec<egui::Event>) -> Vec<(String, egui::Rect)> {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(PANEL_WIDTH + SIZE[0] as f32, 900.0))),
            events,
            ..Default::default()
        };
        let model = &mut self.model;
        let mut output = self.ctx.run_ui(input, |ui| draw_ui(ui, model, 0.0));
        output.textures_delta.clear();
        let update: accesskit::TreeUpdate = output.platform_output.accesskit_update.expect("accesskit is on");
        update
            .nodes
            .iter()
            .filter_map(|(_, node)| Some((node, node.bounds()?)))
            .flat_map(|(node, b)| {
                let rect = egui::Rect::from_min_max(egui::pos2(b.x0 as f32, b.y0 as f32), egui::pos2(b.x1 as f32, b.y1 as f32));
                [node.label(), node.value()].into_iter().flatten().map(move |text| (text.to_string(), rect))
            })
            .collect()
    }

    /// Clicks the widget labelled `text`; with `row`, the one on the same row as the label
    /// `row` (a parameter's widget beside its name).
    fn click(&mut self, text: &str, row: Option<&str>) {
        let widgets = self.pass(Vec::new());
        let row_y = row.map(|r| widgets.iter().find(|(l, _)| l == r).unwrap_or_else(|| panic!("no label {r}")).1.center().y);
        let (_, rect) = widgets
            .iter()
            .filter(|(l, _)| l == text)
            .find(|(_, rect)| row_y.is_none_or(|y| (rect.center().y - y).abs() < 8.0))
            .unwrap_or_else(|| panic!("no widget '{text}' (row {row:?}) among {:?}", widgets.iter().map(|(l, _)| l).collect::<Vec<_>>()));
        let pos = rect.center();
        let button = |pressed| egui::Event::PointerButton { pos, button: egui::PointerButton::Primary, pressed, modifiers: Default::default() };
        self.pass(vec![egui::Event::PointerMoved(pos), button(true)]);
        self.pass(vec![button(false)]);
        // A popup opened by the click shows on the next pass.
        self.pass(Vec::new());
    }
}

/// The technique the model asks for, built over `renderer` if the UI asked, and the viewport's
/// pixels (RGBA8) of its frame in the model's view: what `frames` does each turn.
fn viewport<'r>(gpu: &GpuContext, renderer: &'r Renderer<'_>, model: &mut Model, technique: &mut Option<BuiltTechnique<'r>>, display: &Display) -> Vec<u8> {
    if (std::mem::take(&mut model.requests.rebuild_technique) || technique.is_none())
        && let Some(built) = model.build(renderer)
    {
        *technique = Some(built);
    }
    let mut shown = Shown::new(renderer);
    let mut ao = model.build_ao(renderer);
    render(gpu, renderer, technique.as_mut().expect("a technique"), None, &mut ao, model, &mut shown).unwrap();
    let source = shown.source(model.view, model.exposure, None).expect("a source");
    display.screenshot(gpu, &source, SIZE).unwrap()
}

fn changed(a: &[u8], b: &[u8]) -> usize {
    a.chunks_exact(4).zip(b.chunks_exact(4)).filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 8)).count()
}

#[test]
fn switching_technique_parameter_and_view_changes_the_viewport() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe)");
    let scene = penumbra_scene::load_named_or_path("plane-sphere").unwrap();
    let settings = FrameSettings { width: SIZE[0], height: SIZE[1], camera: 0, spp: 1, seed: 0, terminator: Default::default() };
    let renderer = Renderer::new(&gpu, &scene, &settings).unwrap();
    let display = Display::new(&gpu, wgpu::TextureFormat::Rgba8Unorm);
    let mut script = Script::new(&scene, "none");
    let mut technique = None;
    let unshadowed = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);

    // The technique picker: none → shadow_map casts the sphere's shadow on the ground.
    script.click("none", Some("technique"));
    script.click("shadow_map", None);
    assert_eq!(script.model.values.desc.name, "shadow_map");
    let hard = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    let shadowed = changed(&unshadowed, &hard);
    assert!(shadowed > 50, "shadow_map changed only {shadowed} pixels");
    assert!(script.model.error.is_none(), "{:?}", script.model.error);

    // A parameter: filter none → pcf softens the shadow's edge.
    script.click("none", Some("filter"));
    script.click("pcf", None);
    assert_eq!(script.model.values.value("filter"), Some("pcf"));
    let soft = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    let softened = changed(&hard, &soft);
    assert!(softened > 5 && softened < shadowed, "pcf changed {softened} pixels (the shadow has {shadowed})");

    // A refused combination (pcf with 5 taps is not a square) keeps the technique on screen
    // and shows the command line's error.
    script.model.values.set("taps", "5");
    script.model.requests.rebuild_technique = true;
    let kept = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    assert_eq!(changed(&soft, &kept), 0);
    let cli = penumbra::registry::find("shadow_map").unwrap().parse(&[("filter".into(), "pcf".into()), ("taps".into(), "5".into())]).unwrap_err();
    assert_eq!(script.model.error.as_deref(), Some(format!("error: {cli}").as_str()));
    script.model.values.set("taps", "16");

    // The view: S_l of the light, grey, is not the radiance.
    script.click("radiance", None);
    script.click("S_l, light 0", None);
    assert_eq!(script.model.view, View::Visibility(0));
    let visibility = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    assert!(changed(&soft, &visibility) > 100);
    assert!(visibility.chunks_exact(4).all(|p| p[0] == p[1] && p[1] == p[2]), "S_l is grey");
    // ... and is the frame's S_l as `--aov visibility` holds it, as `write_visibility_png` greys it.
    let frame = renderer.render(technique.as_mut().unwrap()).unwrap();
    let s_l = &renderer.read_images(frame).unwrap().visibility[0];
    let expected: Vec<u8> = s_l.iter().map(|&s| (s.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
    assert_eq!(visibility.chunks_exact(4).map(|p| p[0]).collect::<Vec<_>>(), expected);

    // A debug AOV of the technique.
    script.click("S_l, light 0", None);
    script.click("debug: shadow_map", None);
    let aov = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    assert!(changed(&visibility, &aov) > 100);
}

/// The ambient-occlusion picker and view: gtao darkens the sphere's contact with the ground
/// under the ambient sky, and the AO view is the frame's AO in grey.
#[test]
fn the_ambient_occlusion_picker_and_view() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe)");
    let mut scene = penumbra_scene::load_named_or_path("plane-sphere").unwrap();
    scene.ambient = glam::Vec3::splat(1.0);
    let settings = FrameSettings { width: SIZE[0], height: SIZE[1], camera: 0, spp: 1, seed: 0, terminator: Default::default() };
    let renderer = Renderer::new(&gpu, &scene, &settings).unwrap();
    let display = Display::new(&gpu, wgpu::TextureFormat::Rgba8Unorm);
    let mut script = Script::new(&scene, "none");
    assert_eq!(script.model.ambient, 1.0, "the slider starts at the scene's ambient");
    let mut technique = None;
    let open = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    script.click("none", Some("ambient occlusion"));
    script.click("gtao", None);
    assert_eq!(script.model.ao.desc.name, "gtao");
    let occluded = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    assert!(changed(&open, &occluded) > 20, "gtao darkened only {} pixels", changed(&open, &occluded));
    assert!(script.model.error.is_none(), "{:?}", script.model.error);
    script.click("radiance", None);
    script.click("AO of the ambient sky", None);
    assert_eq!(script.model.view, View::AmbientOcclusion);
    let ao_view = viewport(&gpu, &renderer, &mut script.model, &mut technique, &display);
    assert!(ao_view.chunks_exact(4).all(|p| p[0] == p[1] && p[1] == p[2]), "AO is grey");
    assert!(ao_view.chunks_exact(4).any(|p| p[0] < 200), "some pixels are occluded");
}

#[test]
fn the_split_view_shows_each_technique_on_its_side_of_the_divider() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe)");
    let scene = penumbra_scene::load_named_or_path("plane-sphere").unwrap();
    let settings = FrameSettings { width: SIZE[0], height: SIZE[1], camera: 0, spp: 1, seed: 0, terminator: Default::default() };
    let renderer = Renderer::new(&gpu, &scene, &settings).unwrap();
    let display = Display::new(&gpu, wgpu::TextureFormat::Rgba8Unorm);
    let mut script = Script::new(&scene, "shadow_map");
    let mut left = None;
    let alone = viewport(&gpu, &renderer, &mut script.model, &mut left, &display);
    let mut none = None;
    let mut unshadowed_model = Script::new(&scene, "none").model;
    let unshadowed = viewport(&gpu, &renderer, &mut unshadowed_model, &mut none, &display);

    let mut split = Split::new(ParamValues::new(penumbra::registry::find("none").unwrap(), &[]));
    split.divider = 0.5;
    let mut right = split.build(&renderer).expect("none builds");
    script.model.split = Some(split);
    let mut shown = Shown::new(&renderer);
    render(&gpu, &renderer, left.as_mut().unwrap(), Some(&mut right), &mut BuiltAo::none(), &mut script.model, &mut shown).unwrap();
    let column = script.model.split.as_ref().unwrap().column(SIZE[0]);
    let source = shown.source(View::Radiance, 1.0, Some(column)).unwrap();
    let both = display.screenshot(&gpu, &source, SIZE).unwrap();
    let pixel = |image: &[u8], x: u32, y: u32| image[4 * (y * SIZE[0] + x) as usize..][..3].to_vec();
    let (mut left_ok, mut right_ok) = (true, true);
    for y in 0..SIZE[1] {
        for x in 0..SIZE[0] {
            if x + 1 < column {
                left_ok &= pixel(&both, x, y) == pixel(&alone, x, y);
            } else if x > column {
                right_ok &= pixel(&both, x, y) == pixel(&unshadowed, x, y);
            } else {
                assert_eq!(pixel(&both, x, y), vec![255, 255, 255], "the divider at {x}");
            }
        }
    }
    assert!(left_ok && right_ok, "left is the left technique's: {left_ok}, right the right one's: {right_ok}");
    assert!(changed(&alone, &unshadowed) > 50, "the two techniques differ");
}

#[test]
fn the_error_view_traces_the_reference_in_the_background_and_maps_delta_s() {
    let gpu = GpuContext::new().expect("a GPU adapter (lavapipe)");
    let scene = penumbra_scene::load_named_or_path("plane-sphere").unwrap();
    let settings = FrameSettings { width: SIZE[0], height: SIZE[1], camera: 0, spp: 1, seed: 0, terminator: Default::default() };
    let renderer = Renderer::new(&gpu, &scene, &settings).unwrap();
    let display = Display::new(&gpu, wgpu::TextureFormat::Rgba8Unorm);
    let mut misclassified = Vec::new();
    for technique in ["shadow_volume", "none"] {
        let mut script = Script::new(&scene, technique);
        let mut built = None;
        viewport(&gpu, &renderer, &mut script.model, &mut built, &display);
        script.model.view = View::Error(0);
        let mut shown = Shown::new(&renderer);
        let key = script.model.frame_key(None, 0, SIZE);
        let start = Instant::now();
        while shown.error.is_none() {
            assert!(start.elapsed() < Duration::from_secs(120), "the reference did not finish");
            error_view(&gpu, &scene, &renderer, built.as_mut().unwrap(), &mut script.model, &mut shown, key.clone(), 0, 0);
            std::thread::sleep(Duration::from_millis(20));
        }
        let status = script.model.error_status.clone().unwrap();
        let percent: f64 = status.split(": ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        misclassified.push(percent);
        let source = shown.source(View::Error(0), 1.0, None).unwrap();
        assert_eq!(source.kind, SourceKind::Encoded);
        let map = display.screenshot(&gpu, &source, SIZE).unwrap();
        // RdBu's red end, (178, 24, 43), at full error.
        let red = map.chunks_exact(4).filter(|p| p[0] as i32 - p[2] as i32 > 100).count();
        // Shadow volumes are exact: no falsely lit pixel; without shadows the sphere's shadow is.
        if technique == "none" { assert!(red > 50, "{technique}: {red} red pixels") } else { assert!(red < 5, "{technique}: {red} red pixels") }
    }
    assert!(misclassified[0] < 0.5 && misclassified[1] > 2.0, "misclassified % (shadow_volume, none): {misclassified:?}");
}

/// A file dropped on the window, as winit hands it to egui.
#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn a_dropped_file_loads_or_shows_the_loader_error_and_keeps_the_scene() {
    let dir = std::env::temp_dir().join(format!("penumbra-view-drop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (good, bad) = (dir.join("tri.obj"), dir.join("broken.glb"));
    std::fs::write(&good, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(&bad, b"glTF not really").unwrap();
    let mut scene = penumbra_scene::load_named_or_path("plane-sphere").unwrap();
    let mut script = Script::new(&scene, "none");
    // The CLI's loader also frames files without a camera and lights them; this one only loads.
    let load: crate::SceneLoader = Box::new(|path: &Path| {
        let mut scene = penumbra_scene::load(path)?;
        scene.cameras.push(penumbra_scene::builtin::auto_camera(&scene));
        Ok(scene)
    });

    // Dropping reaches the loop as a load request.
    let input = egui::RawInput { dropped_files: vec![std::sync::Arc::new(Dropped(bad.clone()))], ..Default::default() };
    let mut output = script.ctx.run_ui(input, |ui| draw_ui(ui, &mut script.model, 0.0));
    output.textures_delta.clear();
    let path = script.model.requests.load.take().expect("a load request");
    assert_eq!(path, bad);

    let meshes = scene.meshes.len();
    load_dropped(&load, &path, &mut scene, &mut script.model, 0);
    let error = script.model.error.clone().expect("the loader's error");
    let loader = penumbra_scene::load(&bad).unwrap_err().to_string();
    assert!(error.starts_with("error:") && error.contains(&loader), "{error} lacks {loader}");
    assert_eq!((scene.meshes.len(), script.model.scene_arg.as_str()), (meshes, "plane-sphere"), "the scene stays");

    load_dropped(&load, &good, &mut scene, &mut script.model, 0);
    assert!(script.model.error.is_none() && scene.meshes.len() == 1 && script.model.scene_arg == good.display().to_string());
    std::fs::remove_dir_all(dir).unwrap();
}
