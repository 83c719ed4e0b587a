//! The O-grid of a disc (the Lagrangian solver's mesh of a disc body): quadrilaterals with no
//! degenerate corner cells. Pure geometry, so that the case's validation can tell whether a
//! material point lies in the meshed part of a disc (`crate::case::validate`).

/// Cells of the O-grid: an `n × n` core square of half-side `r/2` and `m` rings, so that the
/// cells are about `h` (the rim cells `π r/(2n)` ≈ 1.6 h wide).
pub fn o_grid_counts(radius: f64, h: f64) -> (usize, usize) {
    let n = ((radius / h).round() as usize).max(2);
    // the rings span 0.29 r (at the core's corners) to 0.5 r (at its edge midpoints)
    let m = ((0.4 * radius / h).round() as usize).max(1);
    (n, m)
}

/// The O-grid of a disc: a core square `[−r/2, r/2]²` (`n × n` cells) and `m` rings blending its
/// boundary into the circle along rays. Returns the quads (counter-clockwise) and coordinates.
pub fn o_grid(center: [f64; 2], radius: f64, n: usize, m: usize) -> (Vec<i32>, Vec<f64>) {
    let a = 0.5 * radius;
    let mut coords = Vec::new();
    let push = |x: f64, y: f64, coords: &mut Vec<f64>| {
        coords.push(center[0] + x);
        coords.push(center[1] + y);
        (coords.len() / 2 - 1) as i32
    };
    let core = |i: usize, j: usize| (j * (n + 1) + i) as i32;
    for j in 0..=n {
        for i in 0..=n {
            let s = |k: usize| -a + 2.0 * a * k as f64 / n as f64;
            push(s(i), s(j), &mut coords);
        }
    }
    // the core's boundary, counter-clockwise from the lower-left corner (4n vertices)
    let mut ring0 = Vec::with_capacity(4 * n);
    ring0.extend((0..n).map(|i| core(i, 0)));
    ring0.extend((0..n).map(|j| core(n, j)));
    ring0.extend((0..n).map(|i| core(n - i, n)));
    ring0.extend((0..n).map(|j| core(0, n - j)));
    let mut rings = vec![ring0.clone()];
    for k in 1..=m {
        let s = k as f64 / m as f64;
        let ring: Vec<i32> = ring0
            .iter()
            .map(|&v| {
                let (x, y) = (coords[2 * v as usize] - center[0], coords[2 * v as usize + 1] - center[1]);
                let rho = x.hypot(y);
                let (cx, cy) = (radius * x / rho, radius * y / rho);
                push((1.0 - s) * x + s * cx, (1.0 - s) * y + s * cy, &mut coords)
            })
            .collect();
        rings.push(ring);
    }
    let mut quads = Vec::with_capacity(4 * (n * n + 4 * n * m));
    for j in 0..n {
        for i in 0..n {
            quads.extend([core(i, j), core(i + 1, j), core(i + 1, j + 1), core(i, j + 1)]);
        }
    }
    let nb = 4 * n;
    for k in 0..m {
        for t in 0..nb {
            let t1 = (t + 1) % nb;
            quads.extend([rings[k][t], rings[k + 1][t], rings[k + 1][t1], rings[k][t1]]);
        }
    }
    (quads, coords)
}

/// The rim of the O-grid of a disc (`o_grid`'s last `4n` vertices, counter-clockwise): the
/// polygon inscribed in the circle that the mesh fills.
pub fn o_grid_rim(center: [f64; 2], radius: f64, h: f64) -> Vec<[f64; 2]> {
    let (n, m) = o_grid_counts(radius, h);
    let (_, coords) = o_grid(center, radius, n, m);
    let count = coords.len() / 2;
    (count - 4 * n..count).map(|v| [coords[2 * v], coords[2 * v + 1]]).collect()
}

/// Whether `x` lies inside the convex, counter-clockwise `polygon` (its edges count as inside,
/// to `tol`).
pub fn inside_convex(polygon: &[[f64; 2]], x: [f64; 2], tol: f64) -> bool {
    (0..polygon.len()).all(|k| {
        let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        (ex * (x[1] - a[1]) - ey * (x[0] - a[0])) >= -tol * ex.hypot(ey)
    })
}
