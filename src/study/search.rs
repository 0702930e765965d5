//! Study → optimizer glue (DESIGN.md §8–9): maps a study file's variables onto design-file fields, builds
//! the design space, the geometric pre-check and the anchors, turns ploughing evaluations into the
//! optimizer's [`Outcome`] (objective = inversion index combined over furrows, then speeds; constraints =
//! the study's `[limits]`), caches every evaluation under the hash of its full [`EvalRequest`], and runs
//! the whole `mbopt search` / `mbopt pareto` sequence. No printing here; progress goes to a callback.
//!
//! Sequence of a search: (1) both anchors (the literature and modified design files) on the study seed and
//! on every spread seed; the pooled sample standard deviation of the objective over those seeds is the seed
//! spread σ, reported beside every improvement and used as the trust-region `min_gain` (no step is taken on
//! a gain the packing alone can produce); (2) the optimizer (`crate::optimize::search`) with every design
//! on the study seed's bed (common random numbers); (3) the best design re-evaluated on the spread seeds,
//! so best, literature and modified are compared on fresh beds.
//!
//! Anchors in variable space: both published designs share Table 1's γ0, θ0, Δθ, q and Δh; the literature
//! anchor takes the modified profile's tip-ellipse semi-axes from their through-C defaults
//! ([`default_semi_axes`]), which is what the modified design file itself uses, so with the default files
//! the two anchors are the same point of the search space. The optimizer then gets that point once; the
//! literature design is still evaluated as itself (its own profile) as a reference.

use super::cache::{cache_key, Cache, CacheError};
use super::evaluation::{cached_evaluation, run_evaluation, EvalRequest, EvalResult};
use crate::config::design::DesignFile;
use crate::config::fidelity::{FidelityFile, FidelitySection, Metric};
use crate::config::soil::SoilFile;
use crate::config::study::{Combine, Furrow, StudyFile, VARIABLES};
use crate::config::ConfigError;
use crate::geometry::modified::default_semi_axes;
use crate::geometry::profile::ProfileKind;
use crate::optimize::{
    ConstraintValue, DesignSpace, EvalError, Evaluator, History, LinearConstraint, Outcome,
    Penalty, SearchSettings, SpaceError, Strategy, Variable,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;
use thiserror::Error;

/// Constraint names reported in outcomes (study `[limits]` keys).
pub const DRAFT: &str = "draft_total_n";
pub const WEAR: &str = "wear_total_mm";
pub const STRESS: &str = "stress_max_mpa";

/// Largest θ0 + Δθ the search may propose [deg] (design files require θ0 + Δθ < 90°).
pub const THETA_SUM_MAX_DEG: f64 = 89.0;

/// Cost of a failed or unconstructible design: the inversion index is at most 4 (four mass fractions,
/// DESIGN.md §5), and a working design violating a limit by 100 % at the largest allowed weight (1e6)
/// costs 1e6, so 1e7 exceeds the cost of any working design the study can describe.
pub const FAILURE_COST: f64 = 1e7;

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

/// Metrics of one speed, reduced to what the study needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedMetrics {
    pub speed_m_s: f64,
    /// Inversion index of the left furrow [-].
    pub inversion_left: f64,
    /// Inversion index of the centre furrow [-].
    pub inversion_centre: f64,
    /// Σ |mean draft| of the three bottoms [N].
    pub draft_total_n: f64,
    /// Σ Archard wear depth of the three bottoms [mm].
    pub wear_total_mm: f64,
    /// Largest design-peak von Mises stress of the three bottoms [MPa] (`None`: stress not computed).
    pub stress_max_mpa: Option<f64>,
}

/// One evaluation as the study caches it (the result for one [`EvalRequest`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalSummary {
    pub mbopt_version: String,
    /// SHA-256 of the canonical request.
    pub request_key: String,
    pub backend: String,
    pub fidelity: String,
    pub seed: u64,
    pub particles: usize,
    pub speeds: Vec<SpeedMetrics>,
    /// Why the evaluation failed (then `speeds` is empty); failures are penalized, not retried.
    pub failure: Option<String>,
    pub wall_s: f64,
}

/// Reduces a full evaluation result to the study's metrics.
pub fn summarize(r: &EvalResult, backend: &str) -> EvalSummary {
    EvalSummary {
        mbopt_version: r.mbopt_version.clone(),
        request_key: r.request_key.clone(),
        backend: backend.into(),
        fidelity: r.fidelity.clone(),
        seed: r.seed,
        particles: r.particles,
        speeds: r
            .speeds
            .iter()
            .map(|s| SpeedMetrics {
                speed_m_s: s.speed_m_s,
                inversion_left: s.metrics.inversion.left.index,
                inversion_centre: s.metrics.inversion.centre.index,
                draft_total_n: s.metrics.draft_total_n,
                wear_total_mm: s.metrics.wear_total_mm,
                stress_max_mpa: s
                    .stress
                    .iter()
                    .map(|b| {
                        b.design_peak_mpa
                            .unwrap_or(b.summary.peak.von_mises_pa * 1e-6)
                    })
                    .reduce(f64::max),
            })
            .collect(),
        failure: None,
        wall_s: r.wall_s,
    }
}

/// A summary with a non-finite metric is a failed evaluation (a broken simulation, and JSON has no form
/// for it, so it could not be cached and read back).
fn finite(s: EvalSummary) -> anyhow::Result<EvalSummary> {
    for m in &s.speeds {
        let vals = [
            ("inversion_left", m.inversion_left),
            ("inversion_centre", m.inversion_centre),
            ("draft_total_n", m.draft_total_n),
            ("wear_total_mm", m.wear_total_mm),
            ("stress_max_mpa", m.stress_max_mpa.unwrap_or(0.0)),
            ("wall_s", s.wall_s),
        ];
        if let Some((n, v)) = vals.iter().find(|(_, v)| !v.is_finite()) {
            anyhow::bail!("{n} at {} m/s is {v}", m.speed_m_s);
        }
    }
    Ok(s)
}

/// What computes an evaluation.
pub trait Backend: Sync {
    /// Name recorded in every summary (part of nothing else: the request is the key).
    fn name(&self) -> &str;
    /// Runs one request. `Err` is a failed evaluation (penalized and cached).
    fn run(&self, req: &EvalRequest) -> anyhow::Result<EvalSummary>;
}

/// The real ploughing evaluation (`study::evaluation::run_evaluation`) with an on-disk bed cache and,
/// when `eval_dir` is set, the per-speed evaluation cache shared with `mbopt reproduce` and `mbopt
/// fidelity` (`study::evaluation::cached_evaluation`), so runs those commands already made are reused.
pub struct DemBackend {
    pub bed_dir: PathBuf,
    pub eval_dir: Option<PathBuf>,
}

impl Backend for DemBackend {
    fn name(&self) -> &str {
        "dem"
    }
    fn run(&self, req: &EvalRequest) -> anyhow::Result<EvalSummary> {
        let r = match &self.eval_dir {
            Some(dir) => cached_evaluation(req, dir, Some(&self.bed_dir), &mut |_, _| {})?.0,
            None => run_evaluation(req, Some(&self.bed_dir), &mut |_, _| {})?.0,
        };
        Ok(summarize(&r, self.name()))
    }
}

/// Analytic stand-in for the DEM, for tests of the command-line plumbing only (kill/resume, outputs):
/// smooth functions of the design values with a seed-dependent offset, optionally slowed down. Never a
/// physics result; its summaries say `backend = "synthetic"`.
pub struct SyntheticBackend {
    pub delay: Duration,
}

impl Backend for SyntheticBackend {
    fn name(&self) -> &str {
        "synthetic"
    }
    fn run(&self, req: &EvalRequest) -> anyhow::Result<EvalSummary> {
        std::thread::sleep(self.delay);
        let d = &req.design.design;
        let p = &req.design.profile;
        let (sx, sz) = default_semi_axes(d.a_mm, d.b_mm, d.dh_mm);
        let ex = p.ellipse_x_mm.unwrap_or(sx);
        let ez = p.ellipse_z_mm.unwrap_or(sz);
        let lit = (p.kind == ProfileKind::Literature) as u8 as f64;
        // Seed offset in [−0.01, 0.01]: a stand-in for the packing noise.
        let noise = ((req.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 11) as f64
            / (1u64 << 53) as f64
            - 0.5)
            * 0.02;
        let base = 1.6
            - ((d.gamma0_deg - 34.0) / 12.0).powi(2)
            - ((d.theta0_deg - 46.0) / 10.0).powi(2)
            - ((d.dtheta_deg - 22.0) / 15.0).powi(2)
            - ((d.q_mm - 270.0) / 150.0).powi(2)
            - (d.dh_mm / 40.0).powi(2)
            - ((ex - 230.0) / 200.0).powi(2)
            - ((ez - 160.0) / 150.0).powi(2)
            - 0.1 * lit
            + noise;
        let speeds = req
            .speeds_m_s
            .iter()
            .map(|&v| SpeedMetrics {
                speed_m_s: v,
                inversion_left: base,
                inversion_centre: base - 0.05,
                draft_total_n: (200.0 + 4.0 * (d.gamma0_deg - 30.0) + 2.0 * (d.dtheta_deg - 17.0))
                    * (0.8 + 0.2 * v),
                wear_total_mm: 1e-3 * (1.0 + 0.02 * (d.gamma0_deg - 30.0)),
                stress_max_mpa: Some(60.0 + 0.1 * (d.q_mm - 250.0)),
            })
            .collect();
        Ok(EvalSummary {
            mbopt_version: env!("CARGO_PKG_VERSION").into(),
            request_key: cache_key(req)?.0,
            backend: self.name().into(),
            fidelity: req.fidelity.name.clone(),
            seed: req.seed,
            particles: 0,
            speeds,
            failure: None,
            wall_s: self.delay.as_secs_f64(),
        })
    }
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

fn value_of(d: &DesignFile, name: &str) -> f64 {
    let (sx, sz) = default_semi_axes(d.design.a_mm, d.design.b_mm, d.design.dh_mm);
    match name {
        "gamma0_deg" => d.design.gamma0_deg,
        "theta0_deg" => d.design.theta0_deg,
        "dtheta_deg" => d.design.dtheta_deg,
        "q_mm" => d.design.q_mm,
        "dh_mm" => d.design.dh_mm,
        "ellipse_x_mm" => d.profile.ellipse_x_mm.unwrap_or(sx),
        "ellipse_z_mm" => d.profile.ellipse_z_mm.unwrap_or(sz),
        _ => f64::NAN,
    }
}

fn set_value(d: &mut DesignFile, name: &str, v: f64) {
    match name {
        "gamma0_deg" => d.design.gamma0_deg = v,
        "theta0_deg" => d.design.theta0_deg = v,
        "dtheta_deg" => d.design.dtheta_deg = v,
        "q_mm" => d.design.q_mm = v,
        "dh_mm" => d.design.dh_mm = v,
        "ellipse_x_mm" => d.profile.ellipse_x_mm = Some(v),
        "ellipse_z_mm" => d.profile.ellipse_z_mm = Some(v),
        _ => {}
    }
}

fn combine(c: Combine, v: &[f64]) -> f64 {
    match c {
        Combine::Mean => v.iter().sum::<f64>() / v.len() as f64,
        Combine::Min => v.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

pub use super::stats::sample_std;

/// Pooled standard deviation of several groups: √(Σ (nᵢ − 1) sᵢ² / Σ (nᵢ − 1)).
pub fn pooled_std(groups: &[Vec<f64>]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for g in groups.iter().filter(|g| g.len() >= 2) {
        num += (g.len() - 1) as f64 * sample_std(g).powi(2);
        den += (g.len() - 1) as f64;
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        0.0
    }
}

impl StudyPlan {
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
        let base = if s.base == "modified" {
            modified.clone()
        } else {
            literature.clone()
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
        let needs = [
            (
                study.limits.stress_max_mpa.is_some(),
                Metric::Stress,
                "limits.stress_max_mpa",
            ),
            (
                study.limits.draft_total_n.is_some(),
                Metric::Forces,
                "limits.draft_total_n",
            ),
            (
                study.limits.wear_total_mm.is_some(),
                Metric::Wear,
                "limits.wear_total_mm",
            ),
            (true, Metric::Inversion, "objective"),
        ];
        let levels = std::iter::once(("study.fidelity", &fidelity))
            .chain(verify_fidelity.iter().map(|f| ("verify.fidelity", f)));
        for (level_field, level) in levels {
            for (want, m, f) in needs {
                if want && !level.metrics.contains(&m) {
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

    /// The base design with the variables set to `x` (full-scale units), named `name`.
    pub fn design_at(&self, x: &[f64], name: &str) -> DesignFile {
        let mut d = self.base.clone();
        for (n, v) in self.names().iter().zip(x) {
            set_value(&mut d, n, *v);
        }
        d.design.name = name.into();
        d
    }

    /// The variable values of a design file (ellipse semi-axes: the file's, else the through-C defaults).
    pub fn vector_of(&self, d: &DesignFile) -> Vec<f64> {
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
    }

    /// The request of search vector `x` on a seed (design named after the study).
    pub fn request_at(&self, x: &[f64], seed: u64) -> EvalRequest {
        self.request(self.design_at(x, &self.study.study.name), seed)
    }

    /// Objective: inversion index of the study's furrows, combined over furrows, then over speeds.
    pub fn objective(&self, s: &EvalSummary) -> Option<f64> {
        let o = &self.study.objective;
        let per_speed: Vec<f64> = s
            .speeds
            .iter()
            .map(|m| {
                let v: Vec<f64> = o
                    .furrows
                    .iter()
                    .map(|f| match f {
                        Furrow::Left => m.inversion_left,
                        Furrow::Centre => m.inversion_centre,
                    })
                    .collect();
                combine(o.combine_furrows, &v)
            })
            .collect();
        (!per_speed.is_empty()).then(|| combine(o.combine_speeds, &per_speed))
    }

    /// The optimizer's outcome: objective and the `[limits]` constraints — total draft at the fastest
    /// speed, the largest total wear over speeds, the largest design-peak stress over speeds.
    pub fn outcome(&self, s: &EvalSummary) -> Outcome {
        if let Some(reason) = &s.failure {
            return Outcome::Failed {
                reason: reason.clone(),
            };
        }
        let Some(objective) = self.objective(s) else {
            return Outcome::Failed {
                reason: "no speed evaluated".into(),
            };
        };
        let l = &self.study.limits;
        let fastest = s
            .speeds
            .iter()
            .max_by(|a, b| a.speed_m_s.total_cmp(&b.speed_m_s))
            .expect("objective exists, so speeds are not empty");
        let mut constraints = Vec::new();
        if let Some(lim) = &l.draft_total_n {
            constraints.push(ConstraintValue {
                name: DRAFT.into(),
                value: fastest.draft_total_n,
                limit: lim.max,
            });
        }
        if let Some(lim) = &l.wear_total_mm {
            constraints.push(ConstraintValue {
                name: WEAR.into(),
                value: s
                    .speeds
                    .iter()
                    .map(|m| m.wear_total_mm)
                    .fold(f64::NEG_INFINITY, f64::max),
                limit: lim.max,
            });
        }
        if let Some(lim) = &l.stress_max_mpa {
            let v = s
                .speeds
                .iter()
                .map(|m| m.stress_max_mpa.unwrap_or(f64::NAN))
                .fold(f64::NEG_INFINITY, f64::max);
            constraints.push(ConstraintValue {
                name: STRESS.into(),
                value: v,
                limit: lim.max,
            });
        }
        Outcome::Evaluated {
            objective,
            constraints,
        }
    }

    /// Penalty weights of the `[limits]`.
    pub fn penalty(&self) -> Penalty {
        let l = &self.study.limits;
        let mut p = Penalty {
            default_weight: 0.0,
            weights: Default::default(),
            failure_cost: FAILURE_COST,
        };
        for (n, lim) in [
            (DRAFT, &l.draft_total_n),
            (WEAR, &l.wear_total_mm),
            (STRESS, &l.stress_max_mpa),
        ] {
            if let Some(lim) = lim {
                p.weights.insert(n.into(), lim.weight);
            }
        }
        p
    }

    /// Search settings: the study's budget, the trust-region strategy, `min_gain` = the seed spread.
    pub fn settings(&self, budget: usize, spread: f64) -> SearchSettings {
        let mut s = SearchSettings::new(budget, Strategy::NelderMeadTrustRegion, self.penalty());
        s.trust.min_gain = spread;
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

/// Progress of a study: evaluations done (computed or read from the cache) and the best feasible objective.
#[derive(Clone, Debug, Default)]
pub struct ProgressState {
    pub done: usize,
    pub computed: usize,
    pub cached: usize,
    pub best: Option<f64>,
}

/// The study's [`Evaluator`]: every request is answered from the cache at `<output_dir>/cache/` (key =
/// SHA-256 of the canonical full [`EvalRequest`]) or computed by the backend and stored at once (atomic
/// write), then read back through its JSON text so that computing and resuming see identical numbers.
/// Batches run `parallel` at a time on the rayon pool, results in input order.
pub struct StudyEvaluator<'a> {
    pub plan: &'a StudyPlan,
    backend: &'a dyn Backend,
    cache: Cache,
    /// Bed seed of the designs evaluated through [`Evaluator::evaluate`].
    pub seed: u64,
    parallel: usize,
    state: Mutex<ProgressState>,
    computed: AtomicUsize,
    on_progress: &'a (dyn Fn(&ProgressState) + Sync),
}

impl<'a> StudyEvaluator<'a> {
    pub fn new(
        plan: &'a StudyPlan,
        backend: &'a dyn Backend,
        cache_dir: &Path,
        on_progress: &'a (dyn Fn(&ProgressState) + Sync),
    ) -> Result<Self, StudyError> {
        Ok(Self {
            plan,
            backend,
            cache: Cache::open(cache_dir)?,
            seed: plan.study.study.seed,
            parallel: plan.study.study.parallel_evaluations.max(1) as usize,
            state: Mutex::new(ProgressState::default()),
            computed: AtomicUsize::new(0),
            on_progress,
        })
    }

    /// Evaluations computed by the backend (not read from the cache) so far.
    pub fn computed(&self) -> usize {
        self.computed.load(Ordering::SeqCst)
    }

    /// Progress so far.
    pub fn state(&self) -> ProgressState {
        self.state.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// The cached or freshly computed summary of one request.
    pub fn summary(&self, req: &EvalRequest) -> Result<EvalSummary, EvalError> {
        let err = |e: CacheError| EvalError::Cache {
            path: self.cache.dir().display().to_string(),
            reason: e.to_string(),
        };
        let hit = match self.cache.get::<_, EvalSummary>(req) {
            Ok(s) => s,
            Err(CacheError::Corrupt { .. }) => None, // recomputed and replaced
            Err(e) => return Err(err(e)),
        };
        let (s, was_cached) = match hit {
            Some(s) => (s, true),
            None => {
                let s = match self.backend.run(req).and_then(finite) {
                    Ok(s) => s,
                    Err(e) => EvalSummary {
                        mbopt_version: env!("CARGO_PKG_VERSION").into(),
                        request_key: cache_key(req).map_err(err)?.0,
                        backend: self.backend.name().into(),
                        fidelity: req.fidelity.name.clone(),
                        seed: req.seed,
                        particles: 0,
                        speeds: vec![],
                        failure: Some(format!("{e:#}")),
                        wall_s: 0.0,
                    },
                };
                self.cache.put(req, &s).map_err(err)?;
                self.computed.fetch_add(1, Ordering::SeqCst);
                let back = self.cache.get::<_, EvalSummary>(req).map_err(err)?;
                (
                    back.ok_or_else(|| err(CacheError::Serialise("entry vanished".into())))?,
                    false,
                )
            }
        };
        if let Ok(mut st) = self.state.lock() {
            st.done += 1;
            if was_cached {
                st.cached += 1;
            } else {
                st.computed += 1;
            }
            if req.seed == self.seed && req.fidelity == self.plan.fidelity {
                let o = self.plan.outcome(&s);
                if o.is_feasible() {
                    let f = o.objective().unwrap_or(f64::NEG_INFINITY);
                    st.best = Some(st.best.map_or(f, |b| b.max(f)));
                }
            }
            (self.on_progress)(&st);
        }
        Ok(s)
    }

    /// Summaries of many requests, `parallel` at a time, in input order.
    pub fn summaries(&self, reqs: &[EvalRequest]) -> Vec<Result<EvalSummary, EvalError>> {
        let mut out = Vec::with_capacity(reqs.len());
        for chunk in reqs.chunks(self.parallel) {
            let r: Vec<_> = chunk.par_iter().map(|q| self.summary(q)).collect();
            out.extend(r);
        }
        out
    }
}

impl Evaluator for StudyEvaluator<'_> {
    fn fingerprint(&self) -> serde_json::Value {
        serde_json::json!({
            "base": self.plan.base,
            "soil": self.plan.soil,
            "fidelity": self.plan.fidelity,
            "speeds_m_s": self.plan.study.study.speeds_m_s,
            "seed": self.seed,
            "version": env!("CARGO_PKG_VERSION"),
        })
    }

    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        let s = self.summary(&self.plan.request_at(x, self.seed))?;
        Ok(self.plan.outcome(&s))
    }

    fn evaluate_batch(&self, xs: &[Vec<f64>]) -> Vec<Result<Outcome, EvalError>> {
        let reqs: Vec<EvalRequest> = xs
            .iter()
            .map(|x| self.plan.request_at(x, self.seed))
            .collect();
        self.summaries(&reqs)
            .into_iter()
            .map(|r| r.map(|s| self.plan.outcome(&s)))
            .collect()
    }
}

/// One evaluated design of a study report (a row of `evaluations.csv`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvaluationRow {
    /// Running number within the report.
    pub n: usize,
    /// `reference` (an anchor design file as itself), `search` (an optimizer proposal), `final` (the best
    /// design on a fresh seed), `sweep` (ε-constraint level).
    pub role: String,
    /// Design label (`literature`, `modified`, `best`, or the proposer of a search record).
    pub label: String,
    pub stage: usize,
    pub seed: u64,
    /// Variable values (study order).
    pub x: Vec<f64>,
    /// Whether it reached the evaluator (false: rejected by the geometric pre-check).
    pub evaluated: bool,
    pub objective: Option<f64>,
    pub feasible: bool,
    pub summary: Option<EvalSummary>,
    pub failure: Option<String>,
}

/// Anchor reference evaluations: objective per seed (study seed first, then the spread seeds).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AnchorStats {
    pub name: String,
    pub x: Vec<f64>,
    pub seeds: Vec<u64>,
    pub objective: Vec<Option<f64>>,
    /// Outcome on the study seed.
    pub outcome: Outcome,
    /// Mean and sample std of the objective over the fresh (spread) seeds.
    pub fresh_mean: f64,
    pub fresh_std: f64,
}

/// A new best feasible design during the search, with the seed spread to judge it by.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Improvement {
    /// Search evaluation number (1-based, in proposal order).
    pub evaluation: usize,
    pub objective: f64,
    /// Gain over the best modified-anchor objective on the study seed.
    pub gain_over_modified: f64,
    pub seed_spread: f64,
}

/// Radius, in scaled units (each variable's range = 1), of the neighbourhood of the best design whose
/// study-seed objectives measure the local scatter (`SearchReport::local_scatter`).
pub const LOCAL_RADIUS: f64 = 0.05;

/// Sample spread of the study-seed objective over the evaluated designs within [`LOCAL_RADIUS`] of the
/// best one (itself included; `None` below three). On one bed a sub-degree change of the surface still
/// changes the particle trajectories, so this design-to-design scatter can exceed the seed spread at
/// the anchors: a gain smaller than it is noise, common random numbers or not.
pub fn local_scatter(history: &History, best: usize) -> Option<crate::study::stats::Stat> {
    let b = &history.records[best];
    let v: Vec<f64> = history
        .records
        .iter()
        .filter(|r| r.evaluated && r.stage == b.stage)
        .filter(|r| {
            r.u.iter()
                .zip(&b.u)
                .map(|(p, q)| (p - q).powi(2))
                .sum::<f64>()
                .sqrt()
                <= LOCAL_RADIUS
        })
        .filter_map(|r| r.outcome.objective())
        .collect();
    if v.len() < 3 {
        return None;
    }
    crate::study::stats::Stat::of(&v)
}

/// One design of the verification: per verification seed, its objective and whether it met the limits.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VerifiedDesign {
    pub name: String,
    pub objective: Vec<Option<f64>>,
    pub feasible: Vec<bool>,
    pub draft_total_n: Vec<Option<f64>>,
}

/// The best design and both anchors re-evaluated at the `[verify]` fidelity, paired by seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Verification {
    pub fidelity: FidelitySection,
    pub seeds: Vec<u64>,
    /// Best, literature, modified.
    pub designs: Vec<VerifiedDesign>,
    /// Paired (same bed) differences of the objective over the seeds.
    pub best_minus_modified: Option<crate::study::stats::Stat>,
    pub best_minus_literature: Option<crate::study::stats::Stat>,
    pub modified_minus_literature: Option<crate::study::stats::Stat>,
}

/// Everything `mbopt search` reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SearchReport {
    pub mbopt_version: String,
    pub study_file: String,
    pub study: StudyFile,
    pub fidelity: FidelitySection,
    pub variables: Vec<String>,
    pub backend: String,
    /// Pooled sample std of the objective over the anchors' seeds (study seed + spread seeds).
    pub seed_spread: f64,
    pub literature: AnchorStats,
    pub modified: AnchorStats,
    pub result: crate::optimize::SearchResult,
    pub best_x: Option<Vec<f64>>,
    pub best_outcome: Option<Outcome>,
    /// Best design on the spread seeds: objective per seed, mean, sample std.
    pub best_fresh: Vec<Option<f64>>,
    pub best_fresh_mean: f64,
    pub best_fresh_std: f64,
    /// Best − modified on fresh seeds, and whether that exceeds the seed spread while feasible.
    pub gain_fresh_over_modified: f64,
    pub beats_modified_by_more_than_spread: bool,
    /// Best − modified paired by fresh seed (the same bed under both designs: common random numbers), with
    /// whether it differs from zero at 95 % confidence (Student's t; needs two fresh seeds or more).
    #[serde(default)]
    pub paired_gain_fresh: Option<crate::study::stats::Stat>,
    /// `[verify]`: best and both anchors at the finer fidelity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verification: Option<Verification>,
    /// Study-seed objective scatter around the best design ([`local_scatter`]).
    #[serde(default)]
    pub local_scatter: Option<crate::study::stats::Stat>,
    pub improvements: Vec<Improvement>,
    /// Best feasible objective after each search evaluation.
    pub convergence: Vec<(usize, f64)>,
    pub history: History,
    pub rows: Vec<EvaluationRow>,
    /// Evaluations computed in this run / read from the cache.
    pub computed: usize,
    pub from_cache: usize,
    pub wall_s: f64,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn stop(e: EvalError) -> anyhow::Error {
    anyhow::anyhow!("{e}; rerun the same command to resume from the cache")
}

/// Reference anchors: (name, design file as evaluated, vector). The anchor of the base profile kind is
/// the base with its vector applied (so its request is the one the optimizer sends); the other is its
/// design file as itself.
pub fn anchors(plan: &StudyPlan) -> Vec<(String, DesignFile, Vec<f64>)> {
    let base_kind = plan.base.profile.kind;
    [
        ("literature", &plan.literature),
        ("modified", &plan.modified),
    ]
    .into_iter()
    .map(|(n, d)| {
        let x = plan.vector_of(d);
        let file = if d.profile.kind == base_kind {
            plan.design_at(&x, &plan.study.study.name)
        } else {
            d.clone()
        };
        (n.to_string(), file, x)
    })
    .collect()
}

/// Evaluates both anchors on the study seed and the spread seeds.
pub fn anchor_stats(ev: &StudyEvaluator) -> anyhow::Result<(Vec<AnchorStats>, Vec<EvaluationRow>)> {
    let plan = ev.plan;
    let st = &plan.study.study;
    let mut seeds = vec![st.seed];
    seeds.extend(st.spread_seeds.iter().copied());
    let an = anchors(plan);
    let reqs: Vec<EvalRequest> = an
        .iter()
        .flat_map(|(_, d, _)| seeds.iter().map(|&s| plan.request(d.clone(), s)))
        .collect();
    let res = ev.summaries(&reqs);
    let mut stats = Vec::new();
    let mut rows = Vec::new();
    let mut it = res.into_iter();
    for (name, _, x) in an {
        let mut obj = Vec::new();
        let mut outcome = None;
        for &seed in &seeds {
            let s = it.next().expect("one result per request").map_err(stop)?;
            let o = plan.outcome(&s);
            if seed == st.seed && outcome.is_none() {
                outcome = Some(o.clone());
            }
            obj.push(o.objective());
            rows.push(EvaluationRow {
                n: 0,
                role: "reference".into(),
                label: name.clone(),
                stage: 0,
                seed,
                x: x.clone(),
                evaluated: true,
                objective: o.objective(),
                feasible: o.is_feasible(),
                failure: s.failure.clone(),
                summary: Some(s),
            });
        }
        let fresh: Vec<f64> = obj[1..].iter().flatten().copied().collect();
        stats.push(AnchorStats {
            name,
            x,
            seeds: seeds.clone(),
            objective: obj,
            outcome: outcome.expect("study seed evaluated"),
            fresh_mean: mean(&fresh),
            fresh_std: sample_std(&fresh),
        });
    }
    Ok((stats, rows))
}

/// Rows for the records of a history (cached summaries looked up again: cache hits, no recomputation).
pub fn history_rows(
    ev: &StudyEvaluator,
    history: &History,
    role: &str,
) -> anyhow::Result<Vec<EvaluationRow>> {
    let mut rows = Vec::new();
    for r in &history.records {
        let summary = if r.evaluated {
            let req = ev.plan.request_at(&r.x, ev.seed);
            ev.cache.get::<_, EvalSummary>(&req).ok().flatten()
        } else {
            None
        };
        rows.push(EvaluationRow {
            n: 0,
            role: role.into(),
            label: format!("{:?}", r.proposer).to_lowercase(),
            stage: r.stage,
            seed: ev.seed,
            x: r.x.clone(),
            evaluated: r.evaluated,
            objective: r.outcome.objective(),
            feasible: r.outcome.is_feasible(),
            failure: match &r.outcome {
                Outcome::Failed { reason } => Some(reason.clone()),
                _ => None,
            },
            summary,
        });
    }
    Ok(rows)
}

/// Runs the whole search of a plan (see the module doc).
pub fn run_search(ev: &StudyEvaluator) -> anyhow::Result<SearchReport> {
    let t0 = std::time::Instant::now();
    let plan = ev.plan;
    let st = &plan.study.study;
    let (stats, mut rows) = anchor_stats(ev)?;
    let groups: Vec<Vec<f64>> = stats
        .iter()
        .map(|a| a.objective.iter().flatten().copied().collect())
        .collect();
    let spread = pooled_std(&groups);
    let settings = plan.settings(st.max_evaluations as usize, spread);
    // Anchor vectors, base kind first, bit-identical duplicates once.
    let mut anchor_x: Vec<Vec<f64>> = Vec::new();
    let base_first = if st.base == "modified" {
        [1, 0]
    } else {
        [0, 1]
    };
    for i in base_first {
        let x = &stats[i].x;
        if !anchor_x
            .iter()
            .any(|y| y.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits()))
        {
            anchor_x.push(x.clone());
        }
    }
    let precheck = |x: &[f64]| plan.precheck(x);
    let problem = crate::optimize::SearchProblem {
        space: &plan.space,
        evaluator: ev,
        precheck: &precheck,
        anchors: anchor_x,
    };
    let mut history = History::default();
    let result = crate::optimize::search_into(&problem, &settings, &mut history, 0)
        .map_err(|e| anyhow::anyhow!("{e}; rerun the same command to resume from the cache"))?;
    let modified_f = stats[1].outcome.objective().unwrap_or(f64::NEG_INFINITY);
    let mut convergence = Vec::new();
    let mut improvements = Vec::new();
    let mut best: Option<f64> = None;
    let mut k = 0;
    for r in history.records.iter().filter(|r| r.evaluated) {
        k += 1;
        if r.outcome.is_feasible() {
            let f = r.outcome.objective().unwrap_or(f64::NEG_INFINITY);
            if best.is_none_or(|b| f > b) {
                best = Some(f);
                improvements.push(Improvement {
                    evaluation: k,
                    objective: f,
                    gain_over_modified: f - modified_f,
                    seed_spread: spread,
                });
            }
        }
        if let Some(b) = best {
            convergence.push((k, b));
        }
    }
    rows.extend(history_rows(ev, &history, "search")?);
    let best_x = result.best.map(|i| history.records[i].x.clone());
    let best_outcome = result.best.map(|i| history.records[i].outcome.clone());
    let local_scatter = result.best.and_then(|i| local_scatter(&history, i));
    let mut best_fresh = Vec::new();
    if let Some(x) = &best_x {
        let reqs: Vec<EvalRequest> = st
            .spread_seeds
            .iter()
            .map(|&s| plan.request_at(x, s))
            .collect();
        for (s, r) in st.spread_seeds.iter().zip(ev.summaries(&reqs)) {
            let sum = r.map_err(stop)?;
            let o = plan.outcome(&sum);
            best_fresh.push(o.objective());
            rows.push(EvaluationRow {
                n: 0,
                role: "final".into(),
                label: "best".into(),
                stage: 0,
                seed: *s,
                x: x.clone(),
                evaluated: true,
                objective: o.objective(),
                feasible: o.is_feasible(),
                failure: sum.failure.clone(),
                summary: Some(sum),
            });
        }
    }
    let fresh: Vec<f64> = best_fresh.iter().flatten().copied().collect();
    let best_fresh_mean = mean(&fresh);
    let gain = best_fresh_mean - stats[1].fresh_mean;
    // stats[1].objective: study seed first, then the spread seeds, aligned with `best_fresh`.
    let paired_gain_fresh =
        crate::study::stats::Stat::paired(&best_fresh, stats[1].objective.get(1..).unwrap_or(&[]));
    let verification = match (&plan.verify_fidelity, &plan.study.verify, &best_x) {
        (Some(fidelity), Some(v), Some(x)) => Some(verify(ev, fidelity, &v.seeds, x, &mut rows)?),
        _ => None,
    };
    for (i, r) in rows.iter_mut().enumerate() {
        r.n = i + 1;
    }
    let state = ev.state();
    let mut stats = stats.into_iter();
    let literature = stats.next().expect("two anchors");
    let modified = stats.next().expect("two anchors");
    Ok(SearchReport {
        mbopt_version: env!("CARGO_PKG_VERSION").into(),
        study_file: plan.file.display().to_string(),
        study: plan.study.clone(),
        fidelity: plan.fidelity.clone(),
        variables: plan.names(),
        backend: ev.backend.name().into(),
        seed_spread: spread,
        literature,
        modified,
        beats_modified_by_more_than_spread: result.best_feasible && gain > spread,
        gain_fresh_over_modified: gain,
        paired_gain_fresh,
        verification,
        local_scatter,
        best_fresh_std: sample_std(&fresh),
        best_fresh_mean,
        best_fresh,
        best_x,
        best_outcome,
        result,
        improvements,
        convergence,
        history,
        rows,
        computed: state.computed,
        from_cache: state.cached,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The `[verify]` step: the best design (`x`) and the two published designs as their files (so their
/// runs are the ones `mbopt fidelity` makes, shared through `--eval-cache`) on each verification seed at
/// the verification fidelity; rows appended to `rows` with role "verify".
fn verify(
    ev: &StudyEvaluator,
    fidelity: &FidelitySection,
    seeds: &[u64],
    x: &[f64],
    rows: &mut Vec<EvaluationRow>,
) -> anyhow::Result<Verification> {
    let plan = ev.plan;
    let designs = [
        ("best", plan.design_at(x, &plan.study.study.name)),
        ("literature", plan.literature.clone()),
        ("modified", plan.modified.clone()),
    ];
    let mut reqs = Vec::new();
    for &seed in seeds {
        for (_, d) in &designs {
            let mut r = plan.request(d.clone(), seed);
            r.fidelity = fidelity.clone();
            reqs.push(r);
        }
    }
    let mut out: Vec<VerifiedDesign> = designs
        .iter()
        .map(|(n, _)| VerifiedDesign {
            name: n.to_string(),
            objective: vec![],
            feasible: vec![],
            draft_total_n: vec![],
        })
        .collect();
    for (k, r) in ev.summaries(&reqs).into_iter().enumerate() {
        let sum = r.map_err(stop)?;
        let (seed, i) = (seeds[k / designs.len()], k % designs.len());
        let o = plan.outcome(&sum);
        let d = &mut out[i];
        d.objective.push(o.objective());
        d.feasible.push(o.is_feasible());
        d.draft_total_n.push(o.constraint(DRAFT).map(|c| c.value));
        rows.push(EvaluationRow {
            n: 0,
            role: "verify".into(),
            label: designs[i].0.into(),
            stage: 0,
            seed,
            x: plan.vector_of(&designs[i].1),
            evaluated: true,
            objective: o.objective(),
            feasible: o.is_feasible(),
            failure: sum.failure.clone(),
            summary: Some(sum),
        });
    }
    let diff = |a: usize, b: usize| {
        crate::study::stats::Stat::paired(&out[a].objective, &out[b].objective)
    };
    Ok(Verification {
        fidelity: fidelity.clone(),
        seeds: seeds.to_vec(),
        best_minus_modified: diff(0, 2),
        best_minus_literature: diff(0, 1),
        modified_minus_literature: diff(2, 1),
        designs: out,
    })
}

/// What `mbopt pareto` reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ParetoReport {
    pub mbopt_version: String,
    pub study_file: String,
    pub backend: String,
    pub seed: u64,
    pub variables: Vec<String>,
    pub levels: Vec<crate::optimize::SweepLevel>,
    /// Non-dominated (draft ↓, inversion ↑) records of the sweep, other limits met: (draft N, objective, x).
    pub front: Vec<(f64, f64, Vec<f64>)>,
    pub anchors: Vec<(String, Option<f64>, Option<f64>)>,
    pub history: History,
    pub rows: Vec<EvaluationRow>,
    pub computed: usize,
    pub from_cache: usize,
    pub wall_s: f64,
}

/// ε-constraint sweep over the study's ladder of draft limits, through the same cache.
pub fn run_pareto(ev: &StudyEvaluator) -> anyhow::Result<ParetoReport> {
    let t0 = std::time::Instant::now();
    let plan = ev.plan;
    let (ladder, per) = plan.pareto_ladder()?;
    if plan.study.limits.draft_total_n.is_none() {
        anyhow::bail!(
            "{}: `mbopt pareto` sweeps the draft limit: add limits.draft_total_n (its weight is used)",
            plan.file.display()
        );
    }
    let an = anchors(plan);
    let mut anchor_x: Vec<Vec<f64>> = Vec::new();
    for (_, _, x) in an.iter().rev() {
        if !anchor_x.iter().any(|y| y == x) {
            anchor_x.push(x.clone());
        }
    }
    let reqs: Vec<EvalRequest> = an
        .iter()
        .map(|(_, d, _)| plan.request(d.clone(), ev.seed))
        .collect();
    let mut anchors_out = Vec::new();
    for ((n, _, _), r) in an.iter().zip(ev.summaries(&reqs)) {
        let o = plan.outcome(&r.map_err(stop)?);
        anchors_out.push((
            n.clone(),
            o.constraint(DRAFT).map(|c| c.value),
            o.objective(),
        ));
    }
    let precheck = |x: &[f64]| plan.precheck(x);
    let problem = crate::optimize::SearchProblem {
        space: &plan.space,
        evaluator: ev,
        precheck: &precheck,
        anchors: anchor_x,
    };
    let settings = plan.settings(per, 0.0);
    let (history, levels) = crate::optimize::epsilon_sweep(&problem, &settings, DRAFT, &ladder)
        .map_err(|e| anyhow::anyhow!("{e}; rerun the same command to resume from the cache"))?;
    let front = crate::optimize::history_front(&history, DRAFT, true)
        .into_iter()
        .map(|i| {
            let r = &history.records[i];
            (
                r.outcome.constraint(DRAFT).map_or(f64::NAN, |c| c.value),
                r.outcome.objective().unwrap_or(f64::NAN),
                r.x.clone(),
            )
        })
        .collect();
    let mut rows = history_rows(ev, &history, "sweep")?;
    for (i, r) in rows.iter_mut().enumerate() {
        r.n = i + 1;
    }
    let state = ev.state();
    Ok(ParetoReport {
        mbopt_version: env!("CARGO_PKG_VERSION").into(),
        study_file: plan.file.display().to_string(),
        backend: ev.backend.name().into(),
        seed: ev.seed,
        variables: plan.names(),
        levels,
        front,
        anchors: anchors_out,
        history,
        rows,
        computed: state.computed,
        from_cache: state.cached,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod local_scatter_tests {
    use super::*;
    use crate::optimize::{Outcome, Proposer, Record};

    fn rec(u: [f64; 2], f: Option<f64>, evaluated: bool) -> Record {
        Record {
            x: u.to_vec(),
            u: u.to_vec(),
            outcome: match f {
                Some(objective) => Outcome::Evaluated {
                    objective,
                    constraints: vec![],
                },
                None => Outcome::Failed { reason: "x".into() },
            },
            evaluated,
            proposer: Proposer::Anchor,
            stage: 0,
        }
    }

    /// The scatter is the sample std of the objectives within LOCAL_RADIUS of the best (best included),
    /// leaving out designs farther away, failed ones and pre-check rejections; None below three values.
    #[test]
    fn local_scatter_takes_the_neighbourhood_of_the_best() {
        let h = History {
            records: vec![
                rec([0.5, 0.5], Some(2.0), true),
                rec([0.52, 0.5], Some(1.8), true),
                rec([0.5, 0.53], Some(1.9), true),
                rec([0.6, 0.5], Some(0.0), true),   // 0.1 away: out
                rec([0.5, 0.51], None, true),       // failed: no objective
                rec([0.51, 0.5], Some(9.0), false), // never evaluated
            ],
        };
        let s = local_scatter(&h, 0).unwrap();
        assert_eq!(s.n, 3);
        assert!((s.mean - 1.9).abs() < 1e-12);
        assert!((s.std - 0.1).abs() < 1e-12, "{}", s.std);
        let few = History {
            records: h.records[..2].to_vec(),
        };
        assert!(local_scatter(&few, 0).is_none());
    }
}
