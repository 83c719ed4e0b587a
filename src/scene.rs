//! What a case asks for, turned into fields, residual terms and boundary values. Each effect is
//! assembled only when the scene calls for it (formulation §7), and is named in the run log.
use crate::case::{self, Case};
use crate::model::layout::eulerian as comp;
use crate::model::solid::{
    BackgroundBulkViscosity, BackgroundMapDiffusion, BackgroundViscosity, Convection, Density,
    DensityProjection, Drive, Gravity, Inertia, InterfaceViscosity, PhaseRelaxation, Solid, SolidPressure,
    SolidStress, StressPart, WallContact,
};
use crate::model::stabilization::{PhaseSupg, ReferenceMapSupg};
use crate::model::transport::{PhaseTransport, PrescribedVelocity, ReferenceMapTransport, VelocityField};
use crate::model::Layout;
use crate::physics::contact::WallRepulsion;
use crate::physics::{neohookean::NeoHookean, phasefield};
use crate::problem::{Boundary, Term};

/// The physics a scene solves.
pub enum Physics {
    /// φ and ξ carried by a prescribed velocity.
    Transport { velocity: VelocityField },
    /// The phase-field / reference-map / momentum system.
    Solid {
        solid: Solid,
        background_density: f64,
        /// Whether κ (J − 1) is integrated at one point (selective reduced integration).
        reduced_volumetric: bool,
        gravity: Option<[f64; 2]>,
        /// The walls' repulsion (`contact`), whose potential the diagnostics count.
        contact: Option<WallRepulsion>,
        drives: Vec<Drive>,
        density_field: bool,
    },
}

pub struct Scene {
    pub physics: Physics,
    pub layout: Layout,
    pub terms: Vec<Term>,
    pub boundary: Box<dyn Boundary>,
    /// Active effects, for the run log and summary.json.
    pub effects: Vec<String>,
    /// ε used by the Allen–Cahn relaxation and how it was chosen, if relaxation is on.
    pub epsilon: Option<(f64, &'static str)>,
}

/// Prescribed boundary velocity of the transport problem: `v_g = v_p(x)`, steady.
struct PrescribedBoundary(VelocityField);

impl Boundary for PrescribedBoundary {
    fn value(&self, x: [f64; 2], _t: f64, c: usize) -> f64 {
        self.0.at(x)[c - comp::V]
    }
    fn rate(&self, _x: [f64; 2], _t: f64, _c: usize) -> f64 {
        0.0
    }
}

/// No-slip walls: `v = 0` on ∂Ω (formulation §5); with `solver.wall_values: exact` also the
/// exact φ = φ₀ and ξ = x of the standing characteristics there.
struct Walls {
    /// The case, for φ₀ (its bodies and interface width).
    case: Box<Case>,
}

impl Boundary for Walls {
    fn value(&self, x: [f64; 2], _t: f64, c: usize) -> f64 {
        match c {
            comp::PHI => self.case.initial_phase(x),
            comp::XI => x[0],
            c if c == comp::XI + 1 => x[1],
            _ => 0.0,
        }
    }
    fn rate(&self, _x: [f64; 2], _t: f64, _c: usize) -> f64 {
        0.0
    }
}

/// The case's drives as residual terms (formulation §4.6): `β = ρ_s / τ_drive`, the indicator
/// smoothed over `smoothing` cells of the finest mesh, released over `τ_drive`. Shared by the
/// Eulerian scene and the Lagrangian reference, so that both apply the same forces.
pub fn drives(case: &Case, density: f64, hv: phasefield::Heaviside) -> Vec<Drive> {
    let hmin = case.min_cell_size();
    case.drives
        .iter()
        .map(|d| Drive {
            heaviside: hv,
            lower: d.region.lower,
            upper: d.region.upper,
            velocity: d.velocity,
            beta: density / d.relaxation_time,
            width: d.smoothing * hmin,
            release: d.release,
            ramp: d.relaxation_time,
        })
        .collect()
}

impl Scene {
    pub fn from_case(case: &Case) -> Scene {
        let hv = case.phase_field.heaviside.to_physics();
        let mut terms =
            vec![Term::Full(Box::new(PhaseTransport)), Term::Full(Box::new(ReferenceMapTransport))];
        let mut effects = vec!["phase transport".to_string(), "reference-map transport".to_string()];
        let epsilon = case.phase_field.relaxation.as_ref().map(|r| {
            let how = match r.epsilon {
                case::Epsilon::Auto => "auto (= initial interface width w)",
                case::Epsilon::Value(_) => "given",
            };
            let eps = case.epsilon().unwrap_or_else(|| case.interface_width());
            terms.push(Term::Full(Box::new(PhaseRelaxation { mobility: r.mobility, epsilon: eps })));
            effects
                .push(format!("phase-field relaxation (L = {}, epsilon = {eps:.3e} m, {how})", r.mobility));
            (eps, how)
        });
        if case.stabilization == case::Stabilization::Supg {
            // τ's time scale is the run's, not the step's (src/model/stabilization.rs says why)
            let (t, mobility) =
                (case.time.t_end, case.phase_field.relaxation.as_ref().map_or(0.0, |r| r.mobility));
            let epsilon = epsilon.map_or(0.0, |e| e.0);
            terms.push(Term::Full(Box::new(PhaseSupg { time_scale: t, mobility, epsilon })));
            terms.push(Term::Full(Box::new(ReferenceMapSupg { time_scale: t })));
            let tau = "tau = ((2/T)^2 + (2|v|/h)^2 + (4 L eps^2/h^2)^2)^-1/2";
            effects.push(format!("SUPG on phase transport ({tau}, T = t_end = {t:e} s)"));
            effects.push("SUPG on reference-map transport".into());
        }
        let Some(material) = case.material.as_ref() else {
            let velocity = case.velocity.as_ref().map_or(VelocityField::Uniform([0.0, 0.0]), |v| v.field());
            terms.push(Term::Full(Box::new(PrescribedVelocity(velocity))));
            effects.insert(0, "prescribed velocity".to_string());
            return Scene {
                physics: Physics::Transport { velocity },
                layout: Layout::eulerian(false),
                terms,
                boundary: Box::new(PrescribedBoundary(velocity)),
                effects,
                epsilon,
            };
        };
        let solid = Solid {
            material: NeoHookean::new(material.shear, material.bulk),
            density: material.density,
            heaviside: hv,
            h_tol: case.phase_field.solid_threshold,
        };
        let rho_b = case.background_density().unwrap_or(0.0);
        let density_field = case.solver.density == case::DensityMode::Field;
        let density =
            if density_field { Density::Field } else { Density::Pointwise { solid, background: rho_b } };
        effects
            .push(format!("neo-Hookean solid (G = {:e} Pa, kappa = {:e} Pa)", material.shear, material.bulk));
        effects.push("inertia".into());
        terms.push(Term::Full(Box::new(Inertia(density))));
        match case.solver.volumetric {
            case::Volumetric::Reduced => {
                terms.push(Term::Full(Box::new(SolidStress { solid, part: StressPart::Deviatoric })));
                terms.push(Term::Reduced(Box::new(SolidPressure(solid))));
                effects.push("selective reduced integration of kappa(J-1)".into());
            }
            case::Volumetric::Full => {
                terms.push(Term::Full(Box::new(SolidStress { solid, part: StressPart::Full })))
            }
        }
        if case.solver.convection {
            terms.push(Term::Full(Box::new(Convection { density, heaviside: hv })));
            effects.push("convective term".into());
        }
        let mu_b = case.background.viscosity;
        if mu_b > 0.0 {
            terms.push(Term::Full(Box::new(BackgroundViscosity { viscosity: mu_b, heaviside: hv })));
            effects.push(format!("background viscosity ({mu_b:e} Pa s)"));
        }
        let mu_i = case.background.interface_viscosity;
        if mu_i > 0.0 {
            terms.push(Term::Full(Box::new(InterfaceViscosity::new(mu_i, hv))));
            effects
                .push(format!("interface viscosity ({mu_i:e} Pa s, phi > {:e})", InterfaceViscosity::PHI_LO));
        }
        let lambda_b = case.background.bulk_viscosity;
        if lambda_b > 0.0 {
            terms.push(Term::Reduced(Box::new(BackgroundBulkViscosity {
                bulk_viscosity: lambda_b,
                heaviside: hv,
            })));
            effects.push(format!("background bulk viscosity ({lambda_b:e} Pa s, one-point rule)"));
        }
        if density_field {
            terms.push(Term::Full(Box::new(DensityProjection { solid, background: rho_b })));
            effects.push("density field (paper Eq. 22)".into());
        }
        if let Some(g) = case.gravity {
            terms.push(Term::Full(Box::new(Gravity { solid, g })));
            effects.push(format!("gravity ({}, {}) m/s^2", g[0], g[1]));
        }
        let contact = case.contact.as_ref().map(|c| c.repulsion(&case.domain));
        if let Some(walls) = &contact {
            terms.push(Term::Full(Box::new(WallContact { solid, walls: walls.clone() })));
            effects.push(format!(
                "wall contact (d_c = {:e} m, k = {:e} 1/s^2, {} walls)",
                walls.distance,
                walls.stiffness,
                walls.walls.len()
            ));
        }
        let hmin = case.min_cell_size();
        let drives = drives(case, material.density, hv);
        for (i, d) in drives.iter().enumerate() {
            terms.push(Term::Full(Box::new(*d)));
            effects.push(format!(
                "drive {i} (v = ({}, {}) m/s{})",
                d.velocity[0],
                d.velocity[1],
                d.release.map(|r| format!(", released at {r} s")).unwrap_or_default()
            ));
        }
        if case.solver.background_map == case::BackgroundMap::Diffuse
            && case.solver.background_map_diffusion > 0.0
        {
            terms.push(Term::Full(Box::new(BackgroundMapDiffusion {
                coefficient: case.solver.background_map_diffusion,
                heaviside: hv,
                speed_floor: hmin / case.time.t_end,
            })));
            effects.push("background reference-map diffusion".into());
        }
        let mut layout = Layout::eulerian(density_field);
        if case.solver.wall_values == case::WallValues::Exact && case.mms.is_none() {
            effects.push("exact phi and xi on the no-slip walls".into());
            layout.dirichlet = vec![comp::FIELD_PHI, comp::FIELD_V, comp::FIELD_XI];
        }
        let mut boundary: Box<dyn Boundary> = Box::new(Walls { case: Box::new(case.clone()) });
        // Manufactured solution (formulation §9, issue 4): its source is the last term, and the
        // Dirichlet values are the exact fields (see crate::mms).
        if let Some(m) = crate::mms::Manufactured::from_case(case) {
            terms.push(Term::Full(Box::new(crate::model::mms::MmsSource(m))));
            effects
                .push(format!("manufactured solution `{}` (source terms, exact boundary values)", m.name()));
            layout.dirichlet = m.dirichlet_fields();
            boundary = Box::new(crate::mms::MmsBoundary(m));
        }
        Scene {
            physics: Physics::Solid {
                solid,
                background_density: rho_b,
                reduced_volumetric: case.solver.volumetric == case::Volumetric::Reduced,
                gravity: case.gravity,
                contact,
                drives,
                density_field,
            },
            layout,
            terms,
            boundary,
            effects,
            epsilon,
        }
    }
}
