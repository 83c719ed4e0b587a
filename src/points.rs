//! Material points: where the material that started at `X` is now, found by inverting ξ.
use crate::mesh::{Discretization, Mesh};
use crate::model::layout::eulerian::{PHI, XI};
use mpi::topology::SimpleCommunicator;

/// Solves `ξ(x) = X` inside the cells of this rank; `None` if no solid cell holds `X`.
/// Returns `(x, φ(x))`; cells with mean φ below ½ are skipped (the background's ξ is only an
/// extension and may fold).
pub fn locate_local(
    mesh: &Mesh,
    disc: &Discretization,
    u: &[f64],
    target: [f64; 2],
) -> Option<([f64; 2], f64)> {
    let kind = mesh.kind;
    let nn = kind.nodes();
    let (mut n, mut dn) = ([0.0; 4], [[0.0; 2]; 4]);
    let mut best: Option<([f64; 2], f64)> = None;
    for c in 0..mesh.local_cells() {
        let verts = mesh.cell(c);
        let at = |a: usize, i: usize| u[disc.vertex_offset[verts[a]] + i];
        let phi_mean: f64 = (0..nn).map(|a| at(a, PHI)).sum::<f64>() / nn as f64;
        if phi_mean < 0.5 {
            continue;
        }
        let mut xi = [[0.0; 2]; 4];
        for (a, y) in xi.iter_mut().enumerate().take(nn) {
            *y = [at(a, XI), at(a, XI + 1)];
        }
        // the reference coordinates r with Σ N_a(r) ξ_a = X
        let Some(r) = kind.invert(&xi[..nn], target) else { continue };
        kind.shape(r, &mut n, &mut dn);
        let mut x = [0.0; 2];
        let mut phi = 0.0;
        for a in 0..nn {
            let xa = mesh.coords[verts[a]];
            x[0] += n[a] * xa[0];
            x[1] += n[a] * xa[1];
            phi += n[a] * at(a, PHI);
        }
        if best.is_none_or(|(_, p)| phi > p) {
            best = Some((x, phi));
        }
    }
    best
}

/// [`locate_local`] over all ranks: the candidate with the largest φ wins (ties, on shared
/// edges, are averaged). NaN where no rank holds the point in the solid.
pub fn locate(
    world: &SimpleCommunicator,
    mesh: &Mesh,
    disc: &Discretization,
    u: &[f64],
    targets: &[[f64; 2]],
) -> Vec<[f64; 2]> {
    let local: Vec<Option<([f64; 2], f64)>> =
        targets.iter().map(|t| locate_local(mesh, disc, u, *t)).collect();
    let q: Vec<f64> = local.iter().map(|c| c.map_or(-1.0, |(_, p)| p)).collect();
    let qmax = crate::comm::max_all(world, &q);
    let mut mine = vec![0.0; 3 * targets.len()];
    for (i, c) in local.iter().enumerate() {
        if let Some((x, p)) = c {
            if *p >= qmax[i] {
                mine[3 * i] = x[0];
                mine[3 * i + 1] = x[1];
                mine[3 * i + 2] = 1.0;
            }
        }
    }
    let sum = crate::comm::sum_all(world, &mine);
    (0..targets.len())
        .map(|i| {
            let k = sum[3 * i + 2];
            if k > 0.0 && qmax[i] >= 0.0 {
                [sum[3 * i] / k, sum[3 * i + 1] / k]
            } else {
                [f64::NAN, f64::NAN]
            }
        })
        .collect()
}
