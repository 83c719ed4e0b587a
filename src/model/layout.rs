//! Where each unknown sits in a node's dofs (formulation §1), in one place: the component
//! constants the pointwise kernels index with, and the [`Layout`] (fields, components, offsets,
//! Dirichlet fields) that the discretization, output, manufactured solutions and diagnostics use.

/// The Eulerian unknowns: φ, v (2), ξ (2), and ρ when the density is a field (paper Eq. 22).
pub mod eulerian {
    pub const PHI: usize = 0;
    pub const V: usize = 1;
    pub const XI: usize = 3;
    /// φ, v, ξ
    pub const COUNT: usize = 5;
    /// the density field, when the scene keeps ρ as an unknown
    pub const RHO: usize = 5;
    /// The momentum rows' couplings ([`crate::fem::Pointwise::couplings`]): every component.
    pub fn momentum_rows(nc: usize) -> u64 {
        crate::fem::assemble::row_pairs(nc, &[V, V + 1])
    }
    /// The couplings of a field `c` transported by the velocity: its own value and `v`.
    pub fn transported(nc: usize, c: usize) -> u64 {
        crate::fem::assemble::pairs(nc, &[c], &[c, V, V + 1])
    }
    /// Field indices (for [`super::Layout::dirichlet`]).
    pub const FIELD_PHI: usize = 0;
    pub const FIELD_V: usize = 1;
    pub const FIELD_XI: usize = 2;
}

/// The total-Lagrangian unknowns: displacement `u` (2), then velocity `v` (2).
pub mod lagrangian {
    pub const U: usize = 0;
    pub const V: usize = 2;
    pub const COUNT: usize = 4;
}

/// Nodal fields of a problem and which of them are prescribed on ∂Ω.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub names: Vec<&'static str>,
    pub components: Vec<usize>,
    /// Fields whose every component is a Dirichlet dof on boundary vertices.
    pub dirichlet: Vec<usize>,
}

impl Layout {
    /// φ, v, ξ (and ρ with `density_field`), with v prescribed on the walls.
    pub fn eulerian(density_field: bool) -> Layout {
        let (names, components) = if density_field {
            (vec!["phi", "v", "xi", "rho"], vec![1, 2, 2, 1])
        } else {
            (vec!["phi", "v", "xi"], vec![1, 2, 2])
        };
        Layout { names, components, dirichlet: vec![eulerian::FIELD_V] }
    }

    /// u, v, both clamped where the body meets a wall.
    pub fn lagrangian() -> Layout {
        Layout { names: vec!["u", "v"], components: vec![2, 2], dirichlet: vec![0, 1] }
    }

    /// Dofs per vertex.
    pub fn per_node(&self) -> usize {
        self.components.iter().sum()
    }

    /// Offset of field `f`'s first component within a vertex's dofs.
    pub fn offset(&self, f: usize) -> usize {
        self.components[..f].iter().sum()
    }

    /// Offset and components of the field called `name`.
    pub fn field(&self, name: &str) -> Option<(usize, usize)> {
        let f = self.names.iter().position(|n| *n == name)?;
        Some((self.offset(f), self.components[f]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_constants_are_the_layouts_offsets() {
        for rho in [false, true] {
            let l = Layout::eulerian(rho);
            assert_eq!(l.field("phi"), Some((eulerian::PHI, 1)));
            assert_eq!(l.field("v"), Some((eulerian::V, 2)));
            assert_eq!(l.field("xi"), Some((eulerian::XI, 2)));
            assert_eq!(l.offset(eulerian::FIELD_V), eulerian::V);
            assert_eq!(l.offset(eulerian::FIELD_XI), eulerian::XI);
            assert_eq!(l.per_node(), eulerian::COUNT + rho as usize);
            assert_eq!(l.field("rho"), rho.then_some((eulerian::RHO, 1)));
        }
        let l = Layout::lagrangian();
        assert_eq!(l.field("u"), Some((lagrangian::U, 2)));
        assert_eq!(l.field("v"), Some((lagrangian::V, 2)));
        assert_eq!(l.per_node(), lagrangian::COUNT);
    }
}
