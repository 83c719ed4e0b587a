//! Target levels from a nodal phase field: the interface band at the finest level plus a
//! buffer, optionally the solid's interior and rectangular regions at their own levels.
//!
//! The target is a set of boxes in the finest lattice, each with a level, bucketed by base
//! cell; a leaf's target is the highest level of the boxes overlapping it (with positive area).
//! Marking works on the old forest's leaves, so a re-adaptation costs one pass over the old
//! mesh plus the build.
use super::quadtree::{Balance, Forest, ForestError, Leaf, MAX_LEVELS};
use super::topology::Topology;

/// A rectangle of the domain refined to `level`.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub lower: [f64; 2],
    pub upper: [f64; 2],
    pub level: u8,
}

/// What to refine, and how far.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkParams {
    /// The finest level (the interface band's).
    pub levels: u8,
    /// The band is `eps_a < φ < 1 − eps_a`.
    pub eps_a: f64,
    /// The band is widened by this many finest-level cell widths on every side.
    pub buffer: u32,
    /// The level of the solid's interior (`φ ≥ 1 − eps_a`), if it is refined.
    pub interior_level: Option<u8>,
    /// Whether the interface band is refined (false: only the interior and the regions).
    pub interface: bool,
    pub regions: Vec<Region>,
}

impl MarkParams {
    /// Refuses settings out of range, naming the case key and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        if self.levels > MAX_LEVELS {
            return Err(format!("mesh.adapt.levels = {}: allowed 0 to {MAX_LEVELS}", self.levels));
        }
        if !(self.eps_a > 0.0 && self.eps_a < 0.5) {
            return Err(format!("mesh.adapt.eps_a = {}: allowed (0, 0.5)", self.eps_a));
        }
        if let Some(l) = self.interior_level.filter(|&l| l > self.levels) {
            return Err(format!("mesh.adapt.interior_level = {l}: allowed 0 to {}", self.levels));
        }
        for (k, r) in self.regions.iter().enumerate() {
            if r.level > self.levels {
                return Err(format!(
                    "mesh.adapt.regions[{k}].level = {}: allowed 0 to {}",
                    r.level, self.levels
                ));
            }
            if !(r.lower[0] < r.upper[0] && r.lower[1] < r.upper[1]) {
                return Err(format!("mesh.adapt.regions[{k}]: lower must be below upper in x and y"));
            }
        }
        Ok(())
    }
}

/// A box `[lo, hi)` of the finest lattice wanting `level`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Seed {
    lo: [u32; 2],
    hi: [u32; 2],
    level: u8,
}

/// The target level over the domain, as boxes of the finest lattice bucketed by base cell.
#[derive(Clone, Debug)]
pub struct Target {
    cells: [u32; 2],
    levels: u8,
    buckets: Vec<Vec<Seed>>,
}

impl Target {
    /// Level 0 everywhere, on the lattice of level `levels` over `cells` base cells.
    pub fn new(cells: [u32; 2], levels: u8) -> Target {
        Target { cells, levels, buckets: vec![Vec::new(); cells[0] as usize * cells[1] as usize] }
    }

    /// The finest level, whose lattice the boxes are in.
    pub fn levels(&self) -> u8 {
        self.levels
    }

    /// Asks for `level` (capped at `levels`) in the finest-lattice box `[lo, hi)`, clipped to
    /// the domain.
    pub fn add_box(&mut self, lo: [i64; 2], hi: [i64; 2], level: u8) {
        let n = [(self.cells[0] as i64) << self.levels, (self.cells[1] as i64) << self.levels];
        let lo = [lo[0].clamp(0, n[0]), lo[1].clamp(0, n[1])];
        let hi = [hi[0].clamp(0, n[0]), hi[1].clamp(0, n[1])];
        if lo[0] >= hi[0] || lo[1] >= hi[1] || level == 0 {
            return;
        }
        let seed = Seed {
            lo: [lo[0] as u32, lo[1] as u32],
            hi: [hi[0] as u32, hi[1] as u32],
            level: level.min(self.levels),
        };
        let base = |x: i64| (x >> self.levels) as usize;
        for bj in base(lo[1])..=base(hi[1] - 1) {
            for bi in base(lo[0])..=base(hi[0] - 1) {
                self.buckets[bj * self.cells[0] as usize + bi].push(seed);
            }
        }
    }

    /// The highest level asked for anywhere inside `leaf` (0 if none).
    pub fn level(&self, leaf: &Leaf) -> u8 {
        if leaf.level > self.levels {
            return 0;
        }
        let (lo, hi) = leaf.lattice_box(self.levels);
        let b = (leaf.j >> leaf.level) as usize * self.cells[0] as usize + (leaf.i >> leaf.level) as usize;
        let mut best = 0;
        for s in &self.buckets[b] {
            if s.level > best && s.lo[0] < hi[0] && lo[0] < s.hi[0] && s.lo[1] < hi[1] && lo[1] < s.hi[1] {
                best = s.level;
                if best == self.levels {
                    break;
                }
            }
        }
        best
    }
}

/// The box `[lo, hi)` covered by `leaf` in level `scale`'s lattice (rounded outwards when the
/// leaf is finer than `scale`).
fn leaf_box(leaf: &Leaf, scale: u8) -> ([i64; 2], [i64; 2]) {
    if leaf.level <= scale {
        let (lo, hi) = leaf.lattice_box(scale);
        ([lo[0] as i64, lo[1] as i64], [hi[0] as i64, hi[1] as i64])
    } else {
        let s = leaf.level - scale;
        let up = |x: u32| ((x as i64 + 1) + (1 << s) - 1) >> s;
        ([(leaf.i >> s) as i64, (leaf.j >> s) as i64], [up(leaf.i), up(leaf.j)])
    }
}

/// Whether a cell with vertex values `phi` holds the interface: a value inside
/// `eps < φ < 1 − eps`, or φ − ½ changing sign between them (a sharp jump).
pub fn holds_interface(phi: &[f64], eps: f64) -> bool {
    let (min, max) = phi.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    phi.iter().any(|&x| eps < x && x < 1.0 - eps) || (min < 0.5 && max > 0.5)
}

/// The target levels for the next forest from the nodal phase field `phi` on `topo` (the mesh
/// of `forest`; hanging entries are recomputed from the constraints):
/// - `params.levels` on every leaf with a vertex in the band `eps_a < φ < 1 − eps_a` or with
///   φ − ½ changing sign between its vertices, widened by `buffer` finest cells;
/// - `interior_level` on leaves with every vertex at `φ ≥ 1 − eps_a`, widened the same way;
/// - each region's level on the cells it overlaps.
pub fn mark(forest: &Forest, topo: &Topology, phi: &[f64], params: &MarkParams) -> Target {
    let mut phi = phi.to_vec();
    topo.apply_constraints(&mut phi, 1);
    let mut target = Target::new(forest.cells, params.levels);
    let hi_band = 1.0 - params.eps_a;
    let b = params.buffer as i64;
    for (leaf, cell) in forest.leaves.iter().zip(&topo.cells) {
        let v = cell.map(|k| phi[k]);
        let level = if params.interface && holds_interface(&v, params.eps_a) {
            params.levels
        } else if v.iter().all(|&x| x >= hi_band) {
            params.interior_level.unwrap_or(0)
        } else {
            0
        };
        if level > 0 {
            let (lo, hi) = leaf_box(leaf, params.levels);
            target.add_box([lo[0] - b, lo[1] - b], [hi[0] + b, hi[1] + b], level);
        }
    }
    let n = [
        (forest.cells[0] as f64) * (1u64 << params.levels) as f64,
        (forest.cells[1] as f64) * (1u64 << params.levels) as f64,
    ];
    let to_lattice = |x: f64, d: usize| (x - forest.lower[d]) / (forest.upper[d] - forest.lower[d]) * n[d];
    for r in &params.regions {
        let lo = [to_lattice(r.lower[0], 0).floor() as i64, to_lattice(r.lower[1], 1).floor() as i64];
        let hi = [to_lattice(r.upper[0], 0).ceil() as i64, to_lattice(r.upper[1], 1).ceil() as i64];
        target.add_box(lo, hi, r.level);
    }
    target
}

/// The forest adapted to the phase field `phi(x)` given as a function (an initial condition):
/// mark and rebuild from the base, evaluating `phi` at the vertices of the previous forest.
/// Pass `k` caps the target at level `k + 1`, so the band is found one level at a time on
/// small meshes (marking a base cell that the interface crosses straight to the finest level
/// would refine the whole cell first); it stops once at `levels` the forest no longer changes
/// (at most `levels + 2` passes).
pub fn adapt_to_function(
    cells: [u32; 2],
    lower: [f64; 2],
    upper: [f64; 2],
    params: &MarkParams,
    balance: Balance,
    max_cells: usize,
    phi: impl Fn([f64; 2]) -> f64,
) -> Result<Forest, ForestError> {
    let mut forest = Forest::build(cells, lower, upper, params.levels, balance, max_cells, |_| 0)?;
    for pass in 0..params.levels + 2 {
        let cap = (pass + 1).min(params.levels);
        let topo = Topology::new(&forest);
        let values: Vec<f64> = topo.coords.iter().map(|x| phi(*x)).collect();
        let target = mark(&forest, &topo, &values, params);
        let next = Forest::build(cells, lower, upper, params.levels, balance, max_cells, |l| {
            target.level(l).min(cap)
        })?;
        if cap == params.levels && next.leaves == forest.leaves {
            break;
        }
        forest = next;
    }
    Ok(forest)
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.3;

    /// A diffuse disc of radius `R` centred in the unit box, interface width `w`.
    fn disc(w: f64) -> impl Fn([f64; 2]) -> f64 {
        move |x| {
            let r = ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2)).sqrt();
            0.5 * (1.0 - ((r - R) / (2.0 * w)).tanh())
        }
    }

    /// The radii where the disc's φ equals 1 − ε and ε.
    fn band(w: f64, eps: f64) -> (f64, f64) {
        let a = 2.0 * w * (1.0 - 2.0 * eps).atanh();
        (R - a, R + a)
    }

    /// Smallest and largest distance from the disc's centre to a leaf's box.
    fn distances(f: &Forest, l: &Leaf) -> (f64, f64) {
        let (lo, hi) = l.lattice_box(f.levels);
        let (a, b) = (f.coordinates(lo), f.coordinates(hi));
        let near = |d: usize| (0.5f64).clamp(a[d], b[d]) - 0.5;
        let far = |d: usize| (a[d] - 0.5).abs().max((b[d] - 0.5).abs());
        (near(0).hypot(near(1)), far(0).hypot(far(1)))
    }

    fn params(levels: u8, buffer: u32, interior_level: Option<u8>) -> MarkParams {
        MarkParams { levels, eps_a: 0.05, buffer, interior_level, interface: true, regions: vec![] }
    }

    #[test]
    fn interface_cells_hold_a_band_value_or_a_jump_across_one_half() {
        assert!(holds_interface(&[0.0, 0.0, 0.02, 0.0], 0.01));
        assert!(holds_interface(&[0.0, 0.0, 1.0, 1.0], 0.01), "a sharp jump across ½");
        assert!(!holds_interface(&[0.0, 0.005, 0.0, 0.0], 0.01));
        assert!(!holds_interface(&[1.0, 0.995, 1.0, 1.0], 0.01));
    }

    #[test]
    fn disc_band_is_finest_with_buffer_and_far_cells_stay_coarse() {
        for balance in [Balance::Edge, Balance::Corner] {
            disc_band(balance);
        }
    }

    fn disc_band(balance: Balance) {
        let (cells, levels, buffer) = (16u32, 4u8, 3u32);
        let h = 1.0 / (cells << levels) as f64;
        let h0 = 1.0 / cells as f64;
        let w = h;
        let p = params(levels, buffer, None);
        let f = adapt_to_function([cells; 2], [0.0; 2], [1.0; 2], &p, balance, usize::MAX, disc(w)).unwrap();
        assert!(f.is_balanced(balance));
        let (r1, r2) = band(w, p.eps_a);
        // Any cell within buffer cells of the band's core (whose cells have all vertices in the
        // band) is at the finest level.
        let margin = buffer as f64 * h - 2f64.sqrt() * h;
        let (ra, rb) = (r1 - margin, r2 + margin);
        let mut finest = 0;
        for l in &f.leaves {
            let (dmin, dmax) = distances(&f, l);
            if dmin < rb && dmax > ra {
                assert_eq!(l.level, levels, "{l:?} at {dmin}..{dmax} from the centre");
                finest += 1;
            }
            let far = buffer as f64 * h + 3.0 * h0;
            if dmin > r2 + far || dmax < r1 - far {
                assert_eq!(l.level, 0, "{l:?} at {dmin}..{dmax} from the centre");
            }
        }
        assert!(finest > 0);
    }

    #[test]
    fn interior_level_and_regions() {
        let (cells, levels, buffer) = (16u32, 4u8, 2u32);
        let h = 1.0 / (cells << levels) as f64;
        let h0 = 1.0 / cells as f64;
        let mut p = params(levels, buffer, Some(2));
        p.regions.push(Region { lower: [0.0, 0.0], upper: [0.1, 0.05], level: 3 });
        p.validate().unwrap();
        let f = adapt_to_function([cells; 2], [0.0; 2], [1.0; 2], &p, Balance::Edge, usize::MAX, disc(h))
            .unwrap();
        assert!(f.is_balanced(Balance::Edge));
        let (r1, _) = band(h, p.eps_a);
        for l in &f.leaves {
            let (_, dmax) = distances(&f, l);
            if dmax < r1 - buffer as f64 * h - 2.0 * h0 {
                assert_eq!(l.level, 2, "interior {l:?}");
            }
            // The region starts at the box's corner, so overlapping it is starting inside it.
            let a = f.coordinates(l.lattice_box(f.levels).0);
            if a[0] < 0.1 && a[1] < 0.05 {
                assert!(l.level >= 3, "region {l:?}");
            }
        }
    }

    #[test]
    fn marking_from_the_old_mesh_follows_a_moving_disc() {
        // Adapt to a disc, move it by less than the buffer, re-mark from the old mesh's nodal φ:
        // the moved disc's band is still inside the finest cells of the new mesh.
        let (cells, levels, buffer) = (8u32, 4u8, 4u32);
        let h = 1.0 / (cells << levels) as f64;
        let p = params(levels, buffer, None);
        let f0 = adapt_to_function([cells; 2], [0.0; 2], [1.0; 2], &p, Balance::Edge, usize::MAX, disc(h))
            .unwrap();
        let shift = 2.0 * h;
        let moved = move |x: [f64; 2]| disc(h)([x[0] - shift, x[1]]);
        let t0 = Topology::new(&f0);
        let phi: Vec<f64> = t0.coords.iter().map(|x| moved(*x)).collect();
        let target = mark(&f0, &t0, &phi, &p);
        let f1 = Forest::build(f0.cells, f0.lower, f0.upper, levels, Balance::Edge, usize::MAX, |l| {
            target.level(l)
        })
        .unwrap();
        let t1 = Topology::new(&f1);
        assert!(f1.is_balanced(Balance::Edge));
        assert_ne!(f0.leaves, f1.leaves);
        for (l, c) in f1.leaves.iter().zip(&t1.cells) {
            let v = c.map(|k| moved(t1.coords[k]));
            if v.iter().any(|&x| p.eps_a < x && x < 1.0 - p.eps_a) {
                assert_eq!(l.level, levels);
            }
        }
    }

    #[test]
    fn leaf_boxes_at_coarser_and_finer_scales() {
        let l = Leaf { level: 2, i: 5, j: 2 };
        assert_eq!(leaf_box(&l, 4), ([20, 8], [24, 12]));
        assert_eq!(leaf_box(&l, 2), ([5, 2], [6, 3]));
        // Finer than the target's lattice: rounded outwards to the cells it touches.
        assert_eq!(leaf_box(&l, 1), ([2, 1], [3, 2]));
        assert_eq!(leaf_box(&Leaf { level: 3, i: 7, j: 0 }, 1), ([1, 0], [2, 1]));
        let mut t = Target::new([2, 1], 2);
        t.add_box([-3, 1], [5, 2], 9); // clipped to the domain, level capped at 2
        assert_eq!(t.level(&Leaf { level: 0, i: 0, j: 0 }), 2);
        assert_eq!(t.level(&Leaf { level: 0, i: 1, j: 0 }), 2);
        assert_eq!(t.level(&Leaf { level: 2, i: 6, j: 1 }), 0);
        assert_eq!(t.level(&Leaf { level: 2, i: 4, j: 0 }), 0);
        assert_eq!(t.level(&Leaf { level: 2, i: 4, j: 1 }), 2);
    }

    #[test]
    fn bad_settings_are_refused_with_the_key() {
        let mut p = params(20, 1, None);
        assert!(p.validate().unwrap_err().starts_with("mesh.adapt.levels"));
        p.levels = 3;
        p.interior_level = Some(4);
        assert!(p.validate().unwrap_err().starts_with("mesh.adapt.interior_level"));
        p.interior_level = None;
        p.eps_a = 0.5;
        assert!(p.validate().unwrap_err().starts_with("mesh.adapt.eps_a"));
    }
}
