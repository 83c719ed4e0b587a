//! `mesh:`: the structured mesh of the box, its limits and element shape.

use super::*;

/// Largest number of cells per direction before refinement.
pub const MAX_CELLS: u32 = 4096;

/// Largest number of uniform refinement levels.
pub const MAX_REFINE: u32 = 6;

/// Element shape of the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Element {
    /// Quadrilaterals (Q1).
    #[default]
    Quad,
    /// Triangles (P1). Accepted by the schema, rejected by [`Case::validate`] for now.
    Tri,
}

/// The structured mesh of the box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    /// Number of cells per direction before refinement (dimensionless). Required; each in
    /// 1..=4096.
    pub cells: [u32; 2],
    /// Element shape: `quad` (Q1). Default: `quad`. `tri` is refused (reserved; the adaptive route
    /// is the quadtree, formulation §10).
    #[serde(default)]
    pub element: Element,
    /// Number of uniform refinement levels (each halves the cell size). Default: 0; 0..=6.
    #[serde(default)]
    pub refine: u32,
    /// Interface-driven adaptive refinement: adapted at t = 0 to the initial interface, then
    /// re-adapted as it moves. Optional; not together with `refine` > 0. Absent: the uniform mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adapt: Option<Adapt>,
}

/// Largest number of adaptive refinement levels.
pub const MAX_ADAPT_LEVELS: u32 = 8;

/// Default and largest `mesh.adapt.max_cells`.
pub const DEFAULT_ADAPT_MAX_CELLS: u64 = 2_000_000;
pub const MAX_ADAPT_MAX_CELLS: u64 = 50_000_000;

/// `mesh.adapt`: a 2:1-balanced quadtree over the base grid `mesh.cells`, refined to `levels`
/// around the interface (and optionally the solid's interior and named regions), built at t = 0
/// and rebuilt, with the state transferred onto it, when the interface nears its band's edge or
/// every `interval`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adapt {
    /// The finest level (each level halves the cell size) in the interface band (dimensionless).
    /// Required; 1..=8.
    pub levels: u32,
    /// Width of the band around the interface kept at the finest level, in finest cells
    /// (dimensionless). Default: 4; at least 1 and at least the initial interface width in finest
    /// cells.
    #[serde(default = "default_buffer")]
    pub buffer: u32,
    /// The interface is where `eps < φ < 1 − eps` (dimensionless). Default: 0.001 (the transfer
    /// injects where cells coarsen, which changes ∫φ by about what the coarsened cells' φ
    /// differs from 0 or 1: 8e-4 of the disc's volume per turn of rotate_disc_adapt at 0.01,
    /// 6e-5 at 0.001); in (0, 0.5).
    #[serde(default = "default_eps")]
    pub eps: f64,
    /// The level of the solid's interior (`φ ≥ 1 − eps`), if it is refined (dimensionless).
    /// Optional; 1..=`levels`. Default: the base level (0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interior_level: Option<u32>,
    /// Largest number of cells accepted: the base cells × 4^`levels` (the mesh if every cell
    /// were refined) must not exceed it (dimensionless). Default: 2000000; 1..=50000000.
    #[serde(default = "default_max_cells")]
    pub max_cells: u64,
    /// Whether the band around the interface is refined to `levels` (switch). Default: true;
    /// false refines only `interior_level` and `regions` (a fixed tree, e.g. for a
    /// manufactured solution).
    #[serde(default = "super::default_true")]
    pub interface: bool,
    /// Whether the mesh is re-adapted whenever the interface comes within half the `buffer` of
    /// its band's edge, checked after every step (switch). Default: the value of `interface`;
    /// needs `interface`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follow: Option<bool>,
    /// Re-adapt every `interval` of simulated time as well (s). Optional; > 0. Adaptations at
    /// fixed times keep BDF2 second order (its history is transferred with the state).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interval: Option<f64>,
    /// Rectangles refined to their own level whatever the phase field. Default: none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<AdaptRegion>,
}

/// `mesh.adapt.regions[k]`: a rectangle of the domain kept at `level`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptRegion {
    /// Lower-left corner (m). Required; below `upper` in x and y.
    pub lower: [f64; 2],
    /// Upper-right corner (m). Required.
    pub upper: [f64; 2],
    /// Refinement level inside (dimensionless). Required; 1..=`mesh.adapt.levels`.
    pub level: u32,
}

fn default_buffer() -> u32 {
    4
}

fn default_eps() -> f64 {
    0.001
}

fn default_max_cells() -> u64 {
    DEFAULT_ADAPT_MAX_CELLS
}

impl Adapt {
    /// Checks the ranges that do not depend on the rest of the case. `key` is `mesh.adapt`;
    /// `cells` the base grid.
    pub fn validate(&self, key: &str, cells: [u32; 2]) -> Result<(), CaseError> {
        if !(1..=MAX_ADAPT_LEVELS).contains(&self.levels) {
            return Err(CaseError::new(
                format!("{key}.levels"),
                format!("{} is not allowed; must be in 1..={MAX_ADAPT_LEVELS}", self.levels),
            ));
        }
        if !(1..=MAX_ADAPT_MAX_CELLS).contains(&self.max_cells) {
            return Err(CaseError::new(
                format!("{key}.max_cells"),
                format!("{} is not allowed; must be in 1..={MAX_ADAPT_MAX_CELLS}", self.max_cells),
            ));
        }
        let full = cells[0] as u64 * cells[1] as u64 * (1u64 << (2 * self.levels));
        if full > self.max_cells {
            return Err(CaseError::new(
                format!("{key}.max_cells"),
                format!(
                    "the mesh may have up to {full} cells ({} × {} base cells × 4^{}), more than \
                     {key}.max_cells = {}; lower {key}.levels or mesh.cells, or raise \
                     {key}.max_cells (at most {MAX_ADAPT_MAX_CELLS})",
                    cells[0], cells[1], self.levels, self.max_cells
                ),
            ));
        }
        if self.buffer < 1 {
            return Err(CaseError::new(
                format!("{key}.buffer"),
                format!("{} is not allowed; must be at least 1 (finest cells)", self.buffer),
            ));
        }
        if !(self.eps > 0.0 && self.eps < 0.5) {
            return Err(CaseError::new(
                format!("{key}.eps"),
                format!("{} is not allowed; must be in (0, 0.5)", self.eps),
            ));
        }
        if let Some(l) = self.interior_level {
            if !(1..=self.levels).contains(&l) {
                return Err(CaseError::new(
                    format!("{key}.interior_level"),
                    format!("{l} is not allowed; must be in 1..={} ({key}.levels)", self.levels),
                ));
            }
        }
        if self.follow == Some(true) && !self.interface {
            return Err(CaseError::new(
                format!("{key}.follow"),
                format!("true is not allowed with {key}.interface = false (there is no band to follow)"),
            ));
        }
        if let Some(dt) = self.interval {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(CaseError::new(
                    format!("{key}.interval"),
                    format!("{dt} is not allowed; must be a positive time (s)"),
                ));
            }
        }
        for (k, r) in self.regions.iter().enumerate() {
            let rk = format!("{key}.regions[{k}]");
            if !(1..=self.levels).contains(&r.level) {
                return Err(CaseError::new(
                    format!("{rk}.level"),
                    format!("{} is not allowed; must be in 1..={} ({key}.levels)", r.level, self.levels),
                ));
            }
            let finite = r.lower.iter().chain(&r.upper).all(|x| x.is_finite());
            if !(finite && r.lower[0] < r.upper[0] && r.lower[1] < r.upper[1]) {
                return Err(CaseError::new(
                    rk,
                    format!(
                        "lower {:?} and upper {:?} are not allowed; lower must be below upper in x and y",
                        r.lower, r.upper
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Whether the mesh follows the interface (re-adapts when it nears its band's edge).
    pub fn follows(&self) -> bool {
        self.follow.unwrap_or(self.interface)
    }

    /// The marking parameters of [`crate::amr::mark()`].
    pub fn mark_params(&self) -> crate::amr::MarkParams {
        crate::amr::MarkParams {
            levels: self.levels as u8,
            eps_a: self.eps,
            buffer: self.buffer,
            interior_level: self.interior_level.map(|l| l as u8),
            interface: self.interface,
            regions: self
                .regions
                .iter()
                .map(|r| crate::amr::Region { lower: r.lower, upper: r.upper, level: r.level as u8 })
                .collect(),
        }
    }
}

impl Mesh {
    /// Checks cell counts, refinement levels and the element. `key` is `mesh`.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        for (i, &n) in self.cells.iter().enumerate() {
            if !(1..=MAX_CELLS).contains(&n) {
                return Err(CaseError::new(
                    format!("{key}.cells[{i}]"),
                    format!("{n} is not allowed; must be in 1..={MAX_CELLS}"),
                ));
            }
        }
        if self.refine > MAX_REFINE {
            return Err(CaseError::new(
                format!("{key}.refine"),
                format!("{} is not allowed; must be in 0..={MAX_REFINE}", self.refine),
            ));
        }
        if let Some(a) = &self.adapt {
            if self.refine > 0 {
                return Err(CaseError::new(
                    format!("{key}.adapt"),
                    format!(
                        "is not allowed together with {key}.refine = {} (both set the finest cell); \
                         give the finest level as {key}.adapt.levels and remove {key}.refine",
                        self.refine
                    ),
                ));
            }
            a.validate(&format!("{key}.adapt"), self.cells)?;
        }
        if self.element == Element::Tri {
            return Err(CaseError::new(
                format!("{key}.element"),
                "`tri` is not available: the element is the Q1 quadrilateral, and adaptive \
                 meshes are quadtrees with hanging vertices (mesh.adapt); allowed: quad",
            ));
        }
        Ok(())
    }

    /// Cells per direction of the finest cell size (after uniform refinement, or at the finest
    /// adaptive level).
    pub fn fine_cells(&self) -> [f64; 2] {
        let levels = self.adapt.as_ref().map_or(self.refine, |a| a.levels);
        let f = 2f64.powi(levels.min(1000) as i32);
        [self.cells[0] as f64 * f, self.cells[1] as f64 * f]
    }
}

#[cfg(test)]
mod tests {
    use crate::case::test_cases::*;

    #[test]
    fn tri_is_rejected() {
        assert_eq!(
            err(&VALID.replace("element: quad", "element: tri"), &[]),
            "mesh.element: `tri` is not available: the element is the Q1 quadrilateral, and \
             adaptive meshes are quadtrees with hanging vertices (mesh.adapt); allowed: quad"
        );
    }

    const ADAPT: &str = "mesh.adapt={levels: 2, buffer: 4, eps: 0.01}";

    #[test]
    fn adapt_is_accepted_and_sets_the_finest_cell() {
        let c = crate::case::parse(&VALID.replace("refine: 1", "refine: 0"), "test", &s(&[ADAPT]));
        let c = c.expect("valid");
        let a = c.mesh.adapt.as_ref().expect("adapt");
        assert_eq!((a.levels, a.buffer, a.max_cells), (2, 4, 2_000_000));
        assert_eq!(c.mesh.fine_cells(), [128.0, 128.0]);
        assert!(c.to_yaml().contains("adapt:"), "{}", c.to_yaml());
    }

    fn adapt_err(set: &str) -> String {
        err(&VALID.replace("refine: 1", "refine: 0"), &[ADAPT, set])
    }

    #[test]
    fn adapt_refusals_name_the_key_and_the_range() {
        assert_eq!(adapt_err("mesh.adapt.levels=0"), "mesh.adapt.levels: 0 is not allowed; must be in 1..=8");
        assert_eq!(adapt_err("mesh.adapt.levels=9"), "mesh.adapt.levels: 9 is not allowed; must be in 1..=8");
        assert_eq!(
            adapt_err("mesh.adapt.eps=0.5"),
            "mesh.adapt.eps: 0.5 is not allowed; must be in (0, 0.5)"
        );
        assert_eq!(adapt_err("mesh.adapt.eps=0"), "mesh.adapt.eps: 0 is not allowed; must be in (0, 0.5)");
        assert_eq!(
            adapt_err("mesh.adapt.buffer=0"),
            "mesh.adapt.buffer: 0 is not allowed; must be at least 1 (finest cells)"
        );
        assert_eq!(
            adapt_err("mesh.adapt.interior_level=3"),
            "mesh.adapt.interior_level: 3 is not allowed; must be in 1..=2 (mesh.adapt.levels)"
        );
        assert!(adapt_err("mesh.adapt.levels=8").starts_with(
            "mesh.adapt.max_cells: the mesh may have up to 67108864 cells (32 × 32 base cells × 4^8), \
             more than mesh.adapt.max_cells = 2000000"
        ));
        assert!(adapt_err("mesh.adapt.colour=1").starts_with("mesh.adapt.colour: unknown key"));
        assert_eq!(
            adapt_err("mesh.adapt.interval=0"),
            "mesh.adapt.interval: 0 is not allowed; must be a positive time (s)"
        );
        assert_eq!(
            adapt_err("mesh.adapt={levels: 2, interface: false, follow: true}"),
            "mesh.adapt.follow: true is not allowed with mesh.adapt.interface = false (there is no band to follow)"
        );
        assert_eq!(
            adapt_err("mesh.adapt.regions=[{lower: [0.1, 0.1], upper: [0.2, 0.3], level: 3}]"),
            "mesh.adapt.regions[0].level: 3 is not allowed; must be in 1..=2 (mesh.adapt.levels)"
        );
        assert_eq!(
            adapt_err("mesh.adapt.regions=[{lower: [0.1, 0.4], upper: [0.2, 0.3], level: 1}]"),
            "mesh.adapt.regions[0]: lower [0.1, 0.4] and upper [0.2, 0.3] are not allowed; lower must be below upper in x and y"
        );
    }

    #[test]
    fn adapt_follows_the_interface_unless_told_otherwise() {
        let parse = |set: &str| {
            crate::case::parse(&VALID.replace("refine: 1", "refine: 0"), "test", &s(&[ADAPT, set]))
                .expect("valid")
                .mesh
                .adapt
                .expect("adapt")
        };
        assert!(parse("mesh.adapt.buffer=4").follows());
        assert!(!parse("mesh.adapt.follow=false").follows());
        let fixed = parse("mesh.adapt={levels: 1, interface: false, regions: [{lower: [0.1, 0.1], upper: [0.5, 0.5], level: 1}]}");
        assert!(!fixed.follows());
        let m = fixed.mark_params();
        assert!(!m.interface);
        assert_eq!(m.regions, vec![crate::amr::Region { lower: [0.1, 0.1], upper: [0.5, 0.5], level: 1 }]);
        // the default band is 0.001 < φ < 0.999
        assert_eq!(parse("mesh.adapt={levels: 2}").eps, 0.001);
    }

    #[test]
    fn adapt_band_narrower_than_the_interface_is_refused() {
        // width_cells 1.5 (in finest cells): a buffer of 1 is narrower.
        assert_eq!(
            adapt_err("mesh.adapt.buffer=1"),
            "mesh.adapt.buffer: 1 is not allowed; the band must be at least as wide as the initial \
             interface, 1.500 finest cells (phase_field width / finest cell size): give at least 2"
        );
    }

    #[test]
    fn adapt_and_refine_together_are_refused() {
        assert_eq!(
            err(VALID, &[ADAPT]),
            "mesh.adapt: is not allowed together with mesh.refine = 1 (both set the finest cell); \
             give the finest level as mesh.adapt.levels and remove mesh.refine"
        );
    }
}
