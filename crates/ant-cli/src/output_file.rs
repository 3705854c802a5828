//! Every file antcov writes (experiment JSON, CSV, PNG and Markdown, `--trace`) is
//! written under a temporary name in its own directory and renamed into place once it is
//! complete and on disk. Whatever stops the writing (a second Ctrl-C, SIGTERM, SIGKILL, a
//! full disk, a file-size limit) leaves either the old file or the new one under the name
//! asked for, never a truncated one.
//!
//! The temporary name is `.STEM.XXXXXX.tmp.EXT`, `XXXXXX` random, so a run killed
//! mid-write leaves a hidden file that no later run trips over. An error before
//! [`OutputFile::commit`] removes it.
//!
//! Only a regular file (or nothing) is ever replaced: renaming over a FIFO, a device, a
//! socket or a directory would put a file where the system keeps something else (run as
//! root with `--log /dev/null`, it would replace `/dev/null`). [`refuse_special`] says
//! what is there instead; it runs when a file is started and again just before the
//! rename, with or without `--force`.

use std::fs::{File, FileType, Permissions};
use std::io::{self, Write};
use std::os::unix::fs::{FileTypeExt as _, PermissionsExt as _};
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

/// A file being written under a temporary name; [`OutputFile::commit`] renames it into
/// place, dropping it removes it.
#[derive(Debug)]
pub struct OutputFile {
    tmp: NamedTempFile,
    path: PathBuf,
}

impl OutputFile {
    /// Starts writing `path`: creates the temporary file beside it (so that a directory
    /// that cannot be written is reported now, not when the work is done).
    pub fn create(path: &Path) -> io::Result<Self> {
        refuse_special(path)?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = |p: Option<&std::ffi::OsStr>| p.map(|s| s.to_os_string()).unwrap_or_default();
        let mut prefix = std::ffi::OsString::from(".");
        prefix.push(name(path.file_stem()));
        prefix.push(".");
        let mut suffix = std::ffi::OsString::from(".tmp");
        // The extension stays last: the PNG encoder picks its format from it.
        if let Some(ext) = path.extension() {
            suffix.push(".");
            suffix.push(ext);
        }
        let tmp = tempfile::Builder::new()
            .prefix(&prefix)
            .suffix(&suffix)
            // Read-write for everyone the umask allows, as `File::create` would make it.
            .permissions(Permissions::from_mode(0o666))
            .tempfile_in(dir)?;
        Ok(Self {
            tmp,
            path: path.to_owned(),
        })
    }

    /// The file being written.
    pub fn file(&mut self) -> &mut File {
        self.tmp.as_file_mut()
    }

    /// The temporary name, for writers that open the file by name.
    pub fn tmp_path(&self) -> &Path {
        self.tmp.path()
    }

    /// The name the file gets when committed.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes the file to disk and renames it into place, replacing any file there.
    pub fn commit(self) -> io::Result<()> {
        self.tmp.as_file().sync_all()?;
        refuse_special(&self.path)?;
        self.tmp.persist(&self.path).map(drop).map_err(|e| e.error)
    }

    /// Like [`Self::commit`], but fails with [`io::ErrorKind::AlreadyExists`] (and
    /// removes the temporary file) if a file appeared under the name meanwhile.
    pub fn commit_new(self) -> io::Result<()> {
        self.tmp.as_file().sync_all()?;
        refuse_special(&self.path)?;
        self.tmp
            .persist_noclobber(&self.path)
            .map(drop)
            .map_err(|e| e.error)
    }
}

/// Something at an output path that antcov will not replace.
#[derive(Debug, thiserror::Error)]
#[error("{path} is {kind}, not a regular file: antcov replaces only regular files")]
pub struct NotAFile {
    /// The output path.
    pub path: String,
    /// What is there, with its article: "a FIFO", "a symbolic link to a directory", ...
    pub kind: String,
}

/// The kind of a file that is not a regular one, with its article.
fn kind_of(t: FileType) -> Option<&'static str> {
    if t.is_file() {
        None
    } else if t.is_dir() {
        Some("a directory")
    } else if t.is_fifo() {
        Some("a FIFO")
    } else if t.is_char_device() {
        Some("a character device")
    } else if t.is_block_device() {
        Some("a block device")
    } else if t.is_socket() {
        Some("a socket")
    } else {
        Some("an unknown kind of file")
    }
}

/// Fails (with a [`NotAFile`] inside the `io::Error`) if something other than a regular
/// file is at `path`: a directory, FIFO, device or socket, or a symbolic link to one.
/// Nothing there, a regular file, or a link that leads nowhere pass.
pub fn refuse_special(path: &Path) -> io::Result<()> {
    let link = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    let kind = if link.file_type().is_symlink() {
        match std::fs::metadata(path) {
            Ok(m) => kind_of(m.file_type()).map(|k| format!("a symbolic link to {k}")),
            Err(_) => None,
        }
    } else {
        kind_of(link.file_type()).map(str::to_owned)
    };
    match kind {
        None => Ok(()),
        Some(kind) => Err(io::Error::other(NotAFile {
            path: path.display().to_string(),
            kind,
        })),
    }
}

/// [`refuse_special`] for a log file (which the MCAP writer writes by itself), its error
/// naming `flag`.
pub fn refuse_special_log(flag: &str, path: &Path) -> anyhow::Result<()> {
    use anyhow::Context as _;
    refuse_special(path).with_context(|| format!("{flag} {}", path.display()))
}

/// Writes `bytes` to `path` through an [`OutputFile`].
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = OutputFile::create(path)?;
    f.file().write_all(bytes)?;
    f.commit()
}

/// Fails if a file cannot be created in the directory of `path` (which must exist).
pub fn check_writable(path: &Path) -> io::Result<()> {
    OutputFile::create(path).map(drop)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("antcov-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_file_appears_only_when_committed() {
        let d = dir("commit");
        let path = d.join("r.json");
        let mut f = OutputFile::create(&path).unwrap();
        f.file().write_all(b"{}").unwrap();
        assert!(!path.exists());
        let tmp = names(&d);
        assert!(
            tmp[0].starts_with(".r.") && tmp[0].ends_with(".tmp.json"),
            "{tmp:?}"
        );
        f.commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"{}");
        assert_eq!(names(&d), ["r.json"]);
        write(&path, b"[]").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"[]");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_dropped_file_leaves_nothing_and_commit_new_keeps_the_old() {
        let d = dir("drop");
        let path = d.join("t.csv");
        drop(OutputFile::create(&path).unwrap());
        assert!(names(&d).is_empty());
        std::fs::write(&path, b"old").unwrap();
        let mut f = OutputFile::create(&path).unwrap();
        f.file().write_all(b"new").unwrap();
        let e = f.commit_new().unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(names(&d), ["t.csv"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Whether `f` failed because `kind` is at the path.
    fn refused_as(e: io::Error, kind: &str) -> bool {
        e.get_ref()
            .and_then(|i| i.downcast_ref::<NotAFile>())
            .is_some_and(|n| n.kind == kind)
    }

    #[test]
    fn only_regular_files_are_replaced() {
        let d = dir("special");
        let fifo = d.join("fifo.mcap");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let sock = d.join("sock.json");
        let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
        let sub = d.join("sub.md");
        std::fs::create_dir(&sub).unwrap();
        let to_fifo = d.join("link.csv");
        std::os::unix::fs::symlink(&fifo, &to_fifo).unwrap();
        for (path, kind) in [
            (&fifo, "a FIFO"),
            (&sock, "a socket"),
            (&sub, "a directory"),
            (&to_fifo, "a symbolic link to a FIFO"),
        ] {
            let e = OutputFile::create(path).unwrap_err();
            assert!(refused_as(e, kind), "{}", path.display());
            assert!(refused_as(write(path, b"x").unwrap_err(), kind));
        }
        // A character device, made here (root only: elsewhere mknod fails and the case
        // is left out). 1:3 is the null device, so nothing is harmed either way.
        let dev = d.join("null.json");
        let mknod = std::process::Command::new("mknod")
            .arg(&dev)
            .args(["c", "1", "3"])
            .stderr(std::process::Stdio::null())
            .status();
        if mknod.is_ok_and(|s| s.success()) {
            assert!(refused_as(
                write(&dev, b"x").unwrap_err(),
                "a character device"
            ));
            assert!(
                std::fs::metadata(&dev)
                    .unwrap()
                    .file_type()
                    .is_char_device()
            );
        }
        // Appearing between the start and the rename is caught too.
        let late = d.join("late.json");
        let f = OutputFile::create(&late).unwrap();
        let made = std::process::Command::new("mkfifo")
            .arg(&late)
            .status()
            .unwrap();
        assert!(made.success());
        assert!(refused_as(f.commit().unwrap_err(), "a FIFO"));
        assert!(
            std::fs::symlink_metadata(&late)
                .unwrap()
                .file_type()
                .is_fifo()
        );
        // Nothing left behind, the special files untouched.
        let mut left = names(&d);
        left.retain(|n| n.starts_with('.'));
        assert!(left.is_empty(), "{left:?}");
        assert!(
            std::fs::symlink_metadata(&fifo)
                .unwrap()
                .file_type()
                .is_fifo()
        );
        // A dangling link is replaced like a missing file.
        let dangling = d.join("gone.json");
        std::os::unix::fs::symlink(d.join("nowhere"), &dangling).unwrap();
        write(&dangling, b"{}").unwrap();
        assert_eq!(std::fs::read(&dangling).unwrap(), b"{}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
