//! MTL texture maps: `map_Kd` (the base colour) and `map_d` (the alpha), read as PNG or JPEG
//! through [`crate::image_file`] with the glTF loader's caps, each file once.
//!
//! A map statement's options (`-o`, `-s`, `-clamp`, ...) are ignored with a warning, and
//! backslashes in its file name are read as folder separators (files written on Windows). A
//! map that is missing or of another format (TGA, DDS, ...) is a warning, its material keeps
//! its factors; a map outside the MTL's folder is refused (unless allowed) and a damaged PNG or
//! JPEG is an error naming the file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::image_file::{self, Decoded, ImageKind};
use crate::texture::Image;
use crate::{LoadOptions, paths};

/// MTL map options and how many words follow each (`-o u v w` takes up to three numbers).
const MAP_OPTIONS: &[(&str, usize, bool)] = &[
    ("-o", 3, true),
    ("-s", 3, true),
    ("-t", 3, true),
    ("-mm", 2, true),
    ("-blendu", 1, false),
    ("-blendv", 1, false),
    ("-cc", 1, false),
    ("-clamp", 1, false),
    ("-imfchan", 1, false),
    ("-texres", 1, false),
    ("-bm", 1, false),
    ("-boost", 1, false),
    ("-type", 1, false),
];

/// The first word of `text` and what follows it.
fn split_word(text: &str) -> (&str, &str) {
    let text = text.trim_start();
    let end = text.find(char::is_whitespace).unwrap_or(text.len());
    (&text[..end], &text[end..])
}

/// A map statement's file name (the rest of the line after its options) and its options.
fn parse_statement(statement: &str) -> (String, String) {
    let mut rest = statement.trim();
    let start = rest;
    while let Some(&(_, count, numeric)) = MAP_OPTIONS.iter().find(|(name, ..)| split_word(rest).0 == *name) {
        rest = split_word(rest).1;
        for i in 0..count {
            let (word, after) = split_word(rest);
            // Numeric options take one to `count` numbers.
            if word.is_empty() || (numeric && i > 0 && word.parse::<f32>().is_err()) {
                break;
            }
            rest = after;
        }
        rest = rest.trim_start();
    }
    let options = start[..start.len() - rest.len()].trim().to_string();
    (rest.trim().replace('\\', "/"), options)
}

/// One map file, read and decoded (or why not).
enum MapFile {
    Decoded(Rc<Decoded>),
    /// Missing, unreadable or of a format penumbra does not decode: the warning's reason.
    Unusable(String),
}

/// A usable map: its resolved path, its name as the MTL writes it, its texels.
struct Map {
    path: PathBuf,
    name: String,
    file: Rc<Decoded>,
}

/// The maps of one OBJ's materials and the images made from them.
pub(super) struct Maps<'a> {
    /// The OBJ's folder: maps must stay inside it, wherever their MTL is.
    base_dir: &'a Path,
    options: &'a LoadOptions,
    files: HashMap<PathBuf, MapFile>,
    /// Per (map_Kd, map_d) pair of files, its index into `images`.
    merged: HashMap<(Option<PathBuf>, Option<PathBuf>), usize>,
    pub(super) images: Vec<Image>,
}

/// A material's maps, once read: the image that holds them, and whether it has a map_d.
pub(super) struct MaterialMaps {
    pub image: usize,
    pub has_alpha_map: bool,
}

impl<'a> Maps<'a> {
    pub(super) fn new(base_dir: &'a Path, options: &'a LoadOptions) -> Self {
        Maps { base_dir, options, files: HashMap::new(), merged: HashMap::new(), images: Vec::new() }
    }

    /// The image of a material's `map_Kd` and `map_d` statements (relative to `folder`, the
    /// MTL's folder as the OBJ names it), or `None` when neither gives a usable file; `what`
    /// names the material.
    pub(super) fn material(&mut self, folder: &Path, map_kd: Option<&str>, map_d: Option<&str>, what: &str) -> Result<Option<MaterialMaps>, String> {
        let kd = map_kd.map(|s| self.map(folder, s, "map_Kd", what)).transpose()?.flatten();
        let d = map_d.map(|s| self.map(folder, s, "map_d", what)).transpose()?.flatten();
        let key = (kd.as_ref().map(|m| m.path.clone()), d.as_ref().map(|m| m.path.clone()));
        let has_alpha_map = d.is_some();
        if let Some(&image) = self.merged.get(&key) {
            return Ok(Some(MaterialMaps { image, has_alpha_map }));
        }
        let image = match (&kd, &d) {
            (Some(kd), d) => with_alpha_map(kd.file.rgba8.clone(), kd.file.width, kd.file.height, kd.name.clone(), d.as_ref(), what),
            (None, Some(d)) => {
                let white = vec![255; 4 * d.file.width as usize * d.file.height as usize];
                with_alpha_map(white, d.file.width, d.file.height, String::new(), Some(d), what)
            }
            (None, None) => return Ok(None),
        };
        self.images.push(image);
        self.merged.insert(key, self.images.len() - 1);
        Ok(Some(MaterialMaps { image: self.images.len() - 1, has_alpha_map }))
    }

    /// A map statement's file, read and decoded once; `None` (with a warning) when it cannot
    /// be used.
    fn map(&mut self, folder: &Path, statement: &str, key: &str, what: &str) -> Result<Option<Map>, String> {
        let (name, options) = parse_statement(statement);
        if !options.is_empty() {
            log::warn!("{what}: its {key} options '{options}' are ignored.");
        }
        let label = format!("{what}: its {key} '{name}'");
        let relative = folder.join(&name).to_string_lossy().into_owned();
        let path = paths::resolve(self.base_dir, &relative, self.options.allow_outside_paths, &label)?;
        if !self.files.contains_key(&path) {
            let file = read(&path, &label)?;
            self.files.insert(path.clone(), file);
        }
        match &self.files[&path] {
            MapFile::Decoded(file) => Ok(Some(Map { file: file.clone(), path, name })),
            MapFile::Unusable(why) => {
                log::warn!("{label} {why}; it uses its factors instead.");
                Ok(None)
            }
        }
    }
}

/// `rgba8` (a map_Kd's texels, or white) named `name`, with the alpha of `alpha_map` (its
/// alpha channel, or its first channel when it has none) resampled (nearest) to its size.
fn with_alpha_map(mut rgba8: Vec<u8>, width: u32, height: u32, name: String, alpha_map: Option<&Map>, what: &str) -> Image {
    let Some(map) = alpha_map else { return Image::new(&name, width, height, rgba8) };
    let alpha = &map.file;
    if (alpha.width, alpha.height) != (width, height) {
        log::warn!(
            "{what}: its map_d '{}' is {} × {}, its map_Kd {width} × {height}; the alpha is resampled (nearest) to the map_Kd's size.",
            map.name,
            alpha.width,
            alpha.height
        );
    }
    let channel = if alpha.has_alpha { 3 } else { 0 };
    let (w, h, aw, ah) = (width as usize, height as usize, alpha.width as usize, alpha.height as usize);
    for y in 0..h {
        for x in 0..w {
            rgba8[4 * (y * w + x) + 3] = alpha.rgba8[4 * (y * ah / h * aw + x * aw / w) + channel];
        }
    }
    let name = if name.is_empty() { map.name.clone() } else { format!("{name} + {} (alpha)", map.name) };
    Image::new(&name, width, height, rgba8)
}

/// A map file read and decoded: an error for a damaged PNG or JPEG or one above the caps,
/// [`MapFile::Unusable`] for a missing file or another format.
fn read(path: &Path, label: &str) -> Result<MapFile, String> {
    let size = match std::fs::metadata(path) {
        Ok(metadata) => metadata.len(),
        Err(e) => return Ok(MapFile::Unusable(format!("({}) cannot be read: {e}", path.display()))),
    };
    image_file::check_file_size(size, label)?;
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) => return Ok(MapFile::Unusable(format!("({}) cannot be read: {e}", path.display()))),
    };
    match ImageKind::sniff(&bytes) {
        Some(kind) => Ok(MapFile::Decoded(Rc::new(image_file::decode(&bytes, kind, label)?))),
        None => match ImageKind::from_file_name(&path.to_string_lossy()) {
            Some(kind) => Err(format!("{label} is named as a {} file but its bytes are not one.", kind.name())),
            None => Ok(MapFile::Unusable("is not a PNG or JPEG file, the formats penumbra decodes".to_string())),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_options_are_skipped_and_backslashes_become_separators() {
        assert_eq!(parse_statement("leaf.png"), ("leaf.png".to_string(), String::new()));
        assert_eq!(parse_statement("  textures\\my leaf.png "), ("textures/my leaf.png".to_string(), String::new()));
        assert_eq!(parse_statement("-s 2 2 -clamp on -o 0.5 leaf.png"), ("leaf.png".to_string(), "-s 2 2 -clamp on -o 0.5".to_string()));
        assert_eq!(parse_statement("-bm 0.3 bump.jpg"), ("bump.jpg".to_string(), "-bm 0.3".to_string()));
    }
}
