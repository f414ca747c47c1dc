//! Provenance files: every output's `*.provenance.json` is one of the serde types the stages
//! define, written and read by the same code through [`write`] and [`read`]. Each type opens
//! with an [`Origin`] (flattened: its keys are the file's first keys), which carries the
//! schema version of these files, so a reader of another schema is refused by name instead
//! of misreading a renamed key.
use crate::files::{atomic_write, FileError};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the provenance files' layout; a change of any provenance type's keys bumps it.
pub const PROVENANCE_SCHEMA: u32 = 1;

/// Who made a file: the layout, the code and the commit it was built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Origin {
    /// [`PROVENANCE_SCHEMA`] of the writer.
    pub provenance_schema: u32,
    /// The writing crate's name and version (`CODE_VERSION` of each stage).
    pub code_version: String,
    /// [`crate::build_commit`] of the binary that wrote it.
    pub build_commit: String,
}

impl Origin {
    /// The origin of a file written now by `code_version`.
    pub fn now(code_version: &str) -> Self {
        Origin {
            provenance_schema: PROVENANCE_SCHEMA,
            code_version: code_version.to_string(),
            build_commit: crate::build_commit().to_string(),
        }
    }
}

/// Write `value` as pretty JSON to `path`, atomically.
pub fn write<T: Serialize>(path: &Path, value: &T) -> Result<(), FileError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| FileError::new(path, std::io::Error::other(e)))?;
    atomic_write(path, text.as_bytes())
}

/// Read a provenance file of type `T`: an error names the file, and a file of another
/// [`PROVENANCE_SCHEMA`] is refused as such before its keys are read.
pub fn read<T: DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| FileError::new(path, e))?;
    #[derive(Deserialize)]
    struct Schema {
        provenance_schema: Option<u32>,
    }
    let schema: Schema = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a provenance file: {e}", path.display()))?;
    if schema.provenance_schema != Some(PROVENANCE_SCHEMA) {
        anyhow::bail!(
            "{}: provenance schema {} (this build reads {PROVENANCE_SCHEMA}); rerun the stage that wrote it",
            path.display(),
            schema
                .provenance_schema
                .map_or("none (written before schemas)".to_string(), |s| s.to_string())
        );
    }
    serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// The keys `T` names, from a provenance file of any schema (None: no file, or not JSON
/// with those keys). For skip decisions, which key on one hash: a hash holds the code and
/// model versions, so a file whose hash matches holds the same numbers whatever its layout.
pub fn recorded<T: DeserializeOwned>(path: &Path) -> Option<T> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Example {
        #[serde(flatten)]
        origin: Origin,
        value_m: f64,
    }

    #[test]
    fn written_and_read_by_the_same_type() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.provenance.json");
        let e = Example {
            origin: Origin::now("test 0.1.0"),
            value_m: 1.5,
        };
        write(&path, &e).unwrap();
        assert_eq!(read::<Example>(&path).unwrap(), e);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("{\n  \"provenance_schema\": 1,"), "{text}");
    }

    #[test]
    fn another_schema_or_a_renamed_key_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.provenance.json");
        std::fs::write(
            &path,
            r#"{"code_version": "a", "build_commit": "b", "value_m": 1}"#,
        )
        .unwrap();
        let err = read::<Example>(&path).unwrap_err().to_string();
        assert!(err.contains("provenance schema none"), "{err}");
        std::fs::write(
            &path,
            r#"{"provenance_schema": 1, "code_version": "a", "build_commit": "b", "value": 1}"#,
        )
        .unwrap();
        let err = read::<Example>(&path).unwrap_err().to_string();
        assert!(err.contains("value_m"), "{err}");
    }
}
