//! Publishing outputs whole: a file or a directory that `mpc` writes appears complete or not at
//! all, and an interrupted `mpc` leaves no temporary file behind.
//!
//! - A file ([`write_file`]) is written into a temporary file beside it and renamed over it
//!   ([`mpc_codegen::write_atomic_observed`]).
//! - A directory ([`StagedDir`]) is written into a fresh temporary directory beside it, then
//!   swapped with the old one in one `renameat2(RENAME_EXCHANGE)`, and the old one is removed: a
//!   reader sees the old directory or the new one, never a mix (`simulate --out`).
//! - Every temporary path is listed while it exists. On SIGINT, SIGTERM or SIGHUP ([`on_signals`])
//!   and on every exit through [`exit`], the listed paths are removed first. A process killed by
//!   SIGKILL cannot clean up: the next `mpc` that publishes into the same directory removes the
//!   temporaries of processes that no longer run ([`sweep`]; their names carry the pid).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The temporary paths that exist now (files and directories).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

thread_local! {
    /// The list, held by this thread for the whole life of a temporary file (see [`note`]).
    static HELD: std::cell::RefCell<Option<std::sync::MutexGuard<'static, Vec<PathBuf>>>> =
        const { std::cell::RefCell::new(None) };
}

/// Lists (`true`) or unlists (`false`) a temporary file of [`write_file`]. The list stays held
/// from the one call to the other (the few milliseconds of a write), so a signal's clean-up
/// waits until the file is renamed into place or removed, and never races its creation.
fn note(path: &Path, exists: bool) {
    HELD.with(|held| {
        let mut held = held.borrow_mut();
        if exists {
            let mut list = pending();
            list.push(path.to_path_buf());
            *held = Some(list);
        } else {
            let mut list = held.take().unwrap_or_else(pending);
            if let Some(i) = list.iter().position(|p| p == path) {
                list.swap_remove(i);
            }
        }
    });
}

/// Removes every listed temporary path; the list is held, so no publish is half done.
///
/// The main thread may still be writing into a stage directory (a signal arrives on another
/// thread), and `create_dir_all` would make it again after a plain removal. So the directory is
/// first renamed away (a name that still carries the pid, for [`sweep`]) and an empty file put
/// at its path, where every later write of the main thread fails; the file goes last, right
/// before the process exits.
fn clean(list: &mut Vec<PathBuf>) {
    let mut blockers = Vec::new();
    for p in list.drain(..) {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.is_dir() => {
                let mut away = p.clone().into_os_string();
                away.push("0");
                if std::fs::rename(&p, &away).is_ok() {
                    // The main thread may make it again between the rename and the file.
                    for _ in 0..100 {
                        if std::fs::File::create_new(&p).is_ok() {
                            blockers.push(p);
                            break;
                        }
                        let _ = std::fs::remove_dir_all(&p);
                    }
                    let _ = std::fs::remove_dir_all(&away);
                } else {
                    let _ = std::fs::remove_dir_all(&p);
                }
            }
            Ok(_) => {
                let _ = std::fs::remove_file(&p);
            }
            Err(_) => {}
        }
    }
    for b in blockers {
        let _ = std::fs::remove_file(b);
    }
}

/// Exits with `code` after removing every temporary path.
pub(crate) fn exit(code: i32) -> ! {
    clean(&mut pending());
    std::process::exit(code)
}

/// Removes the temporary paths on SIGINT, SIGTERM and SIGHUP, then ends the process by the
/// signal's default action (a shell reports 128 + its number). Installed once, by `main_with`.
pub(crate) fn on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else { return };
    let _ = std::thread::Builder::new().name("mpc-signals".into()).spawn(move || {
        if let Some(sig) = signals.forever().next() {
            // The simulator writes no more, and what it had under way ends; then the list,
            // held to the end: a publish in progress finishes its rename first, and no new one
            // starts.
            mpc_sim::files::stop_writes();
            std::thread::sleep(std::time::Duration::from_millis(20));
            let mut list = pending();
            clean(&mut list);
            // Then the signal's own default: the process ends at once (a shell sees 128 + the
            // signal), with no time for the main thread to write again, as `exit` would give it
            // while libc runs its exit handlers.
            let _ = signal_hook::low_level::emulate_default_handler(sig);
            std::process::exit(128 + sig);
        }
    });
}

/// Writes `bytes` to `path` atomically (see the module docs).
///
/// # Errors
/// "cannot write `path`: ..." for any I/O error; the old file is then as it was.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        sweep(dir);
    }
    mpc_codegen::write_atomic_observed(path, bytes, &mut note)
        .map_err(|e| format!("error: cannot write `{}`: {e}", path.display()))
}

/// The pid in a temporary name of ours: `.<name>.mpc-tmp-<pid>-<n>` (a [`StagedDir`]) or
/// `.<name>.<pid>.<n>.tmp` ([`mpc_codegen::write_atomic`]).
fn temp_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    if let Some((_, tail)) = rest.rsplit_once(".mpc-tmp-") {
        let (pid, n) = tail.split_once('-')?;
        n.parse::<u64>().ok()?;
        return pid.parse().ok();
    }
    let rest = rest.strip_suffix(".tmp")?;
    let (rest, n) = rest.rsplit_once('.')?;
    n.parse::<u64>().ok()?;
    let (_, pid) = rest.rsplit_once('.')?;
    pid.parse().ok()
}

/// Removes, from `dir`, the temporaries of `mpc` processes that no longer run (killed by
/// SIGKILL, or by a power loss). Only where `/proc` tells which processes run.
pub(crate) fn sweep(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temp_pid) else { continue };
        if pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists() {
            continue;
        }
        let path = e.path();
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.is_dir() => {
                let _ = std::fs::remove_dir_all(&path);
            }
            Ok(m) if m.is_file() => {
                let _ = std::fs::remove_file(&path);
            }
            _ => {}
        }
    }
}

/// A directory written whole: everything goes into [`path`](StagedDir::path), and
/// [`commit`](StagedDir::commit) puts it in the place of the target at once. Dropped without a
/// commit, it is removed and the target is as it was.
pub(crate) struct StagedDir {
    target: PathBuf,
    stage: PathBuf,
}

impl StagedDir {
    /// A stage for `target`, beside it. An existing `target` must be a directory whose entries
    /// are all outputs that `mpc` writes there (`ours`, by path relative to `target`): a run
    /// never replaces a directory that holds the user's own files (`--out .`).
    ///
    /// # Errors
    /// When `target` is not a directory, holds other files, or the stage cannot be made.
    pub(crate) fn new(target: &Path, ours: &dyn Fn(&Path) -> bool) -> Result<Self, String> {
        let target = match std::fs::symlink_metadata(target) {
            // Publish where the link points (a link to a dir on another disk stays a link).
            Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(target)
                .map_err(|e| format!("error: cannot resolve `{}`: {e}", target.display()))?,
            _ => target.to_path_buf(),
        };
        match std::fs::symlink_metadata(&target) {
            Ok(m) if !m.is_dir() => {
                return Err(format!("error: `{}` exists and is not a directory", target.display()))
            }
            Ok(_) => {
                let mut foreign = Vec::new();
                foreign_entries(&target, Path::new(""), ours, &mut foreign);
                if !foreign.is_empty() {
                    let shown: Vec<String> =
                        foreign.iter().take(5).map(|p| format!("`{}`", p.display())).collect();
                    return Err(format!(
                        "error: `{}` holds files that `mpc` did not write there ({}{}): refusing to replace it\n  = hint: `--out` is replaced as a whole; name a new or empty directory, or one an earlier run wrote",
                        target.display(),
                        shown.join(", "),
                        if foreign.len() > 5 { format!(" and {} more", foreign.len() - 5) } else { String::new() }
                    ));
                }
            }
            Err(_) => {}
        }
        let name = target
            .file_name()
            .ok_or_else(|| format!("error: `{}` has no directory name", target.display()))?
            .to_string_lossy()
            .into_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)
            .map_err(|e| format!("error: cannot create `{}`: {e}", parent.display()))?;
        sweep(&parent);
        static COUNT: AtomicU64 = AtomicU64::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let stage = parent.join(format!(".{name}.mpc-tmp-{}-{n}", std::process::id()));
        // Listed and made under the list's lock: a signal's clean-up sees both or neither.
        let mut list = pending();
        if let Err(e) = std::fs::create_dir(&stage) {
            return Err(format!("error: cannot create `{}`: {e}", stage.display()));
        }
        list.push(stage.clone());
        Ok(Self { target, stage })
    }

    /// Where the run writes its files.
    pub(crate) fn path(&self) -> &Path {
        &self.stage
    }

    /// Puts the stage in the target's place, in one rename (an exchange when the target exists),
    /// and removes the old directory.
    ///
    /// # Errors
    /// When the rename fails; the target is then as it was.
    pub(crate) fn commit(self) -> Result<(), String> {
        let fail = |e: &dyn std::fmt::Display| {
            format!(
                "error: cannot put `{}` in place of `{}`: {e}",
                self.stage.display(),
                self.target.display()
            )
        };
        {
            let _held = pending();
            if std::fs::symlink_metadata(&self.target).is_ok() {
                rustix::fs::renameat_with(
                    rustix::fs::CWD,
                    &self.stage,
                    rustix::fs::CWD,
                    &self.target,
                    rustix::fs::RenameFlags::EXCHANGE,
                )
                .map_err(|e| fail(&e))?;
            } else {
                std::fs::rename(&self.stage, &self.target).map_err(|e| fail(&e))?;
            }
        }
        // The stage path now holds the old directory (or nothing); Drop removes it.
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        let mut list = pending();
        let _ = std::fs::remove_dir_all(&self.stage);
        if let Some(i) = list.iter().position(|p| p == &self.stage) {
            list.swap_remove(i);
        }
    }
}

/// The entries under `dir` (`rel` below the target) that `ours` does not take, depth first.
fn foreign_entries(dir: &Path, rel: &Path, ours: &dyn Fn(&Path) -> bool, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.flatten().collect();
    entries.sort_by_key(std::fs::DirEntry::file_name);
    for e in entries {
        let r = rel.join(e.file_name());
        let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
        if !ours(&r) {
            out.push(r);
        } else if is_dir {
            foreign_entries(&e.path(), &r, ours, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mpc-publish-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn temporary_names_carry_their_pid() {
        assert_eq!(temp_pid(".demo.mpc-tmp-123-0"), Some(123));
        assert_eq!(temp_pid(".a.b.mpc-tmp-7-12"), Some(7));
        assert_eq!(temp_pid(".summary.json.4242.3.tmp"), Some(4242));
        assert_eq!(temp_pid("summary.json"), None);
        assert_eq!(temp_pid(".hidden.tmp"), None);
        assert_eq!(temp_pid(".x.mpc-tmp-12"), None);
    }

    #[test]
    fn a_committed_stage_replaces_the_whole_directory() {
        let root = scratch("commit");
        let target = root.join("out");
        std::fs::create_dir_all(target.join("sub")).unwrap();
        std::fs::write(target.join("a.txt"), "old").unwrap();
        std::fs::write(target.join("sub/b.txt"), "old").unwrap();
        let ours = |p: &Path| ["a.txt", "sub", "sub/b.txt"].iter().any(|o| Path::new(o) == p);
        let stage = StagedDir::new(&target, &ours).unwrap();
        std::fs::write(stage.path().join("a.txt"), "new").unwrap();
        stage.commit().unwrap();
        assert_eq!(std::fs::read_to_string(target.join("a.txt")).unwrap(), "new");
        assert!(!target.join("sub").exists(), "the old directory's other files are gone");
        let left: Vec<_> = std::fs::read_dir(&root).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(left, vec![std::ffi::OsString::from("out")], "no stage left");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_directory_with_the_users_files_is_refused_and_a_dropped_stage_leaves_nothing() {
        let root = scratch("foreign");
        let target = root.join("out");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join("notes.md"), "mine").unwrap();
        let ours = |p: &Path| p == Path::new("a.txt");
        let e = StagedDir::new(&target, &ours).err().unwrap();
        assert!(e.contains("`notes.md`") && e.contains("refusing"), "{e}");
        std::fs::remove_file(target.join("notes.md")).unwrap();
        let stage = StagedDir::new(&target, &ours).unwrap();
        std::fs::write(stage.path().join("a.txt"), "new").unwrap();
        drop(stage);
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn the_temporaries_of_dead_processes_are_swept() {
        let root = scratch("sweep");
        // pid 4194304 is above Linux's largest pid: no such process.
        std::fs::create_dir(root.join(".out.mpc-tmp-4194304-0")).unwrap();
        std::fs::write(root.join(".summary.json.4194304.0.tmp"), "").unwrap();
        let mine = root.join(format!(".out.mpc-tmp-{}-99", std::process::id()));
        std::fs::create_dir(&mine).unwrap();
        sweep(&root);
        let mut left: Vec<_> = std::fs::read_dir(&root).unwrap().flatten().map(|e| e.path()).collect();
        left.sort();
        assert_eq!(left, vec![mine]);
        let _ = std::fs::remove_dir_all(&root);
    }
}
