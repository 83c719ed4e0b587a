//! What a method refuses of a case that is valid otherwise: the checks the run made only when it
//! built its mesh (issue 16, item 6). They run in [`Case::validate`], so `rmt-petsc check` and
//! the run refuse the same cases with the same message, before anything is allocated.
//!
//! Checks that depend on the number of ranks (a mesh with fewer cells than ranks) stay in the
//! methods' set-up: `check` does not know how many ranks a run will have.

use super::*;
use crate::fem::ogrid::{inside_convex, o_grid_rim};

/// The Lagrangian reference solver's refusals (`solver.method: lagrangian`): one body, inside
/// the box if it is a disc, no wall contact, no free fall, material points in the meshed body.
/// Nothing for the Eulerian method (its refusals are the sections' own checks).
pub(super) fn for_method(case: &Case) -> Result<(), CaseError> {
    if case.solver.method != Method::Lagrangian || case.material.is_none() {
        return Ok(());
    }
    if case.contact.is_some() {
        return Err(CaseError::new(
            "contact",
            "not modelled by solver.method: lagrangian (its mesh is the body, which it does not \
             bring near a wall, so a bouncing ball is not supported); remove `contact` or use the \
             eulerian method",
        ));
    }
    if case.bodies.len() != 1 {
        return Err(CaseError::new(
            "bodies",
            format!(
                "{} bodies given; solver.method: lagrangian meshes exactly one body (use the \
                 eulerian method for several)",
                case.bodies.len()
            ),
        ));
    }
    let (dl, du) = (case.domain.lower, case.domain.upper);
    let clamped = match case.bodies[0] {
        Body::Rectangle { lower, upper } => {
            let lo = [lower[0].max(dl[0]), lower[1].max(dl[1])];
            let hi = [upper[0].min(du[0]), upper[1].min(du[1])];
            if !(hi[0] > lo[0] && hi[1] > lo[1]) {
                return Err(CaseError::new(
                    "bodies[0].rectangle",
                    "no part of it lies inside the domain; nothing to mesh",
                ));
            }
            // the mesh's nodes on a wall are clamped (the tolerance of `lagrangian::body`)
            let tol = 1e-9 * (du[0] - dl[0]).max(du[1] - dl[1]);
            (0..2).any(|k| lo[k] - dl[k] < tol || du[k] - hi[k] < tol)
        }
        Body::Disc { center, radius } => {
            if (0..2).any(|k| center[k] - radius < dl[k] || center[k] + radius > du[k]) {
                return Err(CaseError::new(
                    "bodies[0].disc",
                    format!(
                        "the disc (centre ({}, {}), radius {radius}) crosses a wall; \
                         solver.method: lagrangian meshes a disc only when it lies inside the \
                         domain",
                        center[0], center[1]
                    ),
                ));
            }
            false
        }
    };
    if !clamped && case.gravity.is_some_and(|g| g != [0.0, 0.0]) {
        return Err(CaseError::new(
            "solver.method",
            "lagrangian: bodies[0] touches no wall and gravity is on, so it falls until it meets \
             a wall, and contact with the walls is not modelled by the Lagrangian solver (the \
             bouncing-ball scene is not supported); use the eulerian method, or clamp the body \
             by letting it extend past a wall",
        ));
    }
    // A rectangle's mesh is the rectangle clipped to the box, where the points already are
    // (`Point::validate`); a disc's is the polygon of its O-grid's rim, inside the circle.
    if let Body::Disc { center, radius } = case.bodies[0] {
        let rim = o_grid_rim(center, radius, case.min_cell_size());
        for (i, p) in case.points.iter().enumerate() {
            if !inside_convex(&rim, p.at, 1e-12 * radius) {
                return Err(points_outside_mesh(i, p.at));
            }
        }
    }
    Ok(())
}

/// A material point outside the Lagrangian mesh of `bodies[0]` (the run's own check after it
/// located the points in its mesh gives the same message).
pub fn points_outside_mesh(i: usize, at: [f64; 2]) -> CaseError {
    CaseError::new(
        format!("points[{i}].at"),
        format!(
            "({}, {}) is not in the meshed body (solver.method: lagrangian meshes the part of \
             bodies[0] inside the domain; a disc as the polygon of its O-grid's rim)",
            at[0], at[1]
        ),
    )
}

#[cfg(test)]
mod tests {
    use crate::case::test_cases::*;
    use crate::case::*;

    #[test]
    fn lagrangian_refusals_are_case_errors() {
        let lag = "solver.method=lagrangian";
        assert_eq!(
            err(MECH, &[lag, "contact={distance: 0.05, stiffness: 1}"]),
            "contact: not modelled by solver.method: lagrangian (its mesh is the body, which it \
             does not bring near a wall, so a bouncing ball is not supported); remove `contact` \
             or use the eulerian method"
        );
        assert_eq!(
            err(MECH, &[lag]),
            "bodies: 2 bodies given; solver.method: lagrangian meshes exactly one body (use the \
             eulerian method for several)"
        );
        let one = "bodies=[{rectangle: {lower: [0.2, 0.4], upper: [1.0, 0.6]}}]";
        let no_disc = "points=[{name: tip, at: [0.95, 0.5]}]";
        assert_eq!(
            err(MECH, &[lag, one, no_disc]),
            "solver.method: lagrangian: bodies[0] touches no wall and gravity is on, so it falls \
             until it meets a wall, and contact with the walls is not modelled by the Lagrangian \
             solver (the bouncing-ball scene is not supported); use the eulerian method, or clamp \
             the body by letting it extend past a wall"
        );
        // clamped in the left wall, or no gravity: accepted
        let clamped = "bodies=[{rectangle: {lower: [-0.1, 0.4], upper: [1.0, 0.6]}}]";
        let drives = "drives=[]";
        assert!(parse(MECH, "m", &s(&[lag, clamped, no_disc, drives])).is_ok());
        assert!(parse(MECH, "m", &s(&[lag, one, no_disc, "gravity=null"])).is_ok());
        let disc = "bodies=[{disc: {center: [0.6, 0.5], radius: 0.55}}]";
        assert_eq!(
            err(MECH, &[lag, disc, "points=[]", "drives=[]", "gravity=null", "mesh.cells=[24, 24]"]),
            "bodies[0].disc: the disc (centre (0.6, 0.5), radius 0.55) crosses a wall; \
             solver.method: lagrangian meshes a disc only when it lies inside the domain"
        );
        // inside the circle, outside the polygon of the O-grid's rim (between two rim vertices)
        let disc = "bodies=[{disc: {center: [0.6, 0.5], radius: 0.2}}]";
        let rim = crate::fem::ogrid::o_grid_rim([0.6, 0.5], 0.2, 1.0 / 40.0);
        let (a, b) = (rim[0], rim[1]);
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let out = [0.6 + (mid[0] - 0.6) * 1.001, 0.5 + (mid[1] - 0.5) * 1.001];
        let pin = [0.6 + (mid[0] - 0.6) * 0.999, 0.5 + (mid[1] - 0.5) * 0.999];
        let base = [lag, disc, "drives=[]", "gravity=null"];
        let at = |p: [f64; 2]| format!("points=[{{name: p, at: [{:?}, {:?}]}}]", p[0], p[1]);
        let mut sets: Vec<String> = s(&base);
        sets.push(at(out));
        let e = parse(MECH, "m", &sets).unwrap_err().to_string();
        assert!(e.starts_with("points[0].at: (") && e.contains("is not in the meshed body"), "{e}");
        sets.pop();
        sets.push(at(pin));
        assert!(parse(MECH, "m", &sets).is_ok());
        // the Eulerian method takes all of them
        assert!(parse(MECH, "m", &s(&["contact={distance: 0.05, stiffness: 1}"])).is_ok());
    }
}
