//! Schema to physics: everything that turns case values into the objects and quantities the
//! solver uses (phase-field shapes and Heaviside, the initial phase field, resolved ε, cell size,
//! interface width and background values, the prescribed velocity, the wall repulsion).

use super::*;
use crate::physics::phasefield;

impl From<HeavisideKind> for phasefield::HeavisideKind {
    fn from(k: HeavisideKind) -> Self {
        match k {
            HeavisideKind::Rescaled => phasefield::HeavisideKind::Rescaled,
            HeavisideKind::Raw => phasefield::HeavisideKind::Raw,
        }
    }
}

impl Heaviside {
    /// The Heaviside as the phase-field kernels see it.
    pub fn to_physics(&self) -> phasefield::Heaviside {
        phasefield::Heaviside::new(self.center, self.width, self.kind.into())
    }
}

impl Element {
    /// The finite element of this mesh.
    pub fn kind(self) -> crate::fem::ElementKind {
        match self {
            Element::Quad => crate::fem::ElementKind::Quad4,
            Element::Tri => crate::fem::ElementKind::Tri3,
        }
    }
}

impl Body {
    /// Signed distance from `x` to the body's boundary, in m (negative inside).
    pub fn signed_distance(&self, x: [f64; 2]) -> f64 {
        self.shape().signed_distance(&x.into())
    }

    /// The body as the phase-field kernels see it.
    pub fn shape(&self) -> phasefield::Shape {
        match *self {
            Body::Disc { center, radius } => phasefield::Shape::Disc { center: center.into(), radius },
            Body::Rectangle { lower, upper } => {
                phasefield::Shape::Rectangle { lower: lower.into(), upper: upper.into() }
            }
        }
    }
}

impl Velocity {
    /// The prescribed velocity field the transport terms use.
    pub fn field(&self) -> crate::model::transport::VelocityField {
        use crate::model::transport::VelocityField;
        match *self {
            Velocity::Uniform(c) => VelocityField::Uniform(c),
            Velocity::Rotation { center, omega } => VelocityField::Rotation { center, omega },
        }
    }
}

impl Contact {
    /// The repulsion this section asks for, in the box `domain`.
    pub fn repulsion(&self, domain: &Domain) -> crate::physics::contact::WallRepulsion {
        use crate::physics::contact::Wall as W;
        crate::physics::contact::WallRepulsion {
            lower: domain.lower,
            upper: domain.upper,
            distance: self.distance,
            stiffness: self.stiffness,
            walls: self
                .walls
                .iter()
                .map(|w| match w {
                    Wall::Left => W::Left,
                    Wall::Right => W::Right,
                    Wall::Bottom => W::Bottom,
                    Wall::Top => W::Top,
                })
                .collect(),
        }
    }
}

impl Case {
    /// The resolved Allen–Cahn ε, in m, when `phase_field.relaxation` is on: the given value,
    /// or for `auto` the initial interface width w ([`Case::interface_width`]). `None` when the
    /// relaxation is off.
    pub fn epsilon(&self) -> Option<f64> {
        self.phase_field.relaxation.as_ref().map(|r| match r.epsilon {
            Epsilon::Auto => self.interface_width(),
            Epsilon::Value(e) => e,
        })
    }

    /// The resolved background density ρ_b, in kg/m³, for the solid-mechanics problem; `None`
    /// for the transport problem.
    pub fn background_density(&self) -> Option<f64> {
        self.material.as_ref().map(|_| self.background.density)
    }

    /// The background viscosity μ_b, in Pa·s, for the solid-mechanics problem; `None` for the
    /// transport problem.
    pub fn background_viscosity(&self) -> Option<f64> {
        self.material.as_ref().map(|_| self.background.viscosity)
    }

    /// Size of the finest cells, in m: domain size / cells / 2^refine.
    pub fn cell_size(&self) -> [f64; 2] {
        let size = self.domain.size();
        let n = self.mesh.fine_cells();
        [size[0] / n[0], size[1] / n[1]]
    }

    /// The smaller side of the finest cells, in m: the h of every cell-scaled default.
    pub fn min_cell_size(&self) -> f64 {
        let h = self.cell_size();
        h[0].min(h[1])
    }

    /// Initial interface width w, in m: `width`, or `width_cells` × the smallest finest cell size.
    pub fn interface_width(&self) -> f64 {
        match (self.phase_field.width, self.phase_field.width_cells) {
            (Some(w), _) => w,
            (None, c) => c.unwrap_or(DEFAULT_WIDTH_CELLS) * self.min_cell_size(),
        }
    }

    /// Refuses an initial interface narrower than [`MIN_WIDTH_CELLS`] of the finest cell's
    /// larger side: the profile of formulation §3 is then a step between neighbouring nodes,
    /// which Galerkin's transport rings on (measured on cases/ball_bounce.yaml to t = 0.3 s,
    /// 2 ranks: φ ∈ [−0.031, 1.005] and a mass drift of 0.14 % at w = 1 cell, [−0.12, 1.07]
    /// and 0.27 % at 0.5, [−0.33, 1.25] and 1.2 % at 0.1).
    pub(super) fn check_interface_resolved(&self) -> Result<(), CaseError> {
        let h = self.cell_size();
        let h = h[0].max(h[1]);
        let w = self.interface_width();
        if w >= MIN_WIDTH_CELLS * h {
            return Ok(());
        }
        let (key, given) = match self.phase_field.width {
            Some(w) => ("phase_field.width", fmt_num(w)),
            None => (
                "phase_field.width_cells",
                fmt_num(self.phase_field.width_cells.unwrap_or(DEFAULT_WIDTH_CELLS)),
            ),
        };
        Err(CaseError::new(
            key,
            format!(
                "{given} is not allowed; the initial interface ({} m) must span at least \
                 {MIN_WIDTH_CELLS} of the finest cell's larger side ({} m): give width >= {} m \
                 or width_cells >= {} (1 is the default; below half a cell φ's step rings)",
                fmt_num(round_sig(w, 4)),
                fmt_num(round_sig(h, 4)),
                fmt_num(round_sig(MIN_WIDTH_CELLS * h, 4)),
                fmt_num(round_sig(MIN_WIDTH_CELLS * h / self.min_cell_size(), 4)),
            ),
        ))
    }

    /// Signed distance to the solid (union of the bodies), in m, negative inside.
    pub fn signed_distance(&self, x: [f64; 2]) -> f64 {
        self.bodies.iter().map(|b| b.signed_distance(x)).fold(f64::INFINITY, f64::min)
    }

    /// Initial phase field φ₀(x) = ½[1 − tanh(d(x) / (√2 w))].
    pub fn initial_phase(&self, x: [f64; 2]) -> f64 {
        phasefield::initial_profile(self.signed_distance(x), self.interface_width())
    }
}
