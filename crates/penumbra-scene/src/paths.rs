//! The files a scene file names (glTF buffers and images, OBJ material libraries): relative to
//! the scene file's folder and inside it, unless the user allows otherwise
//! ([`crate::LoadOptions::allow_outside_paths`]).

use std::path::{Component, Path, PathBuf};

/// `name` (a decoded path from the scene file) resolved against `base_dir`. Absolute paths and
/// paths whose `..` components climb out of `base_dir` are refused unless `allow_outside`;
/// `what` names the reference in the error ("buffer 0 URI '../x.bin'").
pub fn resolve(base_dir: &Path, name: &str, allow_outside: bool, what: &str) -> Result<PathBuf, String> {
    let path = Path::new(name);
    if allow_outside {
        return Ok(if path.is_absolute() { path.to_path_buf() } else { base_dir.join(path) });
    }
    let refuse = |why: &str| {
        Err(format!(
            "{what} {why}; penumbra reads only files inside the scene file's folder (pass --allow-outside-paths to read it anyway)."
        ))
    };
    let mut depth = 0usize;
    for component in path.components() {
        match component {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir if depth > 0 => depth -= 1,
            Component::ParentDir => return refuse("climbs out of the scene file's folder"),
            Component::RootDir | Component::Prefix(_) => return refuse("is an absolute path"),
        }
    }
    Ok(base_dir.join(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_inside_the_folder_resolve_and_others_are_refused() {
        let base = Path::new("/scenes/a");
        assert_eq!(resolve(base, "b/c.bin", false, "x").unwrap(), Path::new("/scenes/a/b/c.bin"));
        assert_eq!(resolve(base, "b/../c.bin", false, "x").unwrap(), Path::new("/scenes/a/b/../c.bin"));
        for bad in ["../c.bin", "b/../../c.bin", "/etc/hostname", "./../../etc/hostname"] {
            let e = resolve(base, bad, false, "buffer 0").unwrap_err();
            assert!(e.starts_with("buffer 0 ") && e.contains("--allow-outside-paths"), "{bad}: {e}");
        }
        assert_eq!(resolve(base, "/etc/hostname", true, "x").unwrap(), Path::new("/etc/hostname"));
        assert_eq!(resolve(base, "../c.bin", true, "x").unwrap(), Path::new("/scenes/a/../c.bin"));
    }
}
