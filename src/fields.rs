//! The nodal unknowns (formulation §1) and where they sit in a node's dofs.

/// Component indices: φ, v (2), ξ (2), and ρ when the density is a field.
pub mod comp {
    pub const PHI: usize = 0;
    pub const V: usize = 1;
    pub const XI: usize = 3;
    /// φ, v, ξ
    pub const COUNT: usize = 5;
    /// the density field, when the scene keeps ρ as an unknown (paper Eq. 22)
    pub const RHO: usize = 5;
}
