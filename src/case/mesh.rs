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
    /// Element shape: `quad` or `tri`. Default: `quad`. Only `quad` is available for now.
    #[serde(default)]
    pub element: Element,
    /// Number of uniform refinement levels (each halves the cell size). Default: 0; 0..=6.
    #[serde(default)]
    pub refine: u32,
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
        if self.element == Element::Tri {
            return Err(CaseError::new(
                format!("{key}.element"),
                "`tri` is not available yet (triangles arrive with interface-driven \
                 refinement); allowed: quad",
            ));
        }
        Ok(())
    }

    /// Cells per direction after refinement.
    pub fn fine_cells(&self) -> [f64; 2] {
        let f = 2f64.powi(self.refine.min(1000) as i32);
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
            "mesh.element: `tri` is not available yet (triangles arrive with interface-driven \
             refinement); allowed: quad"
        );
    }
}
