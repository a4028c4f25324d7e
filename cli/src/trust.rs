//! What the driver cache trusts: directories and files that the current user owns and that no
//! one else can write, reached without a symbolic link, as ssh treats `~/.ssh` and cargo its
//! home. See SECURITY.md ("The driver cache").

use std::io::Read;
use std::path::Path;

#[cfg(unix)]
use std::os::unix::fs::{MetadataExt, PermissionsExt};

/// The user `mpc` runs as (effective uid).
#[cfg(unix)]
pub(crate) fn me() -> u32 {
    rustix::process::geteuid().as_raw()
}

/// Why `path` (a directory or file of the cache) is not ours, or `None` when it is: owned by the
/// current user, not writable by group or others, and not a symbolic link.
#[cfg(unix)]
fn not_ours(m: &std::fs::Metadata) -> Option<String> {
    let mode = m.permissions().mode();
    if m.file_type().is_symlink() {
        Some("is a symbolic link".into())
    } else if m.uid() != me() {
        Some(format!("is owned by uid {}, not by you (uid {})", m.uid(), me()))
    } else if mode & 0o022 != 0 {
        Some(format!(
            "is writable by {} (mode {:o})",
            if mode & 0o002 != 0 { "others" } else { "its group" },
            mode & 0o7777
        ))
    } else {
        None
    }
}

/// The error for a path of the cache that is not ours.
fn refusal(path: &Path, why: &str, dir: bool) -> String {
    let fix = if why.contains("symbolic link") || why.contains("owned by") {
        format!("remove it (`rm -rf '{}'`), or set MPC_CACHE_DIR to a directory of your own", path.display())
    } else {
        format!("`chmod go-w '{}'`, or set MPC_CACHE_DIR to a directory of your own", path.display())
    };
    format!(
        "error: refusing to use the driver cache: the {} `{}` {why}; `mpc` builds and runs code from it only when it is yours alone\n  = hint: {fix}",
        if dir { "directory" } else { "file" },
        path.display()
    )
}

/// Makes sure `dir` is a directory of ours: created (mode 0700) when missing, never through a
/// symbolic link.
///
/// # Errors
/// When it is a link, not a directory, another user's, or writable by others.
pub(crate) fn private_dir(dir: &Path) -> Result<(), String> {
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let mut b = std::fs::DirBuilder::new();
            #[cfg(unix)]
            std::os::unix::fs::DirBuilderExt::mode(&mut b, 0o700);
            match b.create(dir) {
                Ok(()) => {}
                // Made by a concurrent `mpc` meanwhile: checked below like any other.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(format!("error: cannot create `{}`: {e}", dir.display())),
            }
            private_dir_exists(dir)
        }
        Err(e) => Err(format!("error: cannot read `{}`: {e}", dir.display())),
        Ok(_) => private_dir_exists(dir),
    }
}

fn private_dir_exists(dir: &Path) -> Result<(), String> {
    private_entry(dir, true)
}

/// Checks an existing directory (`dir`) or regular file of the cache: of that kind, ours, no
/// link.
fn private_entry(path: &Path, dir: bool) -> Result<(), String> {
    let m = std::fs::symlink_metadata(path)
        .map_err(|e| format!("error: cannot read `{}`: {e}", path.display()))?;
    let kind_ok = if dir { m.is_dir() } else { m.is_file() };
    if !m.file_type().is_symlink() && !kind_ok {
        let what = if dir { "is not a directory" } else { "is not a regular file" };
        return Err(refusal(path, what, dir));
    }
    #[cfg(unix)]
    if let Some(why) = not_ours(&m) {
        return Err(refusal(path, &why, dir));
    }
    Ok(())
}

/// Checks the directories above the cache root, as ssh checks the path to `~/.ssh`: each is
/// owned by the current user or by root, and one that others can write has the sticky bit
/// (`/tmp`), so that no one else can rename the cache away and put their own in its place.
///
/// # Errors
/// The first directory that fails, with the fix.
pub(crate) fn safe_ancestors(root: &Path) -> Result<(), String> {
    #[cfg(unix)]
    {
        let abs = if root.is_absolute() {
            root.to_path_buf()
        } else {
            std::env::current_dir().map_err(|e| format!("error: no working directory: {e}"))?.join(root)
        };
        for dir in abs.ancestors().skip(1) {
            let Ok(m) = std::fs::metadata(dir) else { continue };
            let mode = m.permissions().mode();
            if m.uid() != me() && m.uid() != 0 {
                return Err(refusal(
                    dir,
                    &format!("(above the cache) is owned by uid {}, neither you nor root", m.uid()),
                    true,
                ));
            }
            if mode & 0o022 != 0 && mode & 0o1000 == 0 {
                return Err(format!(
                    "error: refusing to use the driver cache under `{}`: that directory is writable by others without the sticky bit (mode {:o}), so anyone could replace the cache\n  = hint: set MPC_CACHE_DIR to a directory of your own",
                    dir.display(),
                    mode & 0o7777
                ));
            }
        }
    }
    let _ = root;
    Ok(())
}

/// Checks a file of the cache: a regular file of ours (never a link).
///
/// # Errors
/// As [`private_dir`].
pub(crate) fn private_file(path: &Path) -> Result<(), String> {
    private_entry(path, false)
}

/// The SHA-256 of a file, in hex, read without following a symbolic link at `path`.
///
/// # Errors
/// When it cannot be opened or read.
pub(crate) fn digest_file(path: &Path) -> std::io::Result<String> {
    use sha2::Digest;
    let mut o = std::fs::OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut o, rustix::fs::OFlags::NOFOLLOW.bits() as i32);
    let mut f = o.open(path)?;
    let mut h = sha2::Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(hex(&h.finalize()))
}

/// The SHA-256 of `bytes`, in hex.
pub(crate) fn digest(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex(&sha2::Sha256::digest(bytes))
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_a_known_text() {
        assert_eq!(digest(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    }

    #[cfg(unix)]
    #[test]
    fn a_group_writable_or_linked_directory_is_refused() {
        let root = std::env::temp_dir().join(format!("mpc-trust-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        private_dir(&root).unwrap();
        assert_eq!(std::fs::metadata(&root).unwrap().permissions().mode() & 0o777, 0o700);
        let open = root.join("open");
        std::fs::create_dir(&open).unwrap();
        std::fs::set_permissions(&open, std::fs::Permissions::from_mode(0o775)).unwrap();
        let e = private_dir(&open).unwrap_err();
        assert!(e.contains("writable by its group") && e.contains("chmod go-w"), "{e}");
        let link = root.join("link");
        std::os::unix::fs::symlink(&root, &link).unwrap();
        let e = private_dir(&link).unwrap_err();
        assert!(e.contains("symbolic link"), "{e}");
        std::fs::write(root.join("f"), "x").unwrap();
        std::os::unix::fs::symlink(root.join("f"), root.join("lf")).unwrap();
        assert!(private_file(&root.join("lf")).unwrap_err().contains("symbolic link"));
        assert!(digest_file(&root.join("lf")).is_err(), "a digest never follows a link");
        assert_eq!(digest_file(&root.join("f")).unwrap(), digest(b"x"));
        let _ = std::fs::remove_dir_all(&root);
    }
}
