//! Every file antcov writes (experiment JSON, CSV, PNG and Markdown, `--trace`) is
//! written under a temporary name in its own directory and renamed into place once it is
//! complete and on disk. Whatever stops the writing (a second Ctrl-C, SIGTERM, SIGKILL, a
//! full disk, a file-size limit) leaves either the old file or the new one under the name
//! asked for, never a truncated one.
//!
//! The temporary name is `.STEM.XXXXXX.tmp.EXT`, `XXXXXX` random, so a run killed
//! mid-write leaves a hidden file that no later run trips over. An error before
//! [`OutputFile::commit`] removes it.

use std::fs::{File, Permissions};
use std::io::{self, Write};
use std::os::unix::fs::PermissionsExt as _;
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
        self.tmp.persist(&self.path).map(drop).map_err(|e| e.error)
    }

    /// Like [`Self::commit`], but fails with [`io::ErrorKind::AlreadyExists`] (and
    /// removes the temporary file) if a file appeared under the name meanwhile.
    pub fn commit_new(self) -> io::Result<()> {
        self.tmp.as_file().sync_all()?;
        self.tmp
            .persist_noclobber(&self.path)
            .map(drop)
            .map_err(|e| e.error)
    }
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
}
