//! A study file resolved into everything a search needs: the anchors' and base design files, soil,
//! fidelities, and the design space (its variables mapped onto design-file fields, θ0 + Δθ as a linear
//! constraint), the geometric pre-check, and the requests of designs on a seed's bed (docs/design.md §8).

use crate::config::design::DesignFile;
use crate::config::fidelity::{FidelityFile, FidelitySection, Metric};
use crate::config::soil::SoilFile;
use crate::config::study::{StudyFile, VARIABLES};
use crate::config::ConfigError;
use crate::geometry::modified::default_semi_axes;
use crate::geometry::profile::ProfileKind;
use crate::objective::{self, EvalSummary};
use crate::optimize::{
    DesignSpace, LinearConstraint, Outcome, Penalty, SearchSettings, SpaceError, Strategy, Variable,
};
use crate::pipeline::EvalRequest;
use crate::store::CacheError;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Largest θ0 + Δθ the search may propose [deg] (design files require θ0 + Δθ < 90°).
pub const THETA_SUM_MAX_DEG: f64 = 89.0;

/// What is wrong with a study, beyond the file checks of `StudyFile::validate`.
#[derive(Debug, Error)]
pub enum StudyError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{file}: field `{field}`: {message}")]
    Field {
        file: PathBuf,
        field: String,
        message: String,
    },
    #[error("{file}: design space: {source}")]
    Space { file: PathBuf, source: SpaceError },
    #[error("evaluation cache: {0}")]
    Cache(#[from] CacheError),
}

/// A validated study resolved into everything the search needs.
#[derive(Clone, Debug)]
pub struct StudyPlan {
    pub file: PathBuf,
    pub study: StudyFile,
    pub literature: DesignFile,
    pub modified: DesignFile,
    /// The design the searched designs are made from (`study.base`).
    pub base: DesignFile,
    pub soil: SoilFile,
    pub fidelity: FidelitySection,
    pub space: DesignSpace,
    /// `[verify]`: the finer fidelity (its seeds are `study.verify.seeds`).
    pub verify_fidelity: Option<FidelitySection>,
}

/// The value of study variable `name` in design `d`. Ellipse semi-axes of a literature or modified design:
/// the file's, else the modified profile's through-C defaults (`default_semi_axes`); profile-family fields of
/// a family design: `DesignFile::family_point`; of the other kinds, the file's field, else the modified
/// design's value (turning point R, tip start 90°, tip shape 1 for modified and 0 for literature).
fn value_of(d: &DesignFile, name: &str) -> f64 {
    let p = &d.profile;
    if p.kind == ProfileKind::Family {
        if let Some((_, v)) = d.family_point().fields().iter().find(|(n, _)| *n == name) {
            return *v;
        }
    }
    let (sx, sz) = default_semi_axes(d.design.a_mm, d.design.b_mm, d.design.dh_mm);
    match name {
        "gamma0_deg" => d.design.gamma0_deg,
        "theta0_deg" => d.design.theta0_deg,
        "dtheta_deg" => d.design.dtheta_deg,
        "q_mm" => d.design.q_mm,
        "dh_mm" => d.design.dh_mm,
        "ellipse_x_mm" => p.ellipse_x_mm.unwrap_or(sx),
        "ellipse_z_mm" => p.ellipse_z_mm.unwrap_or(sz),
        "turning_point_x_mm" => p.turning_point_x_mm.unwrap_or(d.design.b_mm),
        "turning_point_z_mm" => p.turning_point_z_mm.unwrap_or(0.0),
        "tip_start_deg" => p.tip_start_deg.unwrap_or(90.0),
        "tip_shape" => match p.kind {
            ProfileKind::Literature => 0.0,
            _ => p.tip_shape.unwrap_or(1.0),
        },
        _ => f64::NAN,
    }
}

fn set_value(d: &mut DesignFile, name: &str, v: f64) {
    let p = &mut d.profile;
    match name {
        "gamma0_deg" => d.design.gamma0_deg = v,
        "theta0_deg" => d.design.theta0_deg = v,
        "dtheta_deg" => d.design.dtheta_deg = v,
        "q_mm" => d.design.q_mm = v,
        "dh_mm" => d.design.dh_mm = v,
        "ellipse_x_mm" => p.ellipse_x_mm = Some(v),
        "ellipse_z_mm" => p.ellipse_z_mm = Some(v),
        "turning_point_x_mm" => p.turning_point_x_mm = Some(v),
        "turning_point_z_mm" => p.turning_point_z_mm = Some(v),
        "tip_start_deg" => p.tip_start_deg = Some(v),
        "tip_shape" => p.tip_shape = Some(v),
        _ => {}
    }
}

/// Where a study writes: outputs, the evaluation cache and the bed cache.
#[derive(Clone, Debug)]
pub struct StudyDirs {
    pub out: PathBuf,
    pub cache: PathBuf,
    pub beds: PathBuf,
}

impl StudyPlan {
    /// The study's directories: outputs in `output_dir`, the evaluation cache `eval_cache` or
    /// `<output_dir>/cache`, beds `bed_cache` or `<output_dir>/beds`.
    pub fn dirs(&self, bed_cache: Option<&Path>, eval_cache: Option<&Path>) -> StudyDirs {
        let out = self.study.study.output_dir.clone();
        StudyDirs {
            cache: eval_cache.map_or_else(|| out.join("cache"), Path::to_path_buf),
            beds: bed_cache.map_or_else(|| out.join("beds"), Path::to_path_buf),
            out,
        }
    }

    /// Evaluations a search makes at most: anchors on every seed, the budget, the best on the spread
    /// seeds and the `[verify]` step.
    pub fn search_evaluations(&self) -> usize {
        let st = &self.study.study;
        let verify = self.study.verify.as_ref().map_or(0, |v| 3 * v.seeds.len());
        2 * (1 + st.spread_seeds.len())
            + st.max_evaluations as usize
            + st.spread_seeds.len()
            + verify
    }

    /// Loads and validates a study file and everything it names.
    pub fn load(path: &Path) -> Result<StudyPlan, StudyError> {
        let study = StudyFile::load(path)?;
        Self::new(study, path)
    }

    /// Resolves a loaded study (`path` names it in errors).
    pub fn new(study: StudyFile, path: &Path) -> Result<StudyPlan, StudyError> {
        let s = &study.study;
        let literature = DesignFile::load(&s.literature_design)?;
        let modified = DesignFile::load(&s.modified_design)?;
        // "family": the literature design as a member of the profile family, so the search starts there and
        // every profile-family variable it leaves fixed keeps the literature's value.
        let base = match s.base.as_str() {
            "modified" => modified.clone(),
            "family" => literature.as_family(),
            _ => literature.clone(),
        };
        let soil = SoilFile::load(&s.soil)?;
        let fidelity = FidelityFile::load(&study.fidelity_path(path)?)?.fidelity;
        let verify_fidelity = match study.verify_fidelity_path(path)? {
            Some(p) => Some(FidelityFile::load(&p)?.fidelity),
            None => None,
        };
        let field = |field: &str, message: String| StudyError::Field {
            file: path.to_path_buf(),
            field: field.into(),
            message,
        };
        let mut needs: Vec<(Metric, String)> = objective::limits(&study.limits)
            .into_iter()
            .filter(|(_, lim)| lim.is_some())
            .map(|(key, _)| (objective::known(key).computed_by, format!("limits.{key}")))
            .collect();
        needs.push((Metric::Inversion, "objective".into()));
        let mut promote_fidelity = Vec::new();
        for (i, p) in study.promote_fidelity_paths(path)?.iter().enumerate() {
            promote_fidelity.push((
                format!("promote[{i}].fidelity"),
                FidelityFile::load(p)?.fidelity,
            ));
        }
        let levels = std::iter::once(("study.fidelity", &fidelity))
            .chain(verify_fidelity.iter().map(|f| ("verify.fidelity", f)))
            .chain(promote_fidelity.iter().map(|(n, f)| (n.as_str(), f)));
        for (level_field, level) in levels {
            for (m, f) in &needs {
                if !level.metrics.contains(m) {
                    return Err(field(
                        f,
                        format!(
                            "needs the {m:?} metric, which fidelity `{}` ({level_field}) does not compute (its metrics: {:?})",
                            level.name, level.metrics
                        ),
                    ));
                }
            }
        }
        let mut vars = Vec::new();
        for (name, (lo, hi)) in VARIABLES {
            if let Some(v) = study.variables.get(name) {
                vars.push(match v.fixed {
                    Some(x) => Variable::fixed(name, lo, hi, x),
                    None => Variable::free(name, v.min.unwrap_or(lo), v.max.unwrap_or(hi)),
                });
            }
        }
        let has = |n: &str| vars.iter().any(|v| v.name == n);
        let mut linear = Vec::new();
        if has("theta0_deg") || has("dtheta_deg") {
            // θ0 + Δθ < 90° (design-file rule), with a variable absent from the study held at the base value.
            let mut coeffs = Vec::new();
            let mut rhs = THETA_SUM_MAX_DEG;
            for n in ["theta0_deg", "dtheta_deg"] {
                if has(n) {
                    coeffs.push((n.to_string(), 1.0));
                } else {
                    rhs -= value_of(&base, n);
                }
            }
            linear.push(LinearConstraint {
                name: "theta0_plus_dtheta_max".into(),
                coeffs,
                rhs,
            });
        }
        let space = DesignSpace::new(vars, linear).map_err(|source| StudyError::Space {
            file: path.to_path_buf(),
            source,
        })?;
        Ok(StudyPlan {
            file: path.to_path_buf(),
            study,
            literature,
            modified,
            base,
            soil,
            fidelity,
            space,
            verify_fidelity,
        })
    }

    /// Variable names in vector order.
    pub fn names(&self) -> Vec<String> {
        self.space.names()
    }

    /// Whether the searched designs are profile-family designs (`study.base = "family"`).
    pub fn is_family(&self) -> bool {
        self.base.profile.kind == ProfileKind::Family
    }

    /// The base design with the variables set to `x` (full-scale units), named `name`.
    pub fn design_at(&self, x: &[f64], name: &str) -> DesignFile {
        let mut d = self.base.clone();
        for (n, v) in self.names().iter().zip(x) {
            set_value(&mut d, n, *v);
        }
        d.design.name = name.into();
        d
    }

    /// The variable values of a design file. With `base = "family"` the design's point in the profile
    /// family (`DesignFile::family_point`), so the literature and modified designs are distinct points and
    /// `design_at(vector_of(d))` draws `d`'s profile; otherwise ellipse semi-axes are the file's, else the
    /// through-C defaults (`value_of`).
    pub fn vector_of(&self, d: &DesignFile) -> Vec<f64> {
        let f;
        let d = if self.is_family() {
            f = d.as_family();
            &f
        } else {
            d
        };
        self.names().iter().map(|n| value_of(d, n)).collect()
    }

    /// Geometric pre-check: the design file's rules hold and the profile and quadrature area exist.
    pub fn precheck(&self, x: &[f64]) -> Result<(), String> {
        let d = self.design_at(x, "candidate");
        d.validate(&self.file).map_err(|e| e.to_string())?;
        let spec = d.surface_spec();
        let area = spec.quadrature_area().map_err(|e| e.to_string())?;
        if !(area.is_finite() && area > 0.0) {
            return Err(format!("surface area {area} m²"));
        }
        Ok(())
    }

    /// The request of a design on a seed's bed.
    pub fn request(&self, design: DesignFile, seed: u64) -> EvalRequest {
        EvalRequest {
            design,
            soil: self.soil.clone(),
            fidelity: self.fidelity.clone(),
            speeds_m_s: self.study.study.speeds_m_s.clone(),
            seed,
            layout: None,
            stress: None,
        }
        .with_tool_plate()
    }

    /// The request of search vector `x` on a seed (design named after the study).
    pub fn request_at(&self, x: &[f64], seed: u64) -> EvalRequest {
        self.request(self.design_at(x, &self.study.study.name), seed)
    }

    /// The study's objective of an evaluation (`crate::objective::objective`).
    pub fn objective(&self, s: &EvalSummary) -> Option<f64> {
        objective::objective(&self.study.objective, s)
    }

    /// The optimizer's outcome of an evaluation (`crate::objective::outcome`).
    pub fn outcome(&self, s: &EvalSummary) -> Outcome {
        objective::outcome(&self.study.objective, &self.study.limits, s)
    }

    /// Penalty weights of the `[limits]`.
    pub fn penalty(&self) -> Penalty {
        objective::penalty(&self.study.limits)
    }

    /// Search settings: the study's budget, the trust-region strategy, `min_gain` = the seed spread,
    /// the `[search]` batch width.
    pub fn settings(&self, budget: usize, spread: f64) -> SearchSettings {
        let mut s = SearchSettings::new(budget, Strategy::NelderMeadTrustRegion, self.penalty());
        s.trust.min_gain = spread;
        s.batch_width = self.study.search.batch_width as usize;
        s
    }

    /// The ε-sweep ladder of draft limits and the budget per level.
    pub fn pareto_ladder(&self) -> Result<(Vec<f64>, usize), StudyError> {
        let p = &self.study.pareto;
        let ladder = match (&p.draft_limits_n, &self.study.limits.draft_total_n) {
            (Some(l), _) => l.clone(),
            (None, Some(lim)) => [0.8, 0.9, 1.0, 1.1, 1.2].iter().map(|f| f * lim.max).collect(),
            (None, None) => {
                return Err(StudyError::Field {
                    file: self.file.clone(),
                    field: "pareto.draft_limits_n".into(),
                    message: "omitted and no limits.draft_total_n to derive it from: list the draft limits [N]"
                        .into(),
                })
            }
        };
        let per = p
            .evaluations_per_level
            .map(|n| n as usize)
            .unwrap_or_else(|| (self.study.study.max_evaluations as usize / ladder.len()).max(3));
        Ok((ladder, per))
    }
}
