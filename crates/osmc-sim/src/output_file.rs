//! Output files that appear whole or not at all.
//!
//! A log is written to a uniquely named temporary in the target's directory
//! (`.<name>.<random>.partial`, created with `O_CREAT | O_EXCL` by `tempfile`, so it is never
//! opened through a planted symlink and two runs never share one), and renamed onto the
//! target when it is finished. The target must be absent or a regular file: a directory, a
//! FIFO, a device (`/dev/null`) or a symlink to one of them is refused before anything is
//! simulated, since the rename would replace the node itself.

use crate::error::{SimError, SimResult};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Suffix of the temporaries (also what docs/logs.md tells users to look for).
pub const PARTIAL_SUFFIX: &str = ".partial";

/// The error text of an I/O error with its OS cause (`e.kind()` and the errno text), e.g.
/// "No space left on device (os error 28)".
pub fn io_reason(e: &std::io::Error) -> String {
    e.to_string()
}

/// The message of an error followed by its sources (`a: b: c`), so the OS cause of a
/// wrapped error (the MCAP writer's "I/O error") reaches the user.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(c) = src {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        src = c.source();
    }
    s
}

fn refuse(out: &Path, reason: impl crate::error::Reason) -> SimError {
    SimError::bad(&out.display().to_string(), "--out", reason)
}

/// The directory a target lives in ("." for a bare file name).
fn directory_of(out: &Path) -> PathBuf {
    match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks that `out` may be written: it has a file name, no ancestor that exists is
/// anything but a directory, and the target is absent or a regular file.
/// Bad targets are [`SimError::BadInput`] (exit 2).
pub fn check_target(out: &Path) -> SimResult<()> {
    if out.as_os_str().is_empty() {
        return Err(refuse(out, "empty path"));
    }
    if out.file_name().is_none() || out.as_os_str().to_string_lossy().ends_with('/') {
        return Err(refuse(out, "names a directory, not a file"));
    }
    // The nearest existing ancestor must be a directory ("afile/x.mcap" with a regular
    // "afile" would otherwise end in "File exists").
    let mut dir = directory_of(out);
    loop {
        match std::fs::metadata(&dir) {
            Ok(md) if md.is_dir() => break,
            Ok(_) => {
                return Err(refuse(
                    out,
                    format!("{} exists and is not a directory", dir.display()),
                ));
            }
            Err(_) => match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => dir = p.to_path_buf(),
                _ => break,
            },
        }
    }
    match std::fs::metadata(out) {
        Ok(md) if md.is_file() => Ok(()),
        Ok(md) => Err(refuse(
            out,
            format!(
                "exists and is a {}, not a regular file; refusing to replace it",
                kind_of(&md)
            ),
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A dangling symlink would be replaced by the rename: harmless, allowed.
            Ok(())
        }
        Err(e) => Err(refuse(out, format!("cannot inspect: {}", io_reason(&e)))),
    }
}

fn kind_of(md: &std::fs::Metadata) -> &'static str {
    let ft = md.file_type();
    if ft.is_dir() {
        return "directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "FIFO";
        }
        if ft.is_char_device() {
            return "character device";
        }
        if ft.is_block_device() {
            return "block device";
        }
        if ft.is_socket() {
            return "socket";
        }
    }
    "special file"
}

/// A file being written: an exclusive temporary that [`OutputFile::commit`] renames onto
/// the target. Dropped without a commit (an error path), the temporary is removed.
#[derive(Debug)]
pub struct OutputFile {
    tmp: tempfile::NamedTempFile,
    out: PathBuf,
}

impl OutputFile {
    /// Checks the target ([`check_target`]), creates its directory if needed and an
    /// exclusive temporary beside it.
    pub fn create(out: &Path) -> SimResult<Self> {
        check_target(out)?;
        let dir = directory_of(out);
        std::fs::create_dir_all(&dir)
            .map_err(|e| SimError::output(&dir, format!("cannot create: {}", io_reason(&e))))?;
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(PARTIAL_SUFFIX)
            .tempfile_in(&dir)
            .map_err(|e| {
                SimError::output(
                    &dir,
                    format!("cannot create a temporary file: {}", io_reason(&e)),
                )
            })?;
        Ok(OutputFile {
            tmp,
            out: out.to_path_buf(),
        })
    }

    /// The temporary's path (for messages).
    #[cfg(test)]
    pub fn temp_path(&self) -> &Path {
        self.tmp.path()
    }

    /// A second handle on the temporary (a duplicated descriptor, not a reopen by path), to
    /// write through.
    pub fn writer(&self) -> SimResult<File> {
        self.tmp
            .as_file()
            .try_clone()
            .map_err(|e| SimError::output(self.tmp.path(), io_reason(&e)))
    }

    /// Flushes the data to disk and renames the temporary onto the target (atomic within
    /// one file system). The target is checked again, so a node created meanwhile is not
    /// replaced either.
    pub fn commit(self) -> SimResult<PathBuf> {
        let tmp_path = self.tmp.path().to_path_buf();
        self.tmp
            .as_file()
            .sync_all()
            .map_err(|e| SimError::output(&tmp_path, io_reason(&e)))?;
        check_target(&self.out)?;
        self.tmp
            .persist(&self.out)
            .map_err(|e| SimError::output(&self.out, io_reason(&e.error)))?;
        Ok(self.out)
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.tmp.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.tmp.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_temporaries_for_one_target_differ() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("x.mcap");
        let a = OutputFile::create(&out).expect("a");
        let b = OutputFile::create(&out).expect("b");
        assert_ne!(a.temp_path(), b.temp_path());
    }

    #[test]
    fn a_directory_target_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let e = check_target(dir.path()).expect_err("directory");
        assert_eq!(e.exit_code(), 2, "{e}");
    }

    #[test]
    fn a_file_as_parent_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        let f = dir.path().join("afile");
        std::fs::write(&f, b"x").expect("write");
        let e = check_target(&f.join("x.mcap")).expect_err("parent is a file");
        assert!(e.to_string().contains("is not a directory"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn commit_replaces_a_regular_file_and_drop_removes_the_temporary() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("x.mcap");
        std::fs::write(&out, b"old").expect("write");
        let mut f = OutputFile::create(&out).expect("create");
        f.write_all(b"new").expect("write");
        f.commit().expect("commit");
        assert_eq!(std::fs::read(&out).expect("read"), b"new");
        let g = OutputFile::create(&out).expect("create");
        let tmp = g.temp_path().to_path_buf();
        drop(g);
        assert!(!tmp.exists());
        assert_eq!(std::fs::read(&out).expect("read"), b"new");
    }
}
