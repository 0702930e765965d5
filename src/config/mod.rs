//! Configuration files (TOML, serde, `deny_unknown_fields`): designs, soil and tool material, fidelity presets,
//! studies. Every field carries its unit in its name; every value is range-checked and a bad file gets one
//! error naming the file, the field, the value and the allowed range.

pub mod design;
pub mod executor;
pub mod fidelity;
pub mod fidelity_study;
pub mod soil;
pub mod study;
pub mod validate;

use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// A config error, always tied to a file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Syntax { file: PathBuf, message: String },
    #[error("{file}: field `{field}` = {value} is out of range; allowed: {allowed}")]
    Range {
        file: PathBuf,
        field: String,
        value: String,
        allowed: String,
    },
    #[error("{file}: {message}")]
    Invalid { file: PathBuf, message: String },
}

/// Read and deserialize a TOML file; syntax and type errors carry line and column (toml's own report).
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_toml(path, &text)
}

/// Deserialize TOML text attributed to `path`.
pub fn parse_toml<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Syntax {
        file: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// What kind of file a TOML document is, from its top-level tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    Design,
    Soil,
    Fidelity,
    Study,
    FidelityStudy,
    Repose,
    Calibration,
}

/// Detect the kind of a config file from its top-level tables (`[design]`, `[particles]`, `[fidelity]`,
/// `[study]`).
pub fn detect_kind(path: &Path) -> Result<FileKind, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    let table: toml::Table = parse_toml(path, &text)?;
    let kinds = [
        ("design", FileKind::Design),
        ("particles", FileKind::Soil),
        ("fidelity", FileKind::Fidelity),
        ("fidelity_study", FileKind::FidelityStudy),
        ("study", FileKind::Study),
        ("repose", FileKind::Repose),
        ("target", FileKind::Calibration),
    ];
    kinds
        .iter()
        .find(|(k, _)| table.contains_key(*k))
        .map(|(_, kind)| *kind)
        .ok_or_else(|| ConfigError::Invalid {
            file: path.to_path_buf(),
            message:
                "not an mbopt file: expected a top-level [design], [particles] (soil), [fidelity] \
                      [study], [fidelity_study], [repose] or [target] (calibration) table"
                    .into(),
        })
}
