//! A private `XDG_RUNTIME_DIR` for the drivers when the environment has none.
//!
//! Mesa's window-system support prints "error: XDG_RUNTIME_DIR is invalid or not set in the
//! environment." (twice a device, on lavapipe too, headless) when the variable is unset or not
//! an absolute path, which reads as penumbra failing. On a machine without a
//! desktop session (CI, a container, ssh as root) it usually is. So a binary first calls
//! [`ensure_runtime_dir`]: when the variable does not name a usable runtime folder (an absolute
//! path to a directory of ours that only we may enter, as the XDG base directory specification
//! asks), it creates one, private (0700), points the variable at it, and removes it when the
//! returned guard is dropped at the end of `main`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The folder [`ensure_runtime_dir`] made, for [`remove_made_runtime_dir`].
static MADE: OnceLock<PathBuf> = OnceLock::new();

/// The folder [`ensure_runtime_dir`] made, removed with everything in it when dropped; or
/// nothing, when the environment's own was kept.
#[derive(Debug)]
pub struct RuntimeDir {
    made: Option<tempfile::TempDir>,
}

impl RuntimeDir {
    /// The folder penumbra made, if it made one.
    pub fn made(&self) -> Option<&Path> {
        self.made.as_ref().map(|dir| dir.path())
    }
}

/// Whether `path` is a runtime folder the drivers may use: absolute, a directory, and on Unix
/// owned by this user with mode 0700.
pub fn usable_runtime_dir(path: &Path) -> bool {
    if !path.is_absolute() {
        return false;
    }
    let Ok(metadata) = std::fs::metadata(path) else { return false };
    if !metadata.is_dir() {
        return false;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // SAFETY: geteuid has no preconditions and cannot fail.
        let uid = unsafe { libc::geteuid() };
        if metadata.uid() != uid || metadata.mode() & 0o777 != 0o700 {
            return false;
        }
    }
    true
}

/// Keeps the environment's `XDG_RUNTIME_DIR` when it is usable ([`usable_runtime_dir`]), else
/// creates a private folder (`penumbra-runtime-*` in the temporary directory, 0700) and sets the
/// variable to it; returns the guard that removes it. Nothing is printed either way. When no
/// folder can be made, the variable is left as it was (the driver's message is the worst case).
///
/// # Safety
/// It sets an environment variable: call it before any other thread exists (first thing in
/// `main`), since another thread reading the environment at the same time is undefined
/// behaviour on most platforms.
pub unsafe fn ensure_runtime_dir() -> RuntimeDir {
    let current = std::env::var_os("XDG_RUNTIME_DIR").map(PathBuf::from);
    if current.as_deref().is_some_and(usable_runtime_dir) {
        return RuntimeDir { made: None };
    }
    let Ok(made) = private_tempdir("penumbra-runtime-") else { return RuntimeDir { made: None } };
    // SAFETY: the caller guarantees that no other thread runs yet.
    unsafe { std::env::set_var("XDG_RUNTIME_DIR", made.path()) };
    let _ = MADE.set(made.path().to_path_buf());
    RuntimeDir { made: Some(made) }
}

/// Removes the folder [`ensure_runtime_dir`] made, if any, for a process about to end without
/// returning from `main` (a second Ctrl-C's `exit`), where the guard is never dropped.
pub fn remove_made_runtime_dir() {
    if let Some(path) = MADE.get() {
        let _ = std::fs::remove_dir_all(path);
    }
}

/// A new folder in the temporary directory, created 0700 on Unix (private from the start: no
/// moment in which another user could enter it).
fn private_tempdir(prefix: &str) -> std::io::Result<tempfile::TempDir> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(prefix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o700));
    }
    builder.tempdir()
}

#[cfg(test)]
mod tests {
    use super::{private_tempdir, usable_runtime_dir};

    #[test]
    fn only_a_private_absolute_directory_of_ours_is_usable() {
        let dir = private_tempdir("penumbra-test-").unwrap();
        assert!(usable_runtime_dir(dir.path()), "made 0700, ours");
        assert!(!usable_runtime_dir(std::path::Path::new("relative/folder")));
        assert!(!usable_runtime_dir(&dir.path().join("missing")));
        let file = dir.path().join("file");
        std::fs::write(&file, b"").unwrap();
        assert!(!usable_runtime_dir(&file));
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
            assert!(!usable_runtime_dir(dir.path()), "readable by others");
        }
    }
}
