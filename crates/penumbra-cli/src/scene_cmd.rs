//! `penumbra scene list | export | info`.

use clap::Subcommand;
use penumbra_scene::{AlphaMode, LightKind, LoadOptions, Material, Scene, builtin};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum SceneCommand {
    /// List the built-in scenes.
    List,
    /// Write a built-in scene (or a loaded file) as glTF 2.0 binary (.glb).
    Export {
        /// Built-in scene name or scene file.
        name: String,
        /// The .glb file to write.
        #[arg(long)]
        out: PathBuf,
        /// Let the scene file name files outside its own folder (see `render --help`).
        #[arg(long)]
        allow_outside_paths: bool,
        /// Split every mesh by a light's exact shadow (area_subdivision): `<mesh> lit` and
        /// `<mesh> shadowed` meshes, the shadowed part in a darkened copy of its material.
        #[arg(long)]
        shadows: bool,
        /// With --shadows: the index of the light whose shadow splits the meshes.
        #[arg(long, default_value_t = 0, requires = "shadows")]
        shadow_light: usize,
    },
    /// Counts of meshes, triangles, lights and cameras, the bounds of a scene, its images and
    /// each material's alpha mode, cutoff, alpha and texture.
    Info {
        /// Built-in scene name or scene file.
        path: String,
        /// Print as JSON.
        #[arg(long)]
        json: bool,
        /// Let the scene file name files outside its own folder (see `render --help`).
        #[arg(long)]
        allow_outside_paths: bool,
    },
}

pub fn run(command: SceneCommand) -> anyhow::Result<()> {
    match command {
        SceneCommand::List => {
            for name in builtin::NAMES {
                println!("{name}");
            }
            // Stdout stays one name a line (scripts read it); the families go beside it.
            eprintln!("also: sphere-box-N, ground + box + sphere with N triangles (100k, 1m, …; at most {}), the performance benchmark's scene (under a sun; sphere-box-point-N: a point light; sphere-box-textured-N: the sun's with a textured ground); foliage-N, foliage with N smaller leaf cards (at most {}, the same leaf area), the cost of cut-outs per caster", builtin::MAX_SPHERE_BOX_TRIANGLES, builtin::MAX_LEAF_CARDS);
        }
        SceneCommand::Export { name, out, allow_outside_paths, shadows, shadow_light } => {
            if out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("glb") {
                anyhow::bail!("--out {}: export writes glTF binary, use a .glb file name", out.display());
            }
            crate::outputs::check_writable("--out", &out)?;
            let scene = penumbra_scene::load_named_or_path_with(&name, &LoadOptions { allow_outside_paths })?;
            let scene = if shadows { penumbra::area_subdivision::shadow_scene(&scene, shadow_light)? } else { scene };
            penumbra_scene::gltf_export::write_glb(&scene, &out)?;
        }
        SceneCommand::Info { path, json, allow_outside_paths } => info(&path, json, &LoadOptions { allow_outside_paths })?,
    }
    Ok(())
}

fn info(path: &str, json: bool, options: &LoadOptions) -> anyhow::Result<()> {
    let scene = penumbra_scene::load_named_or_path_with(path, options)?;
    let bounds = scene.bounds();
    let kind = |k: &LightKind| match k {
        LightKind::Directional { .. } => "directional",
        LightKind::Point { .. } => "point",
        LightKind::Spot { .. } => "spot",
        LightKind::Area(_) => "area",
    };
    if json {
        let value = serde_json::json!({
            "name": scene.name,
            "meshes": scene.meshes.len(),
            "triangles": scene.triangle_count(),
            "materials": scene.materials.len(),
            "material_details": scene.materials.iter().map(|m| material_json(&scene, m)).collect::<Vec<_>>(),
            "images": scene.images.iter().map(|i| serde_json::json!({"name": i.name, "width": i.width, "height": i.height})).collect::<Vec<_>>(),
            "lights": scene.lights.iter().map(|l| serde_json::json!({"name": l.name, "kind": kind(&l.kind)})).collect::<Vec<_>>(),
            "cameras": scene.cameras.len(),
            "bounds": {"min": bounds.min.to_array().map(round), "max": bounds.max.to_array().map(round)},
        });
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    println!("scene      {}", scene.name);
    println!("meshes     {}", scene.meshes.len());
    println!("triangles  {}", scene.triangle_count());
    println!("materials  {}", scene.materials.len());
    for material in &scene.materials {
        println!("  {}", material_line(&scene, material));
    }
    println!("images     {}", scene.images.len());
    for image in &scene.images {
        println!("  {:<12} {}", format!("{} x {}", image.width, image.height), image.name);
    }
    println!("lights     {}", scene.lights.len());
    for light in &scene.lights {
        println!("  {:<12} {}", kind(&light.kind), light.name);
    }
    println!("cameras    {}", scene.cameras.len());
    println!("bounds     min {} max {}", short(bounds.min), short(bounds.max));
    Ok(())
}

/// glTF's name of an alpha mode.
fn mode_name(mode: AlphaMode) -> &'static str {
    match mode {
        AlphaMode::Opaque => "OPAQUE",
        AlphaMode::Mask => "MASK",
        AlphaMode::Blend => "BLEND",
    }
}

/// `MASK   leaves  alpha 1 cutoff 0.5 texture 'leaf' (TEXCOORD_0)`: what decides its coverage.
fn material_line(scene: &Scene, material: &Material) -> String {
    let mut line = format!("{:<6} {}  alpha {}", mode_name(material.alpha_mode), material.name, round(material.alpha));
    if material.alpha_mode == AlphaMode::Mask {
        line += &format!(" cutoff {}", round(material.alpha_cutoff));
    }
    if let Some(texture) = &material.base_color_texture {
        line += &format!(" texture '{}' (TEXCOORD_{}", scene.images[texture.image].name, texture.tex_coord);
        if texture.transform != glam::Affine2::IDENTITY {
            line += ", transformed";
        }
        line += ")";
    }
    line
}

fn material_json(scene: &Scene, material: &Material) -> serde_json::Value {
    let texture = material.base_color_texture.as_ref().map(|t| {
        serde_json::json!({
            "image": t.image,
            "image_name": scene.images[t.image].name,
            "tex_coord": t.tex_coord,
            "transformed": t.transform != glam::Affine2::IDENTITY,
        })
    });
    serde_json::json!({
        "name": material.name,
        "alpha_mode": mode_name(material.alpha_mode),
        "alpha_cutoff": round(material.alpha_cutoff),
        "alpha": round(material.alpha),
        "double_sided": material.double_sided,
        "texture": texture,
    })
}

/// A coordinate rounded to 6 significant digits, so that f32 noise (0.30000001) does not show.
fn round(x: f32) -> f64 {
    format!("{x:.6e}").parse().expect("a number formats and parses")
}

/// (x, y, z) with each coordinate at 6 significant digits.
fn short(v: glam::Vec3) -> String {
    let [x, y, z] = v.to_array().map(round);
    format!("({x}, {y}, {z})")
}
