//! The Lagrangian solver's mesh: the case's single body in its reference configuration, the part
//! of it inside the Eulerian box, with the nodes on a wall clamped; and material points located
//! once in that mesh (reference coordinates never move).
use crate::case::{Body, Case};
use crate::error::Error;
use crate::fem::ogrid::{o_grid, o_grid_counts};
use crate::fem::ElementKind;
use crate::mesh::Mesh;
use crate::petsc::{self, Dm};
use mpi::topology::{Communicator, SimpleCommunicator};

/// What was meshed, for the run log and summary.json.
#[derive(Debug, Clone)]
pub struct BodyInfo {
    pub description: String,
    pub json: serde_json::Value,
}

/// Meshes `bodies[0]` with cells of about the Eulerian (finest) cell size. The case's
/// validation (`crate::case::validate`) has refused what cannot be meshed: several bodies, a disc
/// crossing a wall. A rectangle is
/// clipped to the box: a body extending past a wall (a clamped bar) is meshed up to the wall,
/// and its nodes on the wall get `u = v = 0` (`Mesh::on_boundary` marks exactly those). A disc
/// must lie inside the box and gets an O-grid of quadrilaterals (no degenerate corner cells).
pub fn mesh_body(case: &Case, kind: ElementKind) -> Result<(Mesh, BodyInfo), Error> {
    let (dl, du) = (case.domain.lower, case.domain.upper);
    let h = case.cell_size();
    let hmin = case.min_cell_size();
    match case.bodies[0] {
        Body::Rectangle { lower, upper } => {
            let lo = [lower[0].max(dl[0]), lower[1].max(dl[1])];
            let hi = [upper[0].min(du[0]), upper[1].min(du[1])];
            let cells = [0, 1].map(|k| (((hi[k] - lo[k]) / h[k]).round() as usize).max(1));
            let mut mesh = Mesh::boxed(kind, cells, lo, hi, 0)?;
            // clamp only where the body reaches a wall (Mesh::boxed marks its own whole boundary)
            let tol = 1e-9 * (du[0] - dl[0]).max(du[1] - dl[1]);
            mesh.on_boundary = mesh
                .coords
                .iter()
                .map(|x| (0..2).any(|k| (x[k] - dl[k]).abs() < tol || (x[k] - du[k]).abs() < tol))
                .collect();
            let walls: Vec<&str> = [
                (lo[0] <= dl[0], "x_min"),
                (hi[0] >= du[0], "x_max"),
                (lo[1] <= dl[1], "y_min"),
                (hi[1] >= du[1], "y_max"),
            ]
            .iter()
            .filter(|w| w.0)
            .map(|w| w.1)
            .collect();
            let description = format!(
                "rectangle [{}, {}] x [{}, {}] m, {} x {} cells, clamped at walls: {}",
                lo[0],
                hi[0],
                lo[1],
                hi[1],
                cells[0],
                cells[1],
                if walls.is_empty() { "none".to_string() } else { walls.join(", ") }
            );
            let json = serde_json::json!({"shape": "rectangle", "lower": lo, "upper": hi, "cells": cells, "clamped_walls": walls});
            Ok((mesh, BodyInfo { description, json }))
        }
        Body::Disc { center, radius } => {
            let (n, m) = o_grid_counts(radius, hmin);
            let comm = petsc::comm_world();
            let world = SimpleCommunicator::world();
            let (cells, coords) =
                if world.rank() == 0 { o_grid(center, radius, n, m) } else { (vec![], vec![]) };
            let dm = Dm::plex_from_cells(comm, 4, &cells, &coords)?.distribute()?;
            dm.set_name("mesh")?;
            let mut mesh = Mesh::from_dm(
                dm,
                kind,
                [center[0] - radius, center[1] - radius],
                [center[0] + radius, center[1] + radius],
            )?;
            // a free body: nothing is clamped
            mesh.on_boundary = vec![false; mesh.coords.len()];
            let description = format!("disc centre ({}, {}) radius {radius} m, O-grid of {} cells ({n} x {n} core, {m} rings of {})", center[0], center[1], n * n + 4 * n * m, 4 * n);
            let json = serde_json::json!({"shape": "disc", "center": center, "radius": radius, "cells": n * n + 4 * n * m, "clamped_walls": []});
            Ok((mesh, BodyInfo { description, json }))
        }
    }
}

/// Where a material point sits in the reference mesh: local cell and reference coordinates.
#[derive(Debug, Clone, Copy)]
pub struct Probe {
    pub cell: usize,
    pub r: [f64; 2],
}

/// Finds `target` in this rank's cells (Newton on the isoparametric map).
pub fn locate_local(mesh: &Mesh, target: [f64; 2]) -> Option<Probe> {
    let kind = mesh.kind;
    let nn = kind.nodes();
    let mut xe = [[0.0; 2]; 4];
    for c in 0..mesh.local_cells() {
        mesh.cell_coords(c, &mut xe[..nn]);
        if let Some(r) = kind.invert(&xe[..nn], target) {
            return Some(Probe { cell: c, r });
        }
    }
    None
}

/// Locates every point on every rank; returns this rank's probes and, per point, how many ranks
/// hold it (a point on a partition edge is held by several: their values are averaged). Errors
/// when a point is on no rank (outside the meshed part of the body).
pub fn locate_all(
    world: &SimpleCommunicator,
    mesh: &Mesh,
    points: &[(String, [f64; 2])],
) -> Result<(Vec<Option<Probe>>, Vec<f64>), Error> {
    let probes: Vec<Option<Probe>> = points.iter().map(|p| locate_local(mesh, p.1)).collect();
    let mine: Vec<f64> = probes.iter().map(|p| p.is_some() as i32 as f64).collect();
    let count = crate::comm::sum_all(world, &mine);
    if let Some(i) = count.iter().position(|c| *c == 0.0) {
        return Err(crate::case::points_outside_mesh(i, points[i].1).into());
    }
    Ok((probes, count))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::basis::polygon_area;

    #[test]
    fn o_grid_cells_are_convex_counter_clockwise_and_fill_the_disc() {
        let (r, c) = (0.2, [0.5, 0.4]);
        let (n, m) = o_grid_counts(r, 0.02);
        let (quads, coords) = o_grid(c, r, n, m);
        let at = |v: i32| [coords[2 * v as usize], coords[2 * v as usize + 1]];
        let mut area = 0.0;
        for q in quads.chunks(4) {
            let xe: Vec<[f64; 2]> = q.iter().map(|&v| at(v)).collect();
            // every corner turns left: convex and counter-clockwise
            for k in 0..4 {
                let (a, b, d) = (xe[k], xe[(k + 1) % 4], xe[(k + 2) % 4]);
                let cross = (b[0] - a[0]) * (d[1] - b[1]) - (b[1] - a[1]) * (d[0] - b[0]);
                assert!(cross > 0.0, "cell {q:?} not convex/ccw");
            }
            area += polygon_area(&xe);
        }
        // the cells tile the polygon of the rim vertices (the last 4n, counter-clockwise) ...
        let rim: Vec<[f64; 2]> = (coords.len() / 2 - 4 * n..coords.len() / 2).map(|v| at(v as i32)).collect();
        let rim_area = polygon_area(&rim);
        assert!((area - rim_area).abs() < 1e-12, "{area} vs {rim_area}");
        // ... which lie on the circle
        assert!(rim.iter().all(|x| ((x[0] - c[0]).hypot(x[1] - c[1]) - r).abs() < 1e-14));
        assert!((area / (std::f64::consts::PI * r * r) - 1.0).abs() < 0.01);
    }
}
