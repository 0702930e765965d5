//! Range checks that report the first violation as a `ConfigError::Range`.

use super::ConfigError;
use std::path::{Path, PathBuf};

/// Collects range checks for one file; `finish` returns the first violation.
pub struct Checker {
    file: PathBuf,
    first: Option<ConfigError>,
}

impl Checker {
    pub fn new(file: &Path) -> Checker {
        Checker {
            file: file.to_path_buf(),
            first: None,
        }
    }

    fn fail(&mut self, field: &str, value: String, allowed: String) {
        if self.first.is_none() {
            self.first = Some(ConfigError::Range {
                file: self.file.clone(),
                field: field.to_string(),
                value,
                allowed,
            });
        }
    }

    /// `lo ≤ value ≤ hi` (and finite).
    pub fn range(&mut self, field: &str, value: f64, lo: f64, hi: f64, unit: &str) -> &mut Self {
        if !(value.is_finite() && value >= lo && value <= hi) {
            self.fail(field, format!("{value}"), format!("{lo} … {hi} {unit}"));
        }
        self
    }

    /// `lo < value ≤ hi`.
    pub fn range_open_low(
        &mut self,
        field: &str,
        value: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> &mut Self {
        if !(value.is_finite() && value > lo && value <= hi) {
            self.fail(
                field,
                format!("{value}"),
                format!("greater than {lo}, at most {hi} {unit}"),
            );
        }
        self
    }

    /// Optional value in range.
    pub fn opt_range(
        &mut self,
        field: &str,
        value: Option<f64>,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> &mut Self {
        if let Some(v) = value {
            self.range(field, v, lo, hi, unit);
        }
        self
    }

    /// Integer range.
    pub fn int_range(&mut self, field: &str, value: u64, lo: u64, hi: u64) -> &mut Self {
        if value < lo || value > hi {
            self.fail(field, format!("{value}"), format!("{lo} … {hi}"));
        }
        self
    }

    /// A seed list in which no seed appears twice and, with `fresh_from`, none is that seed (a bed that must
    /// stay fresh: a repeated seed would count one bed twice in a spread or an interval).
    pub fn distinct_seeds(
        &mut self,
        field: &str,
        seeds: &[u64],
        fresh_from: Option<(&str, u64)>,
    ) -> &mut Self {
        let mut seen = std::collections::BTreeSet::new();
        for &k in seeds {
            if !seen.insert(k) {
                return self.rule(
                    false,
                    field,
                    format!("{seeds:?}"),
                    &format!("seed {k} appears twice: list distinct seeds"),
                );
            }
            if let Some((name, s)) = fresh_from.filter(|&(_, s)| s == k) {
                return self.rule(
                    false,
                    field,
                    format!("{seeds:?}"),
                    &format!("seed {s} is {name}: list fresh seeds"),
                );
            }
        }
        self
    }

    /// A cross-field rule; `message` explains it.
    pub fn rule(&mut self, ok: bool, field: &str, value: String, message: &str) -> &mut Self {
        if !ok && self.first.is_none() {
            self.first = Some(ConfigError::Invalid {
                file: self.file.clone(),
                message: format!("field `{field}` = {value}: {message}"),
            });
        }
        self
    }

    /// The first violation, if any.
    pub fn finish(&mut self) -> Result<(), ConfigError> {
        match self.first.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
