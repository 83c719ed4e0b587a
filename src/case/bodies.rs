//! `bodies:`: the shapes whose union is the solid's initial configuration.

use super::*;

/// One shape of the solid's initial configuration (the solid is the union of all bodies).
/// A body may extend past the domain (a bar clamped by the wall), but not lie entirely outside.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Body {
    /// A disc.
    Disc {
        /// Centre of the disc, in m. Required; finite.
        center: [f64; 2],
        /// Radius of the disc, in m. Required; finite and > 0.
        radius: f64,
    },
    /// An axis-aligned rectangle.
    Rectangle {
        /// Lower-left corner, in m. Required; finite.
        lower: [f64; 2],
        /// Upper-right corner, in m. Required; finite and > `lower` componentwise.
        upper: [f64; 2],
    },
}

impl Body {
    /// The body's kind as written in the case file (`disc`, `rectangle`).
    pub fn kind(&self) -> &'static str {
        match self {
            Body::Disc { .. } => "disc",
            Body::Rectangle { .. } => "rectangle",
        }
    }

    /// Axis-aligned bounding box `(lower, upper)` of the body, in m.
    pub fn bounding_box(&self) -> ([f64; 2], [f64; 2]) {
        match *self {
            Body::Disc { center, radius } => {
                ([center[0] - radius, center[1] - radius], [center[0] + radius, center[1] + radius])
            }
            Body::Rectangle { lower, upper } => (lower, upper),
        }
    }

    /// Whether the body's interior overlaps the open box (lower, upper).
    pub fn overlaps_box(&self, lower: [f64; 2], upper: [f64; 2]) -> bool {
        match *self {
            Body::Disc { center, radius } => {
                let q = [
                    center[0].clamp(lower[0].min(upper[0]), upper[0].max(lower[0])),
                    center[1].clamp(lower[1].min(upper[1]), upper[1].max(lower[1])),
                ];
                (center[0] - q[0]).hypot(center[1] - q[1]) < radius
            }
            Body::Rectangle { lower: bl, upper: bu } => (0..2).all(|k| bl[k] < upper[k] && bu[k] > lower[k]),
        }
    }

    /// Checks the body's size and that it overlaps the domain. `key` is e.g. `bodies[1]`.
    pub fn validate(&self, key: &str, domain: &Domain) -> Result<(), CaseError> {
        let key = format!("{key}.{}", self.kind());
        match *self {
            Body::Disc { center, radius } => {
                check_finite_pt(&format!("{key}.center"), center)?;
                check_positive(&format!("{key}.radius"), radius)?;
            }
            Body::Rectangle { lower, upper } => {
                check_finite_pt(&format!("{key}.lower"), lower)?;
                check_finite_pt(&format!("{key}.upper"), upper)?;
                check_above(&format!("{key}.upper"), upper, &format!("{key}.lower"), lower)?;
            }
        }
        if !self.overlaps_box(domain.lower, domain.upper) {
            let what = match *self {
                Body::Disc { center, radius } => {
                    format!("disc with center {} and radius {}", fmt_pt(center), fmt_num(radius))
                }
                Body::Rectangle { lower, upper } => {
                    format!("rectangle from {} to {}", fmt_pt(lower), fmt_pt(upper))
                }
            };
            return Err(CaseError::new(
                key,
                format!(
                    "the {what} lies entirely outside the domain {} .. {}; a body must overlap \
                     the domain (it may extend past its boundary)",
                    fmt_pt(domain.lower),
                    fmt_pt(domain.upper)
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;

    #[test]
    fn bodies_outside_the_domain() {
        assert_eq!(
            err(VALID, &["bodies.0.disc.center=[1.5, 0.5]", "bodies.0.disc.radius=0.4"]),
            "bodies[0].disc: the disc with center [1.5, 0.5] and radius 0.4 lies entirely outside \
             the domain [0, 0] .. [1, 1]; a body must overlap the domain (it may extend past its \
             boundary)"
        );
        assert_eq!(
            err(VALID, &["bodies.1.rectangle={lower: [-1, 0.2], upper: [0, 0.4]}"]),
            "bodies[1].rectangle: the rectangle from [-1, 0.2] to [0, 0.4] lies entirely outside \
             the domain [0, 0] .. [1, 1]; a body must overlap the domain (it may extend past its \
             boundary)"
        );
        // Outside near a corner, although its bounding box overlaps.
        assert!(err(VALID, &["bodies.0.disc={center: [1.3, 1.3], radius: 0.4}"])
            .starts_with("bodies[0].disc: the disc"));
        // Partly outside (a bar clamped in the wall) is fine.
        let c = parse(
            VALID,
            "t",
            &s(&[
                "bodies.1.rectangle={lower: [-0.2, 0.4], upper: [0.6, 0.6]}",
                "bodies.0.disc.center=[1.0, 0.5]",
            ]),
        )
        .unwrap();
        assert_eq!(c.bodies.len(), 2);
    }
}
