//! The bake cache: a baked atlas as one EXR under the cache folder, named by a hash of
//! everything the bake depends on (the geometry, the lights, what lets light through the
//! casters: their alpha modes, factors, textures and coordinates; the bake parameters, the
//! seed, the terminator rule and this format's version), so a second render of the same scene, from any
//! camera, loads it instead of baking, and a changed light or mesh misses. Channels per light
//! l: `lightL.S` (S_l) and `lightL.E.R`, `.G`, `.B` (the shadowed irradiance, for display by
//! the radiosity issue). A file that does not read back as such an atlas is a warning and a
//! rebake, never an error.

use super::bake::Baked;
use glam::Vec3;
use penumbra_scene::Scene;
use penumbra_scene::terminator::Terminator;
use std::path::{Path, PathBuf};

/// Bumped whenever the charts, the bake or the channels change meaning (2: shadow rays carry
/// transmittance through cut-outs and translucent casters).
const FORMAT: u64 = 2;

/// 64-bit FNV-1a: stable across runs, platforms and Rust versions (std's hasher is not).
#[derive(Clone, Copy)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
}

/// What a bake depends on besides the scene.
#[derive(Clone, Copy, Debug)]
pub struct BakeKey {
    pub texels_per_metre: f32,
    pub max_size: u32,
    pub supersample: u32,
    pub light_samples: u32,
    pub seed: u64,
    pub terminator: Terminator,
}

/// The cache file name for `scene` baked with `key`.
pub fn file_name(scene: &Scene, key: &BakeKey) -> String {
    let mut h = Fnv::new();
    h.u64(FORMAT);
    for mesh in &scene.meshes {
        h.u64(mesh.ws_positions.len() as u64);
        h.bytes(bytemuck::cast_slice(&mesh.ws_positions));
        h.bytes(bytemuck::cast_slice(&mesh.ws_normals));
        h.bytes(bytemuck::cast_slice(&mesh.triangles));
        if let Some(uvs) = &mesh.lightmap_uvs {
            h.bytes(bytemuck::cast_slice(uvs));
        }
        // What the mesh lets through: an opaque one nothing, whatever its texture.
        let material = &scene.materials[mesh.material];
        if !material.is_opaque(&scene.images) {
            h.bytes(format!("{:?} {:?} {:?} {:?}", material.alpha_mode, material.alpha, material.alpha_cutoff, material.base_color_texture).as_bytes());
            if let Some(texture) = &material.base_color_texture {
                let uvs = if texture.tex_coord == 0 { &mesh.uvs } else { &mesh.lightmap_uvs };
                h.bytes(bytemuck::cast_slice(uvs.as_deref().unwrap_or_default()));
                h.bytes(&scene.images[texture.image].rgba8);
            }
        }
    }
    for light in &scene.lights {
        // Debug prints f32 in their shortest round-trip form: every bit of every value counts.
        h.bytes(format!("{:?}", light.kind).as_bytes());
    }
    h.bytes(format!("{key:?}").as_bytes());
    format!("{:016x}.exr", h.0)
}

/// The default cache folder: $XDG_CACHE_HOME/penumbra/light_map, else ~/.cache/penumbra/light_map.
pub fn default_dir() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME").filter(|v| !v.is_empty()).map(PathBuf::from).or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("penumbra").join("light_map"))
}

/// The baked atlas in `path`, if it is one of `width` × `height` with `lights` lights.
pub fn load(path: &Path, width: u32, height: u32, lights: usize) -> Option<Baked> {
    if !path.exists() {
        return None;
    }
    let read = || -> Result<Baked, String> {
        let (w, h, channels) = crate::frame::images::read_exr(path).map_err(|e| e.to_string())?;
        if (w, h) != (width, height) {
            return Err(format!("{w} × {h}, not the atlas's {width} × {height}"));
        }
        let channel = |name: String| channels.iter().find(|(n, _)| *n == name).map(|(_, v)| v.clone()).ok_or(format!("no channel {name}"));
        let mut baked = Baked { width, height, visibility: Vec::new(), irradiance: Vec::new(), covered: 0, rays: 0 };
        for l in 0..lights {
            baked.visibility.push(channel(format!("light{l}.S"))?);
            let [r, g, b] = ["R", "G", "B"].map(|c| channel(format!("light{l}.E.{c}")));
            let (r, g, b) = (r?, g?, b?);
            baked.irradiance.push((0..r.len()).map(|i| Vec3::new(r[i], g[i], b[i])).collect());
        }
        if baked.visibility.iter().flatten().any(|s| !s.is_finite()) {
            return Err("non-finite S_l".into());
        }
        Ok(baked)
    };
    match read() {
        Ok(baked) => Some(baked),
        Err(e) => {
            log::warn!("light_map: the cached bake {} does not read back ({e}); baking again", path.display());
            None
        }
    }
}

/// Writes `baked` to `path` (creating its folder), atomically; a failure is a warning, not an
/// error.
pub fn store(path: &Path, baked: &Baked) {
    let mut channels = Vec::new();
    for (l, (s, e)) in baked.visibility.iter().zip(&baked.irradiance).enumerate() {
        channels.push((format!("light{l}.S"), s.clone()));
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            channels.push((format!("light{l}.E.{name}"), e.iter().map(|v| v[c]).collect()));
        }
    }
    // Written beside and renamed into place, so a render reading the cache at the same time
    // (parallel tests, two processes) never sees half a file.
    static WRITES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let partial = path.with_extension(format!("{}-{n}.partial.exr", std::process::id()));
    let written = path
        .parent()
        .map_or(Ok(()), std::fs::create_dir_all)
        .map_err(|e| e.to_string())
        .and_then(|_| crate::frame::images::write_exr(&partial, baked.width, baked.height, channels).map_err(|e| e.to_string()))
        .and_then(|_| std::fs::rename(&partial, path).map_err(|e| e.to_string()));
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    if let Err(e) = written {
        log::warn!("light_map: cannot write the bake cache {}: {e}", path.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_a_caster_lets_through_is_in_the_key_and_an_opaque_texture_is_not() {
        let key = BakeKey { texels_per_metre: 32.0, max_size: 1024, supersample: 4, light_samples: 64, seed: 0, terminator: Terminator::Offset };
        let scene = penumbra_scene::builtin::by_name("foliage").expect("a built-in scene");
        let name = file_name(&scene, &key);
        let pane = scene.materials.iter().position(|m| m.alpha_mode == penumbra_scene::AlphaMode::Blend).expect("foliage has panes");
        let mut clearer = scene.clone();
        clearer.materials[pane].alpha *= 0.5;
        assert_ne!(file_name(&clearer, &key), name, "a pane's alpha changes the bake");
        let leaves = scene.materials.iter().position(|m| m.alpha_mode == penumbra_scene::AlphaMode::Mask && m.base_color_texture.is_some()).expect("foliage has cut-outs");
        let image = scene.materials[leaves].base_color_texture.as_ref().unwrap().image;
        let mut holes = scene.clone();
        let mut texels = holes.images[image].rgba8.to_vec();
        texels[3] = 255 - texels[3];
        holes.images[image] = penumbra_scene::Image::new("changed", holes.images[image].width, holes.images[image].height, texels);
        assert_ne!(file_name(&holes, &key), name, "a cut-out's alpha texture changes the bake");
        // The ground's colour texture lets nothing through: it does not change the shadows.
        let ground = scene.meshes.iter().find(|m| m.name == "ground").expect("foliage has a ground").material;
        let mut recoloured = scene.clone();
        recoloured.materials[ground].base_color *= 0.5;
        assert_eq!(file_name(&recoloured, &key), name, "an opaque material's colour does not");
    }
}
