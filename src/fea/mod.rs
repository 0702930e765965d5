//! Shell finite-element stress model of a plough bottom under its DEM soil load (docs/design.md §6).
//!
//! Linear-elastic flat-shell triangles on the tool's own [`TriMesh`] (same vertex and triangle
//! numbering, so per-triangle fields line up with the DEM accumulators): a membrane with vertex
//! rotations (Allman 1984, default; or CST) with a drilling penalty ([`membrane`]) + DKT plate
//! bending ([`dkt`]), rotated per triangle ([`shell`]), 6 DOF per node. Supports from
//! [`boundary`] (default: the frog mount), per-triangle loads transferred with exact force and
//! moment balance ([`load`]), sparse Cholesky ([`solve`]), centroid fibre stresses and von Mises
//! ([`stress`]). "Top" fibre = the side each triangle's normal points to.
//!
//! One call: [`analyse`]. Several load cases on one design: [`ShellModel::new`] once, then
//! [`ShellModel::solve_loads`] per case (the factorisation is reused).
//!
//! Verified (tests/fea_*.rs): cantilever strip vs beam theory, simply supported plate vs Navier,
//! Scordelis–Lo roof vs MacNeal & Harder, membrane patch test, mesh convergence, element rigid
//! modes, load and reaction balance, rotation invariance, thread-count determinism.

pub mod assembly;
pub mod boundary;
pub mod dkt;
pub mod load;
pub mod material;
pub mod membrane;
pub mod shell;
pub mod solve;
pub mod stress;

use std::time::Instant;

use faer::sparse::SparseColMat;
use serde::{Deserialize, Serialize};

pub use boundary::{Fixity, FrogMount, SupportSpec, Supports};
pub use load::TriangleLoads;
pub use material::{ShellMaterial, ShellSection, DEFAULT_THICKNESS_M};
pub use membrane::Membrane;
pub use stress::{Fibre, FibreStressField, PeakStress};

use crate::mesh::TriMesh;
use assembly::{DofMap, FIXED};
use shell::{LocalFrame, Mat18, Vec18};

/// What can go wrong in the stress model.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FeaError {
    /// A parameter outside its allowed range.
    #[error("{name} = {value} is out of range; allowed: {allowed}")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The mesh has no triangles.
    #[error("the mesh has no triangles")]
    EmptyMesh,
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "triangle {triangle} refers to vertex {vertex}, but the mesh has {n_vertices} vertices"
    )]
    BadIndex {
        /// Triangle index.
        triangle: usize,
        /// Offending vertex index.
        vertex: usize,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFiniteVertex {
        /// Vertex index.
        vertex: usize,
    },
    /// A triangle with (near) zero area.
    #[error("triangle {triangle} is degenerate (area {area_m2:e} m²)")]
    DegenerateTriangle {
        /// Triangle index.
        triangle: usize,
        /// Its area [m²].
        area_m2: f64,
    },
    /// Per-triangle or per-node input of the wrong length.
    #[error("load input has {got} entries, expected {expected} (one per triangle or node)")]
    LoadCount {
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A load or application point is NaN or infinite.
    #[error("the load on triangle {triangle} (force or point) is not finite")]
    NonFiniteLoad {
        /// Triangle index.
        triangle: usize,
    },
    /// A support refers to a vertex that does not exist.
    #[error("support node {node} does not exist (the mesh has {n_vertices} vertices)")]
    SupportNode {
        /// Offending node.
        node: usize,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// A support mask of the wrong length.
    #[error("the support mask has {got} nodes, the mesh {expected} vertices")]
    SupportCount {
        /// Nodes in the mask.
        got: usize,
        /// Vertices in the mesh.
        expected: usize,
    },
    /// A support rule selected no node.
    #[error("the support rule '{rule}' selects no node of the mesh")]
    EmptySupport {
        /// Which rule.
        rule: &'static str,
    },
    /// The supports leave a rigid-body motion of a connected part free.
    #[error(
        "the mesh part containing vertex {vertex} can still move as a rigid body \
         ({free_modes} of 6 rigid-body modes unrestrained): support more nodes or DOFs"
    )]
    Unsupported {
        /// A vertex of that part.
        vertex: usize,
        /// Number of unrestrained rigid-body modes (1–6).
        free_modes: usize,
    },
    /// The stiffness matrix is singular: the supports leave a rigid-body motion or mechanism free.
    #[error(
        "the shell is insufficiently supported (stiffness matrix singular): fix more DOFs or nodes"
    )]
    Singular,
    /// The sparse solver failed for another reason.
    #[error("sparse solver failure: {0}")]
    Factorisation(String),
}

/// Everything the stress model needs besides the mesh and the loads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FeaOptions {
    /// Plate material (default structural steel).
    pub material: ShellMaterial,
    /// Thickness and drilling penalty.
    pub section: ShellSection,
    /// Mounting (default: the frog mount, [`FrogMount`]).
    pub supports: SupportSpec,
    /// Band around the supports excluded from the design peak [m] (default
    /// [`DEFAULT_MOUNT_MARGIN_M`]; see [`StressResult::design_peak`]).
    pub mount_margin_m: f64,
}

/// Default width of the band around the supports that the design peak ignores: 4 mm = 2 × the
/// default thickness. An ideally rigid clamp whose boundary has corners inside the sheet makes the
/// plate stress singular there (Williams 1952, plate corners), so the raw peak grows without
/// bound under refinement; real bolted joints spread that load over a few plate thicknesses
/// (Saint-Venant), beyond which the stress is mesh-converged and representative.
pub const DEFAULT_MOUNT_MARGIN_M: f64 = 4e-3;

impl Default for FeaOptions {
    fn default() -> Self {
        FeaOptions {
            material: ShellMaterial::default(),
            section: ShellSection::default(),
            supports: SupportSpec::default(),
            mount_margin_m: DEFAULT_MOUNT_MARGIN_M,
        }
    }
}

/// Wall-clock cost of one analysis [s].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SolveTiming {
    /// Element matrices and sparse assembly.
    pub assembly_s: f64,
    /// Symbolic + numeric Cholesky factorisation.
    pub factorisation_s: f64,
    /// Load transfer, triangular solves and the residual check.
    pub solve_s: f64,
    /// Stress recovery and reactions.
    pub stress_s: f64,
}

/// Result of one linear static analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StressResult {
    /// Per-triangle fibre stresses.
    pub field: FibreStressField,
    /// Largest von Mises stress over both fibres and where (raw: includes the clamp edge, where
    /// a rigid clamp makes it mesh-dependent).
    pub peak: PeakStress,
    /// Largest von Mises over the triangles whose centroid is farther than the mount margin from
    /// every supported node: the mesh-converged value to report and constrain (`None` if the
    /// margin covers the whole mesh).
    pub design_peak: Option<PeakStress>,
    /// Yield / design-peak von Mises (the raw peak if there is no design peak); `None` if the
    /// plate is unstressed.
    pub safety_factor: Option<f64>,
    /// Nodal displacements (u, v, w [m], θx, θy, θz [rad]), global frame; zero at supports.
    pub displacement: Vec<[f64; 6]>,
    /// Largest translation magnitude [m].
    pub max_displacement_m: f64,
    /// Sum of support reactions [N] (equals minus the applied total force).
    pub reaction_force_n: [f64; 3],
    /// Sum of support reaction moments about the origin [N·m].
    pub reaction_moment_nm: [f64; 3],
    /// ‖K u − f‖ / ‖f‖ over the free DOFs (a check of the solve; ≲ 1e-9 when well supported).
    pub relative_residual: f64,
    /// Number of free DOFs.
    pub n_free_dofs: usize,
    /// Number of supported nodes.
    pub n_supported_nodes: usize,
    /// Cost split.
    pub timing: SolveTiming,
}

/// The scalar part of a [`StressResult`] (for evaluation records; no per-triangle fields).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StressSummary {
    /// Raw peak von Mises (see [`StressResult::peak`]).
    pub peak: PeakStress,
    /// Peak outside the mount margin (see [`StressResult::design_peak`]).
    pub design_peak: Option<PeakStress>,
    /// Yield / design peak.
    pub safety_factor: Option<f64>,
    /// Largest translation [m].
    pub max_displacement_m: f64,
    /// Free DOFs.
    pub n_free_dofs: usize,
    /// Cost split.
    pub timing: SolveTiming,
}

impl StressResult {
    /// The scalar summary.
    pub fn summary(&self) -> StressSummary {
        StressSummary {
            peak: self.peak,
            design_peak: self.design_peak,
            safety_factor: self.safety_factor,
            max_displacement_m: self.max_displacement_m,
            n_free_dofs: self.n_free_dofs,
            timing: self.timing,
        }
    }
}

/// An assembled and factored shell model, ready for any number of load cases.
pub struct ShellModel<'a> {
    mesh: &'a TriMesh,
    material: ShellMaterial,
    section: ShellSection,
    frames: Vec<LocalFrame>,
    elements: Vec<Mat18>,
    dofs: DofMap,
    stiffness: SparseColMat<usize, f64>,
    cholesky: solve::Cholesky,
    n_supported: usize,
    support_distance: Vec<f64>,
    mount_margin_m: f64,
    assembly_s: f64,
    factorisation_s: f64,
}

/// Relative residual above which a solve is reported as [`FeaError::Singular`]: a well-posed
/// system leaves ~1e-12; a near-mechanism amplifies rounding by the condition number.
const MAX_RELATIVE_RESIDUAL: f64 = 1e-6;

impl<'a> ShellModel<'a> {
    /// Assembles and factors the model of `mesh` with the given supports.
    pub fn new(
        mesh: &'a TriMesh,
        material: ShellMaterial,
        section: ShellSection,
        supports: &Supports,
    ) -> Result<ShellModel<'a>, FeaError> {
        material.validate()?;
        section.validate()?;
        if supports.fixed.len() != mesh.vertices.len() {
            return Err(FeaError::SupportCount {
                got: supports.fixed.len(),
                expected: mesh.vertices.len(),
            });
        }
        let t0 = Instant::now();
        let frames = assembly::element_frames(mesh)?; // validates the mesh first
        boundary::check_rigid_modes(mesh, supports)?;
        let elements = assembly::element_stiffnesses(&frames, &material, &section);
        let dofs = DofMap::new(mesh, supports);
        if dofs.n_free == 0 {
            return Err(FeaError::EmptySupport {
                rule: "free DOFs (every DOF is fixed)",
            });
        }
        let stiffness = assembly::assemble(mesh, &dofs, &elements)?;
        let supported: Vec<bool> = supports
            .fixed
            .iter()
            .map(|f| f.iter().any(|&b| b))
            .collect();
        let support_distance = stress::distance_to_supports(mesh, &supported);
        let t1 = Instant::now();
        let cholesky = solve::Cholesky::new(&stiffness)?;
        let t2 = Instant::now();
        Ok(ShellModel {
            mesh,
            material,
            section,
            frames,
            elements,
            dofs,
            stiffness,
            cholesky,
            n_supported: supports.n_supported(),
            support_distance,
            mount_margin_m: DEFAULT_MOUNT_MARGIN_M,
            assembly_s: (t1 - t0).as_secs_f64(),
            factorisation_s: (t2 - t1).as_secs_f64(),
        })
    }

    /// Replaces the section (thickness, membrane, drilling) and refactors numerically, reusing
    /// the symbolic factorisation (same mesh and supports, so the same sparsity pattern).
    pub fn set_section(&mut self, section: ShellSection) -> Result<(), FeaError> {
        section.validate()?;
        let t0 = Instant::now();
        self.elements = assembly::element_stiffnesses(&self.frames, &self.material, &section);
        self.stiffness = assembly::assemble(self.mesh, &self.dofs, &self.elements)?;
        let t1 = Instant::now();
        self.cholesky.refactor(&self.stiffness)?;
        self.section = section;
        self.assembly_s = (t1 - t0).as_secs_f64();
        self.factorisation_s = t1.elapsed().as_secs_f64();
        Ok(())
    }

    /// Sets the band around the supports that the design peak ignores [m], ≥ 0.
    pub fn set_mount_margin(&mut self, margin_m: f64) -> Result<(), FeaError> {
        if !(margin_m.is_finite() && margin_m >= 0.0) {
            return Err(FeaError::OutOfRange {
                name: "mount_margin_m",
                value: margin_m,
                allowed: ">= 0 m and finite",
            });
        }
        self.mount_margin_m = margin_m;
        Ok(())
    }

    /// Solves for per-triangle loads (transferred by [`load::nodal_loads`]).
    pub fn solve_loads(&self, loads: &TriangleLoads) -> Result<StressResult, FeaError> {
        let t0 = Instant::now();
        let nodal = load::nodal_loads(self.mesh, loads)?;
        self.solve_nodal_timed(&nodal, t0)
    }

    /// Solves for nodal loads (Fx, Fy, Fz, Mx, My, Mz) per vertex, global frame.
    pub fn solve_nodal(&self, nodal: &[[f64; 6]]) -> Result<StressResult, FeaError> {
        self.solve_nodal_timed(nodal, Instant::now())
    }

    fn solve_nodal_timed(&self, nodal: &[[f64; 6]], t0: Instant) -> Result<StressResult, FeaError> {
        let nv = self.mesh.vertices.len();
        if nodal.len() != nv {
            return Err(FeaError::LoadCount {
                got: nodal.len(),
                expected: nv,
            });
        }
        if let Some(t) = nodal.iter().position(|l| l.iter().any(|v| !v.is_finite())) {
            return Err(FeaError::NonFiniteLoad { triangle: t });
        }
        let mut f = vec![0.0; self.dofs.n_free];
        for (g, &i) in self.dofs.index.iter().enumerate() {
            if i != FIXED {
                f[i] = nodal[g / 6][g % 6];
            }
        }
        let mut u = f.clone();
        self.cholesky.solve_in_place(&mut u)?;
        let ku = assembly::symmetric_matvec(&self.stiffness, &u);
        let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
        let fn_ = norm(&mut f.iter().copied());
        let rn = norm(&mut ku.iter().zip(&f).map(|(a, b)| a - b));
        let relative_residual = if fn_ > 0.0 { rn / fn_ } else { rn };
        if relative_residual.is_nan() || relative_residual > MAX_RELATIVE_RESIDUAL {
            return Err(FeaError::Singular);
        }
        let mut displacement = vec![[0.0; 6]; nv];
        for (g, &i) in self.dofs.index.iter().enumerate() {
            if i != FIXED {
                displacement[g / 6][g % 6] = u[i];
            }
        }
        let t1 = Instant::now();
        let field = stress::stress_field(
            self.mesh,
            &self.frames,
            &self.material,
            &self.section,
            &displacement,
        );
        let peak = field.peak(self.mesh);
        let design_peak = field.peak_where(self.mesh, |t| {
            self.support_distance[t] > self.mount_margin_m
        });
        let (reaction_force_n, reaction_moment_nm) = self.reactions(&displacement, nodal);
        let max_displacement_m = displacement
            .iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0, f64::max);
        let t2 = Instant::now();
        Ok(StressResult {
            safety_factor: stress::safety_factor(
                &self.material,
                design_peak.unwrap_or(peak).von_mises_pa,
            ),
            field,
            peak,
            design_peak,
            displacement,
            max_displacement_m,
            reaction_force_n,
            reaction_moment_nm,
            relative_residual,
            n_free_dofs: self.dofs.n_free,
            n_supported_nodes: self.n_supported,
            timing: SolveTiming {
                assembly_s: self.assembly_s,
                factorisation_s: self.factorisation_s,
                solve_s: (t1 - t0).as_secs_f64(),
                stress_s: (t2 - t1).as_secs_f64(),
            },
        })
    }

    /// Total support reaction force and moment about the origin: r = Σₑ Kₑ dₑ − f at the fixed
    /// DOFs (sequential sums in triangle then node order).
    fn reactions(&self, displacement: &[[f64; 6]], nodal: &[[f64; 6]]) -> ([f64; 3], [f64; 3]) {
        let mut internal = vec![[0.0; 6]; displacement.len()];
        for (tri, ke) in self.mesh.triangles.iter().zip(&self.elements) {
            let d = Vec18::from_fn(|a, _| displacement[tri[a / 6] as usize][a % 6]);
            let fe = ke * d;
            for a in 0..18 {
                internal[tri[a / 6] as usize][a % 6] += fe[a];
            }
        }
        let mut rf = [0.0; 3];
        let mut rm = [0.0; 3];
        for (node, (fi, fx)) in internal.iter().zip(nodal).enumerate() {
            let mut r = [0.0; 6];
            let mut any = false;
            for k in 0..6 {
                if self.dofs.index[6 * node + k] == FIXED {
                    r[k] = fi[k] - fx[k];
                    any = true;
                }
            }
            if !any {
                continue;
            }
            let x = self.mesh.vertices[node];
            let m = [
                x[1] * r[2] - x[2] * r[1],
                x[2] * r[0] - x[0] * r[2],
                x[0] * r[1] - x[1] * r[0],
            ];
            for k in 0..3 {
                rf[k] += r[k];
                rm[k] += m[k] + r[3 + k];
            }
        }
        (rf, rm)
    }
}

/// Everything in one call: resolve the supports, assemble, factor, transfer the loads, solve and
/// recover the stresses.
pub fn analyse(
    mesh: &TriMesh,
    loads: &TriangleLoads,
    options: &FeaOptions,
) -> Result<StressResult, FeaError> {
    let supports = options.supports.resolve(mesh)?;
    let mut model = ShellModel::new(mesh, options.material, options.section, &supports)?;
    model.set_mount_margin(options.mount_margin_m)?;
    model.solve_loads(loads)
}
