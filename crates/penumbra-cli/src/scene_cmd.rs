//! `penumbra scene list | export | info`.

use clap::Subcommand;
use penumbra_scene::{AlphaMode, LoadOptions, Material, Scene, builtin};
use penumbra_study::catalog::{light_kind, mode_name, round};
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
    if json {
        println!("{}", serde_json::to_string_pretty(&penumbra_study::catalog::scene_info_json(&scene))?);
        return Ok(());
    }
    let bounds = scene.bounds();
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
        println!("  {:<12} {}", light_kind(&light.kind), light.name);
    }
    println!("cameras    {}", scene.cameras.len());
    println!("bounds     min {} max {}", short(bounds.min), short(bounds.max));
    Ok(())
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

/// (x, y, z) with each coordinate at 6 significant digits.
fn short(v: glam::Vec3) -> String {
    let [x, y, z] = v.to_array().map(round);
    format!("({x}, {y}, {z})")
}
