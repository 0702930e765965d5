//! Study files (`mbopt search`, `mbopt pareto`): design variables with bounds, speeds, objective, limits,
//! fidelity, seeds, budget and output directory. Paths inside a study are relative to the study file.

use super::design::{bounds, DesignFile};
use super::validate::Checker;
use super::{load_toml, ConfigError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One design variable: a range to search, or a fixed value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed: Option<f64>,
}

/// The searchable variables (full-scale units as in design files) and their allowed ranges, in the order of
/// a design vector.
pub const VARIABLES: [(&str, (f64, f64)); 11] = [
    ("gamma0_deg", bounds::GAMMA0_DEG),
    ("theta0_deg", bounds::THETA0_DEG),
    ("dtheta_deg", bounds::DTHETA_DEG),
    ("q_mm", bounds::Q_MM),
    ("dh_mm", bounds::DH_MM),
    ("ellipse_x_mm", bounds::ELLIPSE_MM),
    ("ellipse_z_mm", bounds::ELLIPSE_MM),
    ("turning_point_x_mm", bounds::TURNING_X_MM),
    ("turning_point_z_mm", bounds::TURNING_Z_MM),
    ("tip_start_deg", bounds::TIP_START_DEG),
    ("tip_shape", bounds::TIP_SHAPE),
];

/// The `study.base` values whose profile has the design variable `name` (every base has the wedge,
/// directrix and Δh variables), and what the variable is.
pub fn bases_of(name: &str) -> (&'static [&'static str], &'static str) {
    match name {
        "ellipse_x_mm" | "ellipse_z_mm" => (
            &["modified", "family"],
            "the tip-ellipse semi-axes of the modified profile (tip extents of the family) exist",
        ),
        "turning_point_x_mm" | "turning_point_z_mm" | "tip_start_deg" => (
            &["literature", "family"],
            "the turning point and tip start of the literature profile (and of the family) exist",
        ),
        "tip_shape" => (&["family"], "the tip shape of the profile family exists"),
        _ => (&["modified", "literature", "family"], "it exists"),
    }
}

/// How furrow or speed values are combined into one objective.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    Mean,
    Min,
}

/// A furrow whose inversion index counts (the right furrow only opens space, paper §3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Furrow {
    Left,
    Centre,
}

/// `[objective]`: maximize the inversion index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    pub furrows: Vec<Furrow>,
    pub combine_furrows: Combine,
    pub combine_speeds: Combine,
}

/// A limit with its penalty weight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limit {
    pub max: f64,
    pub weight: f64,
}

/// `[limits]`: constraints on the evaluation metrics (any may be omitted).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Total draft of the three bottoms, magnitude [N], at the fastest speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub draft_total_n: Option<Limit>,
    /// Σ Archard wear depth of the three bottoms [mm].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wear_total_mm: Option<Limit>,
    /// Largest von Mises stress of any bottom [MPa].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stress_max_mpa: Option<Limit>,
}

/// `[study]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySection {
    pub name: String,
    /// Anchor designs (first simplex points); the search varies the design of `base`.
    pub literature_design: PathBuf,
    pub modified_design: PathBuf,
    /// Which profile the searched designs take: "modified", "literature" (that anchor's kind and fixed
    /// fields), or "family" (the profile family containing both anchors as distinct points; fields that are
    /// not variables keep the literature design's values).
    pub base: String,
    pub soil: PathBuf,
    /// Fidelity preset name (`configs/fidelity/<name>.toml`) or a path to a fidelity file.
    pub fidelity: String,
    pub speeds_m_s: Vec<f64>,
    /// Seed of the shared bed (common random numbers across designs).
    pub seed: u64,
    /// Fresh seeds for the spread at the anchors and the final re-evaluation.
    pub spread_seeds: Vec<u64>,
    pub max_evaluations: u64,
    /// Evaluations run at once.
    #[serde(default = "one")]
    pub parallel_evaluations: u64,
    pub output_dir: PathBuf,
}

fn one() -> u64 {
    1
}

/// `[pareto]` (optional): the ε-constraint sweep of `mbopt pareto`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ParetoSection {
    /// Ladder of total-draft limits [N], ascending; omitted = 0.8, 0.9, 1.0, 1.1, 1.2 × `limits.draft_total_n.max`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub draft_limits_n: Option<Vec<f64>>,
    /// Search budget per level; omitted = `study.max_evaluations` / number of levels (at least 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluations_per_level: Option<u64>,
}

/// `[verify]` (optional): after the search, the best design and both anchors re-evaluated at another
/// (finer) fidelity on these seeds, each seed's bed shared by the three designs, so the paired differences
/// say whether the ranking found at the search fidelity holds at the finer one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerifySection {
    /// Fidelity preset name or path to a `.toml` fidelity file (relative to the study file).
    pub fidelity: String,
    /// Bed seeds of the verification (the anchors' runs are shared with `mbopt fidelity` through
    /// `--eval-cache`).
    pub seeds: Vec<u64>,
}

/// `[search]` (optional; every field has a default): how the search treats noise
/// (`crate::optimize::noise`). A candidate is compared with the incumbent on shared beds, one bed
/// added at a time while the paired gain's 95 % interval straddles 0 and could still resolve, up to
/// `max_beds_per_candidate`; the design-to-design scatter on one bed comes from `noise_replicates`
/// jittered copies of the base anchor on the study seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSection {
    /// Most beds (seeds) a candidate and the incumbent are compared on, 1 … 64.
    #[serde(default = "default_max_beds")]
    pub max_beds_per_candidate: u64,
    /// Jittered copies of the base anchor for the scatter estimate: 0 (none, scatter 0) or 2 … 64.
    #[serde(default = "default_replicates")]
    pub noise_replicates: u64,
    /// Jitter of each variable, as a fraction of its range, (0, 0.05].
    #[serde(default = "default_jitter")]
    pub jitter_fraction: f64,
    /// Seeds of beds 1, 2, … of the comparisons (bed 0 is `study.seed`); omitted: `study.seed + 1000·k`.
    /// At least `max_beds_per_candidate − 1`, distinct, none of them the study seed, a spread seed or a
    /// verification seed (those beds must stay fresh).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bed_seeds: Option<Vec<u64>>,
    /// Candidates per trust-region round, q = 1 … 1024 (`crate::optimize::batch`): the task slots your
    /// cluster gives the study (`parallel_evaluations` is the local analogue). A property of the study:
    /// the history depends on it, never on the executor.
    #[serde(
        default = "default_batch_width",
        skip_serializing_if = "is_default_batch_width"
    )]
    pub batch_width: u64,
}

fn default_batch_width() -> u64 {
    1
}

fn is_default_batch_width(q: &u64) -> bool {
    *q == default_batch_width()
}

fn default_max_beds() -> u64 {
    4
}

fn default_replicates() -> u64 {
    4
}

fn default_jitter() -> f64 {
    1e-3
}

impl Default for SearchSection {
    fn default() -> Self {
        Self {
            max_beds_per_candidate: default_max_beds(),
            noise_replicates: default_replicates(),
            jitter_fraction: default_jitter(),
            bed_seeds: None,
            batch_width: default_batch_width(),
        }
    }
}

impl SearchSection {
    /// Seed of comparison bed `k` (0: the study seed).
    pub fn bed_seed(&self, study_seed: u64, k: usize) -> u64 {
        match (k, &self.bed_seeds) {
            (0, _) => study_seed,
            (_, Some(v)) if k - 1 < v.len() => v[k - 1],
            _ => study_seed.wrapping_add(1000 * k as u64),
        }
    }
}

/// `[[promote]]` (optional, in order, each finer than the one before): after the search, the best
/// `candidates` designs of the previous level (the search's, at the study fidelity, for the first)
/// re-evaluated at `fidelity` on `seeds`; the best of the last level is the final best, verified with
/// both anchors at the finest level (`[verify]` if given, else the last promotion level).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PromoteLevel {
    /// Fidelity preset name or path to a `.toml` fidelity file (relative to the study file).
    pub fidelity: String,
    /// Designs promoted to this level, 2 … 32 (at most the previous level's).
    pub candidates: u64,
    /// Bed seeds of this level, shared by its designs.
    pub seeds: Vec<u64>,
}

/// A whole study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub study: StudySection,
    pub variables: BTreeMap<String, Variable>,
    pub objective: Objective,
    #[serde(default)]
    pub limits: Limits,
    #[serde(default)]
    pub pareto: ParetoSection,
    #[serde(default)]
    pub search: SearchSection,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub promote: Vec<PromoteLevel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify: Option<VerifySection>,
    /// `[executor]`: where the evaluations run (`config::executor`); flags override it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub executor: Option<super::executor::ExecutorSection>,
    /// Directory of the study file (set by [`StudyFile::load`]; preset names resolve from it).
    #[serde(skip)]
    pub source_dir: PathBuf,
}

impl StudyFile {
    /// Load, validate, and resolve relative paths against the study file's directory.
    pub fn load(path: &Path) -> Result<StudyFile, ConfigError> {
        let mut f: StudyFile = load_toml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        f.source_dir = dir.to_path_buf();
        // A fidelity given as a relative .toml path is relative to the study file (a preset name stays).
        let rebase = |name: &mut String| {
            if name.ends_with(".toml") && Path::new(name.as_str()).is_relative() {
                *name = dir.join(&*name).display().to_string();
            }
        };
        rebase(&mut f.study.fidelity);
        if let Some(v) = &mut f.verify {
            rebase(&mut v.fidelity);
        }
        for p in &mut f.promote {
            rebase(&mut p.fidelity);
        }
        for p in [
            &mut f.study.literature_design,
            &mut f.study.modified_design,
            &mut f.study.soil,
            &mut f.study.output_dir,
        ] {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        }
        f.validate(path)?;
        Ok(f)
    }

    /// Range and consistency checks; the anchor designs and the soil file are loaded and checked too.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        if let Some(e) = &self.executor {
            e.validate(path)?;
        }
        let s = &self.study;
        let mut c = Checker::new(path);
        c.rule(
            ["modified", "literature", "family"].contains(&s.base.as_str()),
            "study.base",
            format!("\"{}\"", s.base),
            "allowed: \"modified\", \"literature\" or \"family\"",
        )
        .rule(
            !s.speeds_m_s.is_empty(),
            "study.speeds_m_s",
            "[]".into(),
            "list at least one speed",
        )
        .rule(
            !s.spread_seeds.is_empty(),
            "study.spread_seeds",
            "[]".into(),
            "list at least one fresh seed",
        )
        .distinct_seeds(
            "study.spread_seeds",
            &s.spread_seeds,
            Some(("study.seed", s.seed)),
        )
        .int_range("study.max_evaluations", s.max_evaluations, 3, 100_000)
        .int_range(
            "study.parallel_evaluations",
            s.parallel_evaluations,
            1,
            1024,
        )
        .rule(
            !self.objective.furrows.is_empty(),
            "objective.furrows",
            "[]".into(),
            "list \"left\", \"centre\" or both",
        );
        for (i, v) in s.speeds_m_s.iter().enumerate() {
            c.range(&format!("study.speeds_m_s[{i}]"), *v, 0.1, 3.0, "m/s");
        }
        for (name, var) in &self.variables {
            let Some((_, (lo, hi))) = VARIABLES.iter().find(|(n, _)| n == name) else {
                c.rule(
                    false,
                    &format!("variables.{name}"),
                    "…".into(),
                    &format!(
                        "unknown design variable; allowed: {}",
                        VARIABLES.map(|v| v.0).join(", ")
                    ),
                );
                continue;
            };
            let f = format!("variables.{name}");
            let (bases, what) = bases_of(name);
            c.rule(
                bases.contains(&s.base.as_str()),
                &f,
                format!("(with study.base = \"{}\")", s.base),
                &format!(
                    "{what} only with study.base = {}",
                    bases
                        .iter()
                        .map(|b| format!("\"{b}\""))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ),
            );
            match (var.min, var.max, var.fixed) {
                (None, None, Some(x)) => {
                    c.range(&format!("{f}.fixed"), x, *lo, *hi, "");
                }
                (Some(a), Some(b), None) => {
                    c.range(&format!("{f}.min"), a, *lo, *hi, "")
                        .range(&format!("{f}.max"), b, *lo, *hi, "")
                        .rule(
                            a < b,
                            &format!("{f}.min"),
                            format!("{a}"),
                            "min must be below max",
                        );
                }
                _ => {
                    c.rule(
                        false,
                        &f,
                        "…".into(),
                        "give either `min` and `max`, or `fixed`",
                    );
                }
            }
        }
        for (name, l) in [
            ("limits.draft_total_n", &self.limits.draft_total_n),
            ("limits.wear_total_mm", &self.limits.wear_total_mm),
            ("limits.stress_max_mpa", &self.limits.stress_max_mpa),
        ] {
            if let Some(l) = l {
                c.range_open_low(&format!("{name}.max"), l.max, 0.0, 1e9, "")
                    .range(&format!("{name}.weight"), l.weight, 0.0, 1e6, "");
            }
        }
        if let Some(ladder) = &self.pareto.draft_limits_n {
            c.rule(
                !ladder.is_empty(),
                "pareto.draft_limits_n",
                "[]".into(),
                "list at least one draft limit",
            );
            for (i, v) in ladder.iter().enumerate() {
                c.range_open_low(&format!("pareto.draft_limits_n[{i}]"), *v, 0.0, 1e9, "N");
            }
        }
        if let Some(n) = self.pareto.evaluations_per_level {
            c.int_range("pareto.evaluations_per_level", n, 3, 100_000);
        }
        if let Some(v) = &self.verify {
            c.rule(
                !v.seeds.is_empty(),
                "verify.seeds",
                "[]".into(),
                "list at least one seed",
            )
            .distinct_seeds("verify.seeds", &v.seeds, None);
        }
        for (i, p) in self.promote.iter().enumerate() {
            c.int_range(&format!("promote[{i}].candidates"), p.candidates, 2, 32)
                .rule(
                    i == 0 || p.candidates <= self.promote[i - 1].candidates,
                    &format!("promote[{i}].candidates"),
                    format!("{}", p.candidates),
                    "at most the previous level's candidates",
                )
                .rule(
                    !p.seeds.is_empty(),
                    &format!("promote[{i}].seeds"),
                    "[]".into(),
                    "list at least one seed",
                )
                .distinct_seeds(&format!("promote[{i}].seeds"), &p.seeds, None);
        }
        let q = &self.search;
        c.int_range("search.batch_width", q.batch_width, 1, 1024);
        c.int_range(
            "search.max_beds_per_candidate",
            q.max_beds_per_candidate,
            1,
            64,
        )
        .rule(
            q.noise_replicates == 0 || (2..=64).contains(&q.noise_replicates),
            "search.noise_replicates",
            format!("{}", q.noise_replicates),
            "allowed: 0 (no scatter estimate) or 2 … 64",
        )
        .rule(
            q.jitter_fraction > 0.0 && q.jitter_fraction <= 0.05,
            "search.jitter_fraction",
            format!("{}", q.jitter_fraction),
            "allowed: (0, 0.05] of each variable's range",
        );
        let fresh: Vec<u64> = std::iter::once(s.seed)
            .chain(s.spread_seeds.iter().copied())
            .chain(self.verify.iter().flat_map(|v| v.seeds.iter().copied()))
            .collect();
        let beds: Vec<u64> = (1..q.max_beds_per_candidate as usize)
            .map(|k| q.bed_seed(s.seed, k))
            .collect();
        if let Some(v) = &q.bed_seeds {
            c.rule(
                v.len() + 1 >= q.max_beds_per_candidate as usize,
                "search.bed_seeds",
                format!("{} seeds", v.len()),
                "list at least max_beds_per_candidate − 1 seeds (bed 0 is study.seed)",
            );
        }
        for (k, b) in beds.iter().enumerate() {
            c.rule(
                !fresh.contains(b) && !beds[..k].contains(b),
                "search.bed_seeds",
                format!("{b}"),
                "comparison beds must be distinct and differ from study.seed, study.spread_seeds and verify.seeds",
            );
        }
        c.finish()?;
        DesignFile::load(&s.literature_design)?;
        DesignFile::load(&s.modified_design)?;
        super::soil::SoilFile::load(&s.soil)?;
        super::fidelity::FidelityFile::load(&self.fidelity_path(path)?)?;
        if let Some(p) = self.verify_fidelity_path(path)? {
            super::fidelity::FidelityFile::load(&p)?;
        }
        for p in self.promote_fidelity_paths(path)? {
            super::fidelity::FidelityFile::load(&p)?;
        }
        Ok(())
    }

    /// The fidelity file of `verify.fidelity` (resolved like `study.fidelity`), if the study has `[verify]`.
    pub fn verify_fidelity_path(&self, path: &Path) -> Result<Option<PathBuf>, ConfigError> {
        self.verify
            .as_ref()
            .map(|v| self.preset_path(path, "verify.fidelity", &v.fidelity))
            .transpose()
    }

    /// The fidelity files of the `[[promote]]` levels, in order (resolved like `study.fidelity`).
    pub fn promote_fidelity_paths(&self, path: &Path) -> Result<Vec<PathBuf>, ConfigError> {
        self.promote
            .iter()
            .enumerate()
            .map(|(i, p)| self.preset_path(path, &format!("promote[{i}].fidelity"), &p.fidelity))
            .collect()
    }

    /// The fidelity file of `study.fidelity`: a path ending in `.toml` (relative to the study file), or a
    /// preset name looked up as `configs/fidelity/<name>.toml` beside or above the study file's directory,
    /// then under the working directory.
    pub fn fidelity_path(&self, path: &Path) -> Result<PathBuf, ConfigError> {
        self.preset_path(path, "study.fidelity", &self.study.fidelity)
    }

    fn preset_path(&self, path: &Path, field: &str, name: &str) -> Result<PathBuf, ConfigError> {
        if name.ends_with(".toml") {
            return Ok(PathBuf::from(name));
        }
        let rel = Path::new("configs")
            .join("fidelity")
            .join(format!("{name}.toml"));
        let tried = [
            self.source_dir.join("..").join(&rel),
            self.source_dir.join(&rel),
            rel.clone(),
        ];
        tried
            .iter()
            .find(|p| p.is_file())
            .cloned()
            .ok_or_else(|| ConfigError::Invalid {
                file: path.to_path_buf(),
                message: format!(
                    "field `{field}` = \"{name}\": no preset file found (tried {}); give a preset name or a path to a .toml fidelity file",
                    tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
                ),
            })
    }
}
