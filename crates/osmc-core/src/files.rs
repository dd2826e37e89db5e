//! The file rules every reader and writer of osmc shares, in one place so that no call site
//! can forget one.
//!
//! Reading ([`read_regular`]): only regular files are opened. The kind and the size are
//! checked from the metadata *before* the file is opened, because opening a FIFO blocks
//! until a writer appears (a hang no signal check can end) and reading a device such as
//! `/dev/zero` never ends; the size is checked again while reading, in case the file grew.
//!
//! Writing ([`AtomicFile`]): a uniquely named temporary beside the target
//! (`.<name>.<random><suffix>`, created with `O_EXCL`, never through a symlink) renamed onto
//! the target when complete, so a reader sees the old file or the new one. A new file gets
//! the mode `open()` gives (0666 less the umask), a replaced file keeps its mode.
//! [`check_target`] holds what may be replaced at all: only an absent path or a regular,
//! writable file that is none of the run's inputs (compared by device and inode, so a
//! symlink or another spelling of an input is caught too).

use std::fs::{File, Metadata};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

/// What kind of node `md` describes ("directory", "FIFO", "character device", ...), for
/// messages.
pub fn file_kind(md: &Metadata) -> &'static str {
    let ft = md.file_type();
    if ft.is_file() {
        return "regular file";
    }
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

fn not_regular(md: &Metadata) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!(
            "not a regular file (a {}); refusing to read it",
            file_kind(md)
        ),
    )
}

fn too_large(len: u64, limit: u64, limit_name: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("{len} bytes, larger than the limit of {limit} bytes ({limit_name})"),
    )
}

/// Reads the regular file at `path` (symlinks followed), refusing up front a directory, a
/// FIFO, a device or a socket, and a file longer than `limit` bytes (`limit_name` names the
/// constant in the message). Never blocks on a FIFO and never reads more than `limit` + 1
/// bytes.
pub fn read_regular(path: &Path, limit: u64, limit_name: &str) -> io::Result<Vec<u8>> {
    let md = std::fs::metadata(path)?;
    if !md.is_file() {
        return Err(not_regular(&md));
    }
    if md.len() > limit {
        return Err(too_large(md.len(), limit, limit_name));
    }
    let f = File::open(path)?;
    // The node may have been swapped between the two calls: check what was opened.
    let md = f.metadata()?;
    if !md.is_file() {
        return Err(not_regular(&md));
    }
    let mut bytes = Vec::with_capacity(md.len() as usize);
    f.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64, limit, limit_name));
    }
    Ok(bytes)
}

/// [`read_regular`] as UTF-8 text.
pub fn read_regular_text(path: &Path, limit: u64, limit_name: &str) -> io::Result<String> {
    String::from_utf8(read_regular(path, limit, limit_name)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
}

/// Whether `a` and `b` name the same existing file (same device and inode; symlinks
/// followed). False when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        #[cfg(unix)]
        (Ok(x), Ok(y)) => {
            use std::os::unix::fs::MetadataExt;
            x.dev() == y.dev() && x.ino() == y.ino()
        }
        #[cfg(not(unix))]
        (Ok(_), Ok(_)) => match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        },
        _ => false,
    }
}

/// The directory a target lives in ("." for a bare file name).
pub fn directory_of(out: &Path) -> PathBuf {
    match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Why `out` may not be written, or `Ok` when it may: it names a file (not `x/`), its
/// nearest existing ancestor is a directory, and it is absent or a regular file that is
/// writable and none of `inputs` (the run would destroy what it read). A read-only file is
/// refused rather than replaced behind its owner's back: the rename would succeed, since it
/// needs only the directory's permission.
pub fn check_target(out: &Path, inputs: &[PathBuf]) -> Result<(), String> {
    if out.as_os_str().is_empty() {
        return Err("empty path".into());
    }
    if out.file_name().is_none() || out.as_os_str().to_string_lossy().ends_with('/') {
        return Err("names a directory, not a file".into());
    }
    // The nearest existing ancestor must be a directory ("afile/x.mcap" with a regular
    // "afile" would otherwise end in "File exists").
    let mut dir = directory_of(out);
    loop {
        match std::fs::metadata(&dir) {
            Ok(md) if md.is_dir() => break,
            Ok(_) => return Err(format!("{} exists and is not a directory", dir.display())),
            Err(_) => match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => dir = p.to_path_buf(),
                _ => break,
            },
        }
    }
    match std::fs::metadata(out) {
        Ok(md) if md.is_file() => {
            if let Some(input) = inputs.iter().find(|i| same_file(out, i)) {
                return Err(format!(
                    "is {}, an input of this run; refusing to replace it",
                    if input.as_path() == out {
                        "the file".to_string()
                    } else {
                        format!("the same file as {}", input.display())
                    }
                ));
            }
            if md.permissions().readonly() {
                return Err(format!(
                    "is read-only (mode {}); refusing to replace it (make it writable or remove it)",
                    mode_str(&md)
                ));
            }
            Ok(())
        }
        Ok(md) => Err(format!(
            "exists and is a {}, not a regular file; refusing to replace it",
            file_kind(&md)
        )),
        // A dangling symlink would be replaced by the rename: harmless, allowed.
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(format!("cannot inspect: {e}")),
    }
}

fn mode_str(md: &Metadata) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        format!("{:04o}", md.permissions().mode() & 0o7777)
    }
    #[cfg(not(unix))]
    {
        let _ = md;
        "read-only".to_string()
    }
}

/// A file being written: an exclusive temporary beside the target that
/// [`AtomicFile::commit`] renames onto it. Dropped without a commit (an error path), the
/// temporary is removed.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: tempfile::NamedTempFile,
    out: PathBuf,
}

impl AtomicFile {
    /// Creates the target's directory if needed and an exclusive temporary beside it,
    /// `.<name>.<random><suffix>`, with mode 0666 less the umask, or the mode of the file
    /// it will replace. Check the target first ([`check_target`]).
    pub fn create(out: &Path, suffix: &str) -> io::Result<Self> {
        let dir = directory_of(out);
        std::fs::create_dir_all(&dir)?;
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let prefix = format!(".{name}.");
        let mut b = tempfile::Builder::new();
        b.prefix(&prefix).suffix(suffix);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // open(2)'s mode: the umask applies, as for any file a program creates.
            b.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = b.tempfile_in(&dir)?;
        if let Ok(md) = std::fs::metadata(out)
            && md.is_file()
        {
            // A replaced file keeps its mode (explicit chmod: no umask).
            tmp.as_file().set_permissions(md.permissions())?;
        }
        Ok(AtomicFile {
            tmp,
            out: out.to_path_buf(),
        })
    }

    /// The temporary's path (for messages).
    pub fn temp_path(&self) -> &Path {
        self.tmp.path()
    }

    /// The target.
    pub fn target(&self) -> &Path {
        &self.out
    }

    /// A second handle on the temporary (a duplicated descriptor, not a reopen by path).
    pub fn writer(&self) -> io::Result<File> {
        self.tmp.as_file().try_clone()
    }

    /// Flushes the data to disk and renames the temporary onto the target (atomic within
    /// one file system).
    pub fn commit(self) -> io::Result<PathBuf> {
        self.tmp.as_file().sync_all()?;
        self.tmp.persist(&self.out).map_err(|e| e.error)?;
        Ok(self.out)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.tmp.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.tmp.flush()
    }
}

/// Writes `bytes` to `out` whole or not at all ([`AtomicFile`] with the suffix `.tmp`).
pub fn write_atomic(out: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(out, ".tmp")?;
    f.write_all(bytes)?;
    f.commit().map(drop)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("f.toml");
        let ok = std::process::Command::new("mkfifo")
            .arg(&p)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            return;
        }
        let e = read_regular(&p, 100, "LIMIT").expect_err("fifo");
        assert!(e.to_string().contains("not a regular file (a FIFO)"), "{e}");
    }

    #[test]
    fn the_size_is_checked_before_reading() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("big");
        std::fs::write(&p, [0u8; 200]).expect("write");
        let e = read_regular(&p, 100, "LIMIT").expect_err("too large");
        assert!(e.to_string().contains("limit of 100 bytes (LIMIT)"), "{e}");
        assert_eq!(read_regular(&p, 200, "LIMIT").expect("read").len(), 200);
    }

    #[test]
    fn an_input_is_never_a_target() {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("m.safetensors");
        std::fs::write(&p, b"x").expect("write");
        let e = check_target(&p, std::slice::from_ref(&p)).expect_err("input");
        assert!(e.contains("an input of this run"), "{e}");
        assert!(check_target(&dir.path().join("other"), &[p]).is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("x");
        std::fs::write(&p, b"old").expect("write");
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).expect("chmod");
        write_atomic(&p, b"new").expect("write");
        let mode = std::fs::metadata(&p).expect("md").permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        assert_eq!(std::fs::read(&p).expect("read"), b"new");
    }
}
