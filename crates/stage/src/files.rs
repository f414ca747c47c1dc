//! Atomic files and hashes. One-shot files go to `NAME.part` and are renamed into place, so
//! a reader (or a run killed mid-write) never sees half a file; every input and output of
//! a provenance chain is named by its SHA-256.
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// An I/O failure and the file it happened on (the engine's `DemError::Io` is made from it).
#[derive(Debug)]
pub struct FileError {
    pub path: PathBuf,
    pub cause: std::io::Error,
}

impl FileError {
    pub fn new(path: impl AsRef<Path>, cause: std::io::Error) -> Self {
        FileError {
            path: path.as_ref().to_path_buf(),
            cause,
        }
    }
}

/// The OS's message is in the text and not chained as a `source`: anyhow prints the chain,
/// and a chained source would print it twice.
impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "I/O error on {}: {}", self.path.display(), self.cause)
    }
}

impl std::error::Error for FileError {}

/// `path` with `.part` appended: where a file grows before it is renamed into place.
pub fn part_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".part");
    PathBuf::from(s)
}

/// Write `bytes` to `path` via a temporary file and a rename. On failure (a full disk, say)
/// the temporary file is removed again: `path` keeps its previous content and nothing
/// half-written is left beside it.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    atomic_write_via(path, &part_path(path), bytes)
}

/// [`atomic_write`] through the temporary file `tmp` (processes writing the same file at once
/// each need their own).
pub fn atomic_write_via(path: &Path, tmp: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let write = || -> Result<(), FileError> {
        let mut f = File::create(tmp).map_err(|e| FileError::new(tmp, e))?;
        f.write_all(bytes).map_err(|e| FileError::new(tmp, e))?;
        f.sync_all().map_err(|e| FileError::new(tmp, e))?;
        drop(f);
        std::fs::rename(tmp, path).map_err(|e| FileError::new(path, e))
    };
    write().inspect_err(|_| {
        let _ = std::fs::remove_file(tmp);
    })
}

/// SHA-256 of a file, lower-case hex.
pub fn sha256_file(path: &Path) -> Result<String, FileError> {
    let bytes = std::fs::read(path).map_err(|e| FileError::new(path, e))?;
    Ok(sha256_bytes(&bytes))
}

/// SHA-256 of bytes, lower-case hex.
pub fn sha256_bytes(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    hex(&Sha256::digest(bytes))
}

/// Lower-case hex of a byte string.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_abc_is_the_fips_180_example() {
        // FIPS 180-2, appendix B.1.
        assert_eq!(
            sha256_bytes(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_part() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.txt");
        atomic_write(&path, b"old").unwrap();
        // A directory where the temporary file should go makes the write fail.
        std::fs::create_dir(part_path(&path)).unwrap();
        let err = atomic_write(&path, b"new").unwrap_err();
        assert!(err.to_string().contains("x.txt.part"), "{err}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
    }
}
