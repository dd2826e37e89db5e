//! Output files that appear whole or not at all.
//!
//! A log is written to a uniquely named temporary in the target's directory
//! (`.<name>.<random>.partial`, osmc-core's `files::AtomicFile`: `O_EXCL`, never opened
//! through a planted symlink, two runs never share one), and renamed onto the target when
//! it is finished. The target must be absent or a regular, writable file that is none of
//! the run's inputs: a directory, a FIFO, a device (`/dev/null`) or a symlink to one of
//! them, a read-only file, the scenario, its URDF or its model are refused before anything
//! is simulated, since the rename would replace the node itself.

use crate::error::{SimError, SimResult};
use osmc_core::files::{AtomicFile, directory_of};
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

/// Checks that `out` may be written ([`osmc_core::files::check_target`]): it has a file
/// name, no ancestor that exists is anything but a directory, and the target is absent or
/// a regular, writable file that is none of `inputs` (the files the run reads: scenario,
/// URDF, model). Bad targets are [`SimError::BadInput`] (exit 2).
pub fn check_target(out: &Path, inputs: &[PathBuf]) -> SimResult<()> {
    osmc_core::files::check_target(out, inputs).map_err(|r| refuse(out, r))
}

/// A file being written: an exclusive temporary that [`OutputFile::commit`] renames onto
/// the target ([`osmc_core::files::AtomicFile`]: 0666 less the umask for a new file, the
/// old mode for a replaced one). Dropped without a commit (an error path), the temporary
/// is removed.
#[derive(Debug)]
pub struct OutputFile {
    file: AtomicFile,
    inputs: Vec<PathBuf>,
}

impl OutputFile {
    /// Checks the target ([`check_target`] against the run's `inputs`), creates its
    /// directory if needed and an exclusive temporary beside it.
    pub fn create(out: &Path, inputs: &[PathBuf]) -> SimResult<Self> {
        check_target(out, inputs)?;
        let file = AtomicFile::create(out, PARTIAL_SUFFIX).map_err(|e| {
            SimError::output(
                &directory_of(out),
                format!("cannot create a temporary file: {}", io_reason(&e)),
            )
        })?;
        Ok(OutputFile {
            file,
            inputs: inputs.to_vec(),
        })
    }

    /// The temporary's path (for messages).
    #[cfg(test)]
    pub fn temp_path(&self) -> &Path {
        self.file.temp_path()
    }

    /// A second handle on the temporary (a duplicated descriptor, not a reopen by path), to
    /// write through.
    pub fn writer(&self) -> SimResult<File> {
        self.file
            .writer()
            .map_err(|e| SimError::output(self.file.temp_path(), io_reason(&e)))
    }

    /// Flushes the data to disk and renames the temporary onto the target (atomic within
    /// one file system). The target is checked again, so a node created meanwhile is not
    /// replaced either.
    pub fn commit(self) -> SimResult<PathBuf> {
        let out = self.file.target().to_path_buf();
        check_target(&out, &self.inputs)?;
        self.file
            .commit()
            .map_err(|e| SimError::output(&out, io_reason(&e)))
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_temporaries_for_one_target_differ() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("x.mcap");
        let a = OutputFile::create(&out, &[]).expect("a");
        let b = OutputFile::create(&out, &[]).expect("b");
        assert_ne!(a.temp_path(), b.temp_path());
    }

    #[test]
    fn a_directory_target_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let e = check_target(dir.path(), &[]).expect_err("directory");
        assert_eq!(e.exit_code(), 2, "{e}");
    }

    #[test]
    fn a_file_as_parent_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        let f = dir.path().join("afile");
        std::fs::write(&f, b"x").expect("write");
        let e = check_target(&f.join("x.mcap"), &[]).expect_err("parent is a file");
        assert!(e.to_string().contains("is not a directory"), "{e}");
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn commit_replaces_a_regular_file_and_drop_removes_the_temporary() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("x.mcap");
        std::fs::write(&out, b"old").expect("write");
        let mut f = OutputFile::create(&out, &[]).expect("create");
        f.write_all(b"new").expect("write");
        f.commit().expect("commit");
        assert_eq!(std::fs::read(&out).expect("read"), b"new");
        let g = OutputFile::create(&out, &[]).expect("create");
        let tmp = g.temp_path().to_path_buf();
        drop(g);
        assert!(!tmp.exists());
        assert_eq!(std::fs::read(&out).expect("read"), b"new");
    }
}
