//! Fidelity study files (`mbopt fidelity`): the literature and modified designs ploughed at a ladder of
//! fidelity levels, each with its own seeds; the reference level (`reference`, by default the last, finest one)
//! is the one every other level's error is measured against. Paths are relative to the study file.

use super::fidelity;
use super::validate::Checker;
use super::{load_toml, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[fidelity_study]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FidelityStudySection {
    pub name: String,
    pub literature_design: PathBuf,
    pub modified_design: PathBuf,
    /// Soil file; omitted = the paper's table (embedded), as `mbopt reproduce` uses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soil: Option<PathBuf>,
    /// Speeds [m/s]; each metric is the mean over them.
    pub speeds_m_s: Vec<f64>,
    pub output_dir: PathBuf,
    /// Preset name of the level every error is measured against; omitted = the last (finest) level. A finer
    /// level with fewer seeds can then be listed after the reference without becoming it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
}

/// `[[level]]`: one fidelity preset (name or file) and the seeds it is run with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Level {
    pub fidelity: String,
    pub seeds: Vec<u64>,
}

/// A whole fidelity study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FidelityStudyFile {
    pub fidelity_study: FidelityStudySection,
    /// Coarse to fine; the last is the reference unless `fidelity_study.reference` names another.
    pub level: Vec<Level>,
}

impl FidelityStudyFile {
    /// Load, resolve relative paths against the file's directory, and validate (every preset is resolved).
    pub fn load(path: &Path) -> Result<FidelityStudyFile, ConfigError> {
        let mut f: FidelityStudyFile = load_toml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let s = &mut f.fidelity_study;
        for p in [
            Some(&mut s.literature_design),
            Some(&mut s.modified_design),
            s.soil.as_mut(),
            Some(&mut s.output_dir),
        ]
        .into_iter()
        .flatten()
        {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        }
        for l in &mut f.level {
            if l.fidelity.ends_with(".toml") && Path::new(&l.fidelity).is_relative() {
                l.fidelity = dir.join(&l.fidelity).display().to_string();
            }
        }
        f.validate(path)?;
        Ok(f)
    }

    /// Range and consistency checks.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let s = &self.fidelity_study;
        let mut c = Checker::new(path);
        c.rule(
            !s.speeds_m_s.is_empty(),
            "fidelity_study.speeds_m_s",
            "[]".into(),
            "list at least one speed",
        )
        .rule(
            !self.level.is_empty(),
            "level",
            "[]".into(),
            "add at least one [[level]] (coarse to fine; the last is the reference)",
        );
        for (i, v) in s.speeds_m_s.iter().enumerate() {
            c.range(
                &format!("fidelity_study.speeds_m_s[{i}]"),
                *v,
                0.1,
                3.0,
                "m/s",
            );
        }
        for (i, l) in self.level.iter().enumerate() {
            let mut seen = l.seeds.clone();
            seen.sort_unstable();
            seen.dedup();
            c.rule(
                !l.seeds.is_empty(),
                &format!("level[{i}].seeds"),
                "[]".into(),
                "list at least one seed",
            )
            .rule(
                seen.len() == l.seeds.len(),
                &format!("level[{i}].seeds"),
                format!("{:?}", l.seeds),
                "seeds must be distinct",
            );
            let dup = self.level[..i].iter().any(|o| o.fidelity == l.fidelity);
            c.rule(
                !dup,
                &format!("level[{i}].fidelity"),
                format!("\"{}\"", l.fidelity),
                "each level appears once",
            );
        }
        c.finish()?;
        let mut names: Vec<String> = Vec::new();
        for (i, l) in self.level.iter().enumerate() {
            let f = fidelity::resolve(&l.fidelity).map_err(|e| ConfigError::Invalid {
                file: path.to_path_buf(),
                message: format!("field `level[{i}].fidelity`: {e}"),
            })?;
            if names.contains(&f.fidelity.name) {
                return Err(ConfigError::Invalid {
                    file: path.to_path_buf(),
                    message: format!(
                        "field `level[{i}].fidelity`: preset name `{}` is used by an earlier level; \
                         each level needs its own name",
                        f.fidelity.name
                    ),
                });
            }
            names.push(f.fidelity.name);
        }
        if let Some(r) = &self.fidelity_study.reference {
            if !names.contains(r) {
                return Err(ConfigError::Invalid {
                    file: path.to_path_buf(),
                    message: format!(
                        "field `fidelity_study.reference` = \"{r}\": not the preset name of a level; \
                         allowed: {}",
                        names.join(", ")
                    ),
                });
            }
        }
        Ok(())
    }
}
