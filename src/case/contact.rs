//! `contact:`: solid–wall contact.

use super::*;

/// A wall of the box, for [`Contact::walls`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wall {
    /// `x = domain.lower[0]`.
    Left,
    /// `x = domain.upper[0]`.
    Right,
    /// `y = domain.lower[1]`.
    Bottom,
    /// `y = domain.upper[1]`.
    Top,
}

fn all_walls() -> Vec<Wall> {
    vec![Wall::Left, Wall::Right, Wall::Bottom, Wall::Top]
}

/// Solid–wall contact: a body force `(H ρ_s / J) k (d_c − d)₊ n` on the solid's mass within the
/// distance `d_c` of each listed wall (`d` the distance from the wall, `n` its inward normal).
/// It derives from the potential `½ k (d_c − d)₊²` per unit mass, which the diagnostics count
/// as `contact_energy`. A material point arriving at speed v stops `v / √k` inside the range; a
/// body of mass M per unit depth arriving over a contact width b stops at a depth of about
/// `(3 M v² / (ρ_s k b))^{1/3}` (the high ball of tests/cases: 0.035 m estimated, 0.034 m
/// measured), which should stay well inside `d_c`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Range d_c of the repulsion, in m. Required; > 0 and less than half the box in each
    /// direction normal to a listed wall. About 2 interface widths keeps the diffuse interface
    /// off the last cell.
    pub distance: f64,
    /// Stiffness k, in 1/s² (an acceleration per metre of penetration). Required; > 0.
    pub stiffness: f64,
    /// The walls that repel: any of `left`, `right`, `bottom`, `top`, each at most once.
    /// Optional; default: all four.
    #[serde(default = "all_walls")]
    pub walls: Vec<Wall>,
}

impl Contact {
    /// Checks `distance` > 0 and below half the box normal to each wall, `stiffness` > 0,
    /// `walls` non-empty without repeats, and that no body starts inside a listed wall's range
    /// (it would be pushed from the first step). `key` is `contact`.
    pub fn validate(&self, key: &str, domain: &Domain, bodies: &[Body]) -> Result<(), CaseError> {
        check_positive(&format!("{key}.distance"), self.distance)?;
        check_positive(&format!("{key}.stiffness"), self.stiffness)?;
        if self.walls.is_empty() {
            return Err(CaseError::new(
                format!("{key}.walls"),
                "an empty list is not allowed; give at least one of left, right, bottom, top, or \
                 leave `walls` out for all four",
            ));
        }
        for (i, w) in self.walls.iter().enumerate() {
            if self.walls[..i].contains(w) {
                return Err(CaseError::new(
                    format!("{key}.walls[{i}]"),
                    format!("{} is not allowed; it is listed twice; each wall at most once", wall_name(*w)),
                ));
            }
            let d = match w {
                Wall::Left | Wall::Right => 0,
                Wall::Bottom | Wall::Top => 1,
            };
            let half = 0.5 * (domain.upper[d] - domain.lower[d]);
            if self.distance >= half {
                return Err(CaseError::new(
                    format!("{key}.distance"),
                    format!(
                        "{} is not allowed; the {} wall's range must stay below half the box, {}",
                        fmt_num(self.distance),
                        wall_name(*w),
                        fmt_num(half)
                    ),
                ));
            }
            for (b, body) in bodies.iter().enumerate() {
                let (lo, hi) = body.bounding_box();
                let gap = match w {
                    Wall::Left => lo[0] - domain.lower[0],
                    Wall::Right => domain.upper[0] - hi[0],
                    Wall::Bottom => lo[1] - domain.lower[1],
                    Wall::Top => domain.upper[1] - hi[1],
                };
                // a body that ends exactly where the range begins is allowed (round-off aside)
                if gap < self.distance * (1.0 - 1e-9) {
                    let (wall, d) = (wall_name(*w), fmt_num(self.distance));
                    let why = if gap <= 0.0 {
                        format!("{d} is not allowed; bodies[{b}] reaches the {wall} wall, so the repulsion would push it from the first step; leave the {wall} wall out of `{key}.walls`")
                    } else {
                        let g = fmt_num(gap);
                        format!("{d} is not allowed; bodies[{b}] starts {g} from the {wall} wall, inside its range, and would be pushed from the first step; list only the walls the solid will meet in `{key}.walls`, or give a range below {g}")
                    };
                    return Err(CaseError::new(format!("{key}.distance"), why));
                }
            }
        }
        Ok(())
    }
}

fn wall_name(w: Wall) -> &'static str {
    match w {
        Wall::Left => "left",
        Wall::Right => "right",
        Wall::Bottom => "bottom",
        Wall::Top => "top",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;

    #[test]
    fn contact_parses_with_all_walls_by_default() {
        let c = parse(MECH_MINIMAL, "c", &s(&["contact={distance: 0.1, stiffness: 1e5}"])).unwrap();
        let k = c.contact.as_ref().unwrap();
        assert_eq!((k.distance, k.stiffness), (0.1, 1e5));
        assert_eq!(k.walls, vec![Wall::Left, Wall::Right, Wall::Bottom, Wall::Top]);
        let r = k.repulsion(&c.domain);
        // on the bottom wall of the unit box: k d_c upwards
        assert_eq!(r.acceleration([0.5, 0.0]), [0.0, 1e4]);
        let c = parse(MECH_MINIMAL, "c", &s(&["contact={distance: 0.1, stiffness: 1e5, walls: [bottom]}"]))
            .unwrap();
        assert_eq!(c.contact.as_ref().unwrap().walls, vec![Wall::Bottom]);
        assert!(c.to_yaml().contains("contact:"), "{}", c.to_yaml());
        assert_eq!(parse(MECH_MINIMAL, "c", &[]).unwrap().contact, None);
        assert_eq!(parse(MECH_MINIMAL, "c", &[]).unwrap().solver.wall_values, WallValues::Galerkin);
        let c = parse(MECH_MINIMAL, "c", &s(&["solver.wall_values=exact"])).unwrap();
        assert_eq!(c.solver.wall_values, WallValues::Exact);
    }

    #[test]
    fn bad_contact_is_refused_with_the_key_and_what_is_allowed() {
        let e = |set: &str| err(MECH_MINIMAL, &[set]);
        assert_eq!(
            e("contact={distance: 0, stiffness: 1e5}"),
            "contact.distance: 0 is not allowed; must be > 0"
        );
        assert_eq!(
            e("contact={distance: 0.1, stiffness: -1}"),
            "contact.stiffness: -1 is not allowed; must be > 0"
        );
        assert_eq!(
            e("contact={distance: 0.5, stiffness: 1e5, walls: [left]}"),
            "contact.distance: 0.5 is not allowed; the left wall's range must stay below half the box, 0.5"
        );
        assert_eq!(
            e("contact={distance: 0.1, stiffness: 1e5, walls: [bottom, bottom]}"),
            "contact.walls[1]: bottom is not allowed; it is listed twice; each wall at most once"
        );
        assert!(e("contact={distance: 0.1, stiffness: 1e5, walls: []}")
            .starts_with("contact.walls: an empty list is not allowed"));
        // the disc of MECH_MINIMAL spans [0.3, 0.7]²: 0.3 from every wall
        assert_eq!(
            e("contact={distance: 0.35, stiffness: 1e5, walls: [bottom, top]}"),
            "contact.distance: 0.35 is not allowed; bodies[0] starts 0.3 from the bottom wall, inside its range, and would be pushed from the first step; list only the walls the solid will meet in `contact.walls`, or give a range below 0.3"
        );
        assert!(parse(MECH_MINIMAL, "c", &s(&["contact={distance: 0.29, stiffness: 1e5}"])).is_ok());
        // MECH's bar spans x ∈ [0.2, 1.0] of a 1.2 m box; a body reaching a wall is named so
        assert_eq!(
            err(MECH, &["bodies.0.rectangle.lower=[0.0, 0.4]", "contact={distance: 0.05, stiffness: 1e5, walls: [left]}"]),
            "contact.distance: 0.05 is not allowed; bodies[0] reaches the left wall, so the repulsion would push it from the first step; leave the left wall out of `contact.walls`"
        );
        assert_eq!(
            e("contact={distance: 0.1, stiffness: 1e5, walls: [floor]}"),
            "contact.walls[0]: unknown value `floor`; allowed: left, right, bottom, top"
        );
        assert_eq!(e("contact={distance: 0.1}"), "contact.stiffness: required key is missing");
        assert!(
            e("contact.range=0.1").starts_with("contact.range: unknown key `range`"),
            "{}",
            e("contact.range=0.1")
        );
        assert_eq!(
            e("solver.wall_values=free"),
            "solver.wall_values: unknown value `free`; allowed: galerkin, exact"
        );
        assert!(
            err(VALID, &["contact={distance: 0.1, stiffness: 1e5}"])
                .starts_with("contact: only for the solid-mechanics problem"),
            "{}",
            err(VALID, &["contact={distance: 0.1, stiffness: 1e5}"])
        );
    }
}
