//! Output files are checked before any rendering: each can be written where it is asked for,
//! and no two outputs name the same file (one would silently overwrite the other).

use anyhow::bail;
use std::path::{Path, PathBuf};

/// Fails, naming `flag`, unless a file can be created (or overwritten) at `path`. A file the
/// check creates is removed again.
pub fn check_writable(flag: &str, path: &Path) -> anyhow::Result<()> {
    if path.is_dir() {
        bail!("{flag} {}: cannot write: it is a folder", path.display());
    }
    let existed = path.exists();
    match std::fs::OpenOptions::new().write(true).create(true).truncate(false).open(path) {
        Ok(_) if !existed => {
            let _ = std::fs::remove_file(path);
            Ok(())
        }
        Ok(_) => Ok(()),
        Err(e) => bail!("{flag} {}: cannot write: {e}", path.display()),
    }
}

/// Fails when two of `outputs` ((flag, path)) are the same file.
pub fn check_distinct(outputs: &[(String, PathBuf)]) -> anyhow::Result<()> {
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    for (i, (flag, path)) in outputs.iter().enumerate() {
        if let Some((other, _)) = outputs[..i].iter().find(|(_, q)| absolute(q) == absolute(path)) {
            bail!("{other} and {flag} both write {}: give each output its own file", path.display());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwritable_and_repeated_outputs_are_errors() {
        let dir = std::env::temp_dir().join(format!("penumbra-outputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a.exr");
        check_writable("--out", &file).unwrap();
        assert!(!file.exists(), "the check leaves no file behind");
        let e = check_writable("--out", &dir.join("missing/a.exr")).unwrap_err().to_string();
        assert!(e.starts_with("--out ") && e.contains("cannot write"), "{e}");
        assert!(check_writable("--out", &dir).unwrap_err().to_string().contains("folder"));
        let same = [("--out".to_string(), file.clone()), ("--aov radiance".to_string(), dir.join(".").join("a.exr"))];
        let e = check_distinct(&same).unwrap_err().to_string();
        assert!(e.contains("--out and --aov radiance both write"), "{e}");
        check_distinct(&[("--out".to_string(), file), ("--aov depth".to_string(), dir.join("b.exr"))]).unwrap();
        std::fs::remove_dir_all(dir).unwrap();
    }
}
