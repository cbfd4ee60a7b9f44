//! A private `XDG_RUNTIME_DIR` for the drivers when the environment has none.
//!
//! Mesa's window-system support prints "error: XDG_RUNTIME_DIR is invalid or not set in the
//! environment." (twice a device, on lavapipe too, headless) when the variable is unset or not
//! an absolute path, which reads as penumbra failing. On a machine without a
//! desktop session (CI, a container, ssh as root) it usually is. So a binary first calls
//! [`ensure_runtime_dir`]: when the variable does not name a usable runtime folder (an absolute
//! path to a directory of ours that only we may enter, as the XDG base directory specification
//! asks), it creates one, private (0700), points the variable at it, and removes it when the
//! returned guard is dropped at the end of `main` (or, for a process that ends without
//! returning, when [`remove_made_runtime_dir`] is called).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The folder [`ensure_runtime_dir`] made, if it made one.
static MADE: OnceLock<PathBuf> = OnceLock::new();

/// Removes the folder [`ensure_runtime_dir`] made, if any, when dropped.
#[derive(Debug)]
#[must_use = "the folder is removed when the guard is dropped"]
pub struct RuntimeDir(());

impl Drop for RuntimeDir {
    fn drop(&mut self) {
        remove_made_runtime_dir();
    }
}

/// Whether `path` is a runtime folder the drivers may use: absolute, a directory, and on Unix
/// owned by this user with mode 0700.
fn usable_runtime_dir(path: &Path) -> bool {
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

/// Keeps the environment's `XDG_RUNTIME_DIR` when it is usable (absolute, a directory of this
/// user's, mode 0700), else creates a private folder (`penumbra-runtime-*` in the temporary
/// directory, 0700) and sets the variable to it; returns the guard that removes it. Nothing is printed either way. When no
/// folder can be made, the variable is left as it was (the driver's message is the worst case).
///
/// # Safety
/// It sets an environment variable: call it before any other thread exists (first thing in
/// `main`), since another thread reading the environment at the same time is undefined
/// behaviour on most platforms.
pub unsafe fn ensure_runtime_dir() -> RuntimeDir {
    let current = std::env::var_os("XDG_RUNTIME_DIR").map(PathBuf::from);
    if !current.as_deref().is_some_and(usable_runtime_dir)
        && let Ok(made) = private_tempdir("penumbra-runtime-")
    {
        // Kept past the TempDir: MADE owns its removal from here on.
        let made = made.keep();
        // SAFETY: the caller guarantees that no other thread runs yet.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &made) };
        let _ = MADE.set(made);
    }
    RuntimeDir(())
}

/// Removes the folder [`ensure_runtime_dir`] made, if any: what its guard does when dropped,
/// for a process about to end without returning from `main` (a second Ctrl-C's `exit`).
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
