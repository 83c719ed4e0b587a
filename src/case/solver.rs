//! `solver:`: discretisation choices of the solid-mechanics problem.

use super::*;

/// Default `solver.background_map_diffusion`.
pub const DEFAULT_BACKGROUND_MAP_DIFFUSION: f64 = 1.0;

fn default_background_map_diffusion() -> f64 {
    DEFAULT_BACKGROUND_MAP_DIFFUSION
}

/// Volumetric integration of the κ (J − 1) term (formulation §4.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Volumetric {
    /// `reduced`: one-point quadrature per cell for the volumetric part (against locking).
    #[default]
    Reduced,
    /// `full`: the full quadrature for the whole stress.
    Full,
}

/// How the mixture density enters the momentum equation (formulation §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DensityMode {
    /// `pointwise`: ρ = H ρ_s / J + (1 − H) ρ_b at each quadrature point.
    #[default]
    Pointwise,
    /// `field`: ρ is a nodal field, the L2 projection of the above (paper Eq. 22).
    Field,
}

/// How ξ is kept well defined in the background (formulation §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackgroundMap {
    /// `diffuse`: transport plus a diffusive extension weighted by (1 − H). Experimental: in a
    /// stiff solid (κ = 2e8 Pa) the diffusion reaches into the interface and destabilises it.
    Diffuse,
    /// `transport`: pure transport everywhere (the paper's scheme). The background's ξ may fold;
    /// the solid stress is not evaluated there (`phase_field.solid_threshold`), so it does no harm.
    #[default]
    Transport,
}

/// The matrix PETSc builds the preconditioner from (README "Solvers and their cost").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PreconditioningMatrix {
    /// `auto` (default): `condensed` where rmt-petsc's default solver is the field split by
    /// physics (a mesh of at least `run::SPLIT_MIN_DOFS` unknowns), else `jacobian`.
    #[default]
    Auto,
    /// `jacobian`: the Jacobian itself (what an LU needs); the default solver is then the
    /// lagged LU at every size.
    Jacobian,
    /// `condensed`: the Jacobian with its velocity block replaced by the momentum equation's
    /// Schur complement, the transported fields' couplings folded in
    /// (`fem::assemble::Condensation`): the viscous block plus the elastic stiffness over the
    /// BDF shift, for a field split by physics with AMG on the velocity
    /// (`-pc_fieldsplit_schur_precondition a11`); the default solver is then that split at
    /// every size. An LU of it is not the Jacobian's. Eulerian solid mechanics only.
    Condensed,
}

/// Which solver runs a solid-mechanics case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// `eulerian`: phase field + reference map on the fixed box (the method of this code).
    #[default]
    Eulerian,
    /// `lagrangian`: total-Lagrangian reference solver on a mesh of the (single) body in its
    /// reference configuration, same kernels, drives, gravity and time integrator
    /// (`src/lagrangian/`); for comparisons. No contact with the walls.
    Lagrangian,
}

/// Discretisation choices of the solid-mechanics problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// `reduced` (default) or `full` integration of κ (J − 1) (formulation §4.5).
    #[serde(default)]
    pub volumetric: Volumetric,
    /// Whether inertia includes the convective term H (∇v) v (formulation §5). Default: true.
    #[serde(default = "default_true")]
    pub convection: bool,
    /// Mixture density `pointwise` (default) or as the L2-projected `field` ρ (paper Eq. 22).
    #[serde(default)]
    pub density: DensityMode,
    /// How ξ is kept well defined in the background: `transport` (default) or `diffuse`
    /// (experimental) (formulation §4.3).
    #[serde(default)]
    pub background_map: BackgroundMap,
    /// Dimensionless coefficient c of the background ξ diffusion D = c h |v| (used with
    /// `background_map: diffuse`; 0 turns the diffusion off). Default: 1.0; finite and >= 0.
    #[serde(default = "default_background_map_diffusion")]
    pub background_map_diffusion: f64,
    /// `eulerian` (default) or `lagrangian` (the total-Lagrangian reference solver; its default
    /// `output.dir` is `out/<name>-lagrangian`).
    #[serde(default)]
    pub method: Method,
    /// φ and ξ on the no-slip walls: `galerkin` (default) or `exact`. See [`WallValues`].
    #[serde(default)]
    pub wall_values: WallValues,
    /// Whether a lagged preconditioner (PETSc's `snes_lag_preconditioner` > 1) is rebuilt for a
    /// linear solve once it no longer fits: the step changed by more than 25 % since the
    /// factorisation, or the last linear solve took more than 30 iterations or failed (switch;
    /// README "A lagged preconditioner is refreshed when it degrades"). Default: true.
    #[serde(default = "default_true")]
    pub refresh_preconditioner: bool,
    /// The matrix the preconditioner is built from: `auto` (default), `jacobian` or
    /// `condensed` (the physics-based momentum block of the field split; see
    /// [`PreconditioningMatrix`]).
    #[serde(default)]
    pub preconditioning_matrix: PreconditioningMatrix,
    /// With rmt-petsc's default direct solver (no `ksp_type` or `pc_type` given, below the field
    /// split's size): `true` (default) keeps the Jacobian and its LU from step to step, rebuilt
    /// only when the BDF shift changed by more than 25 %, Newton slows down or a solve failed,
    /// and stops Newton when its correction is a third of the step adaptor's error norm
    /// (README "Solvers and their cost"; IDA's modified Newton); `false`: GMRES on an LU
    /// rebuilt at every step's first Newton iteration and lagged over 4, to PETSc's `snes_rtol`.
    #[serde(default = "default_true")]
    pub reuse_jacobian: bool,
    /// With `reuse_jacobian`: `true` (default) rebuilds a kept Jacobian when going on with it
    /// would cost more than a new one, from MUMPS's own count of the factorisation's work
    /// (formulation §5, "Newton on a reused Jacobian"; 16–20 % fewer factorisations on the bar
    /// from 64×32 to 256×128, 10 % less time over the shipped solid cases), and judges Newton's
    /// rate by its last contraction where that is slower than the mean; `false`: after 4
    /// corrections on it.
    #[serde(default = "default_true")]
    pub rebuild_by_cost: bool,
}

/// φ and ξ at the nodes of the no-slip walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallValues {
    /// `galerkin` (default, the paper's scheme): the wall nodes keep their Galerkin transport
    /// equations. Their consistent mass couples them to the moving neighbours, so an interface
    /// that passes along the wall leaves an under- or overshoot there that no velocity can carry
    /// away (the high ball with a 0.094 m contact range: φ = −0.086 on the wall after the
    /// bounce; with 0.125 m, −0.018).
    #[default]
    Galerkin,
    /// `exact`: where `v = 0` the characteristics of φ_t + v·∇φ = 0 and ξ_t + (∇ξ) v = 0 stand
    /// still, so the exact solution on the wall is φ = φ₀, ξ = x; these are imposed as Dirichlet
    /// values (a characteristic boundary: nothing flows in or out). Measured on the same ball:
    /// φ ≥ −0.028 instead of −0.086.
    Exact,
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            volumetric: Volumetric::Reduced,
            convection: true,
            density: DensityMode::Pointwise,
            background_map: BackgroundMap::Transport,
            background_map_diffusion: DEFAULT_BACKGROUND_MAP_DIFFUSION,
            method: Method::Eulerian,
            wall_values: WallValues::Galerkin,
            refresh_preconditioner: true,
            preconditioning_matrix: PreconditioningMatrix::Auto,
            reuse_jacobian: true,
            rebuild_by_cost: true,
        }
    }
}

impl Solver {
    /// Checks `background_map_diffusion` >= 0, and that `preconditioning_matrix: condensed`
    /// has the Eulerian method. `key` is `solver`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        check_non_negative(&format!("{key}.background_map_diffusion"), self.background_map_diffusion)?;
        if self.preconditioning_matrix == PreconditioningMatrix::Condensed && self.method != Method::Eulerian
        {
            return Err(CaseError::new(
                format!("{key}.preconditioning_matrix"),
                "condensed is not allowed with method: lagrangian (it condenses the Eulerian \
                 transport of phi and xi); allowed there: auto, jacobian"
                    .to_string(),
            ));
        }
        Ok(())
    }
}
