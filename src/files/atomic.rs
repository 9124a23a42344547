//! Temporary-and-rename writes. A file is written as `.NAME.PID.partial` beside its final name,
//! synced, then renamed over it: readers see the old file or the new one, never a part.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name `path` is written under: `.NAME.PID.partial` beside it.
///
/// The process id makes it unique per process, so two runs writing the same name never write
/// into one temporary file or rename each other's. The leading dot and the `.partial` suffix
/// keep it from ever matching a final name such as `frame_00001.png`.
pub fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.partial", std::process::id()))
}

/// A temporary file's name taken apart: the final name it stands for, and the process that
/// wrote it (`None` for the older `.NAME.partial` form, which carried no id).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartialName {
    pub final_name: String,
    pub pid: Option<u32>,
}

impl PartialName {
    pub fn parse(file_name: &str) -> Option<PartialName> {
        let inner = file_name.strip_prefix('.')?.strip_suffix(".partial")?;
        if inner.is_empty() {
            return None;
        }
        if let Some((name, pid)) = inner.rsplit_once('.')
            && !pid.is_empty()
            && pid.bytes().all(|b| b.is_ascii_digit())
            && let Ok(pid) = pid.parse()
        {
            return Some(PartialName {
                final_name: name.to_string(),
                pid: Some(pid),
            });
        }
        Some(PartialName {
            final_name: inner.to_string(),
            pid: None,
        })
    }

    /// Whether the process that wrote it may still be writing: only a live process other than
    /// this one. A partial of a dead process (killed by SIGKILL, or a crash) is stale.
    fn writer_is_alive(&self) -> bool {
        match self.pid {
            None => false,
            Some(pid) if pid == std::process::id() => false,
            Some(pid) => process_exists(pid),
        }
    }
}

/// Whether process `pid` exists. Linux answers through /proc; elsewhere every process is taken
/// to be alive, so a partial is never removed from under a running writer.
fn process_exists(pid: u32) -> bool {
    let proc = Path::new("/proc");
    if proc.join("self").exists() {
        proc.join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes, from `dir`, the temporary files whose final name satisfies `ours` and whose writer
/// is no longer running: what a killed run left. Returns the names removed.
pub fn remove_stale_partials(
    dir: &Path,
    ours: impl Fn(&str) -> bool,
) -> std::io::Result<Vec<String>> {
    let mut removed = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(removed),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(partial) = PartialName::parse(&name) else {
            continue;
        };
        if ours(&partial.final_name) && !partial.writer_is_alive() && entry.path().is_file() {
            std::fs::remove_file(entry.path())?;
            removed.push(name);
        }
    }
    Ok(removed)
}

/// Writes `bytes` to `path` atomically: temporary file, sync, rename. On failure (a full disk,
/// say) the temporary file is removed and the file at `path`, if any, is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let partial = partial_path(path);
    let result = (|| {
        let mut file = std::fs::File::create(&partial)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&partial, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result
}

/// [`write_atomic`], first creating the folder `path` goes in, as `render` does for its frames.
pub fn write_atomic_creating_folder(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    write_atomic(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::{PartialName, partial_path, remove_stale_partials, write_atomic};
    use std::path::Path;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("marionette-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn partial_names_carry_the_process_id() {
        let partial = partial_path(Path::new("out/frame_00001.png"));
        let name = partial.file_name().unwrap().to_str().unwrap();
        assert_eq!(
            name,
            format!(".frame_00001.png.{}.partial", std::process::id())
        );
        assert_eq!(
            PartialName::parse(name),
            Some(PartialName {
                final_name: "frame_00001.png".into(),
                pid: Some(std::process::id())
            })
        );
    }

    #[test]
    fn the_older_partial_form_parses_without_a_pid() {
        assert_eq!(
            PartialName::parse(".walk.gif.partial"),
            Some(PartialName {
                final_name: "walk.gif".into(),
                pid: None
            })
        );
        assert_eq!(PartialName::parse("frame_00001.png"), None);
        assert_eq!(PartialName::parse("..partial"), None);
    }

    #[test]
    fn stale_partials_of_dead_writers_are_removed_and_others_kept() {
        let dir = scratch("stale");
        // u32::MAX is beyond Linux's largest pid (pid_max is at most 2^22), so it is never alive.
        for name in [
            ".frame_00001.png.4294967295.partial",
            ".frame_00002.png.partial",
            ".notes.txt.4294967295.partial",
            "frame_00003.png",
        ] {
            std::fs::write(dir.join(name), b"x").unwrap();
        }
        let mut removed = remove_stale_partials(&dir, |n| n.starts_with("frame_")).unwrap();
        removed.sort();
        assert_eq!(
            removed,
            vec![
                ".frame_00001.png.4294967295.partial",
                ".frame_00002.png.partial"
            ]
        );
        assert!(dir.join(".notes.txt.4294967295.partial").exists());
        assert!(dir.join("frame_00003.png").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_partial() {
        let dir = scratch("failed");
        let target = dir.join("attachment.out");
        std::fs::write(&target, b"old").unwrap();
        // A folder where the temporary file should go makes File::create fail, as a full disk
        // or a read-only folder would.
        std::fs::create_dir(partial_path(&target)).unwrap();
        assert!(write_atomic(&target, b"new").is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        std::fs::remove_dir(partial_path(&target)).unwrap();
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
