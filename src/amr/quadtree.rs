//! A forest of quadtrees over a base grid of `nx × ny` cells, 2:1 balanced.
//!
//! A leaf is `(level, i, j)`: the cell `[i, i+1] × [j, j+1]` of level `level`'s integer lattice,
//! whose spacing is the base cell's divided by `2^level`; level 0 is the base grid. The forest is
//! always built from scratch from a target-level function (adaptation = rebuild from the base
//! with a new target), so refining and coarsening are the same operation and the result depends
//! only on the target, never on the history.
use super::{FastMap, FastSet};
use std::collections::VecDeque;

/// The deepest level a forest may have: lattice coordinates at the finest level must fit in
/// `u32` for any base up to 2^16 cells a side.
pub const MAX_LEVELS: u8 = 15;

/// One cell of the forest: cell `(i, j)` of level `level`'s lattice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Leaf {
    pub level: u8,
    pub i: u32,
    pub j: u32,
}

impl Leaf {
    /// The four children, in Morton order (SW, SE, NW, NE).
    pub fn children(&self) -> [Leaf; 4] {
        let (l, i, j) = (self.level + 1, 2 * self.i, 2 * self.j);
        [
            Leaf { level: l, i, j },
            Leaf { level: l, i: i + 1, j },
            Leaf { level: l, i, j: j + 1 },
            Leaf { level: l, i: i + 1, j: j + 1 },
        ]
    }

    /// The ancestor (or the leaf itself) at level `m ≤ level`.
    pub fn ancestor(&self, m: u8) -> Leaf {
        let s = self.level - m;
        Leaf { level: m, i: self.i >> s, j: self.j >> s }
    }

    /// The leaf's box `[lo, hi)` in the lattice of level `scale ≥ level`.
    pub fn lattice_box(&self, scale: u8) -> ([u32; 2], [u32; 2]) {
        let s = 1u32 << (scale - self.level);
        ([self.i * s, self.j * s], [(self.i + 1) * s, (self.j + 1) * s])
    }
}

/// Which neighbours 2:1 balance is enforced across.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Balance {
    /// Across edges only: enough for Q1 hanging vertices never to depend on one another (each
    /// hanging vertex's parent-edge ends are regular vertices).
    Edge,
    /// Across edges and corners: smoother grading at the cost of more cells (+1.8 % for the
    /// 64² disc with 5 levels, up to +20 % on irregular patterns).
    Corner,
}

/// Why a forest was not built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ForestError {
    /// `levels` above [`MAX_LEVELS`] or a base lattice that would overflow.
    Levels { levels: u8, max: u8 },
    /// The forest would have more than `max` cells (counted while building, so nothing large
    /// is allocated before refusing).
    TooManyCells { max: usize },
}

impl std::fmt::Display for ForestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ForestError::Levels { levels, max } => write!(f, "levels = {levels}: allowed 0 to {max}"),
            ForestError::TooManyCells { max } => write!(f, "the adapted mesh would exceed {max} cells"),
        }
    }
}

impl std::error::Error for ForestError {}

/// A 2:1-balanced forest of quadtrees over the box `[lower, upper]`.
#[derive(Clone, Debug)]
pub struct Forest {
    pub cells: [u32; 2],
    pub lower: [f64; 2],
    pub upper: [f64; 2],
    /// The deepest level allowed; vertex lattice coordinates are in this level's lattice.
    pub levels: u8,
    pub balance: Balance,
    /// Leaves in base-cell row-major order, Morton order within each base cell.
    pub leaves: Vec<Leaf>,
    index: FastMap<Leaf, usize>,
}

/// The directions to neighbours: the 4 edge neighbours first, then the 4 corners.
const DIRECTIONS: [[i64; 2]; 8] = [[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [-1, 1], [1, -1], [-1, -1]];

impl Forest {
    /// The forest where each leaf is refined while `level < min(target(leaf), levels)`, then
    /// refined further just enough to be 2:1 balanced. `target(leaf)` is the level wanted
    /// anywhere inside `leaf` (so the maximum over the leaf's area). Fails if `levels` is out of
    /// range or the result would have more than `max_cells` cells.
    pub fn build(
        cells: [u32; 2],
        lower: [f64; 2],
        upper: [f64; 2],
        levels: u8,
        balance: Balance,
        max_cells: usize,
        mut target: impl FnMut(&Leaf) -> u8,
    ) -> Result<Forest, ForestError> {
        let lattice_fits = cells.iter().all(|&n| (n as u64) << levels <= u32::MAX as u64 / 2);
        if levels > MAX_LEVELS || !lattice_fits {
            return Err(ForestError::Levels { levels, max: MAX_LEVELS });
        }
        let too_many = ForestError::TooManyCells { max: max_cells };
        if (cells[0] as usize) * (cells[1] as usize) > max_cells {
            return Err(too_many);
        }
        let mut set: FastSet<Leaf> = FastSet::default();
        let mut stack = Vec::new();
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                stack.push(Leaf { level: 0, i, j });
                while let Some(leaf) = stack.pop() {
                    if leaf.level < levels && target(&leaf) > leaf.level {
                        stack.extend(leaf.children());
                    } else {
                        set.insert(leaf);
                        // Leaves are final except for balance, which only adds: refuse early.
                        if set.len() > max_cells {
                            return Err(too_many);
                        }
                    }
                }
            }
        }
        balance_set(&mut set, cells, balance, max_cells)?;
        let mut leaves: Vec<Leaf> = set.into_iter().collect();
        leaves.sort_by_key(|l| order_key(l, levels));
        let index = leaves.iter().enumerate().map(|(k, l)| (*l, k)).collect();
        Ok(Forest { cells, lower, upper, levels, balance, leaves, index })
    }

    /// The base grid itself (every leaf at level 0).
    pub fn uniform(
        cells: [u32; 2],
        lower: [f64; 2],
        upper: [f64; 2],
        levels: u8,
    ) -> Result<Forest, ForestError> {
        Forest::build(cells, lower, upper, levels, Balance::Edge, usize::MAX, |_| 0)
    }

    /// The index of `leaf` in [`Forest::leaves`], if it is a leaf.
    pub fn find(&self, leaf: &Leaf) -> Option<usize> {
        self.index.get(leaf).copied()
    }

    /// The leaf containing the lattice point `p` given in level `scale`'s lattice (any scale,
    /// finer or coarser than `levels`). A point on a shared edge or corner gets one of the
    /// leaves touching it (the one towards lower lattice indices unless at the upper boundary);
    /// for continuous fields any choice gives the same value. Returns the leaf index and the
    /// point's local coordinates in `[0, 1]²` within it (exact: dyadic rationals).
    pub fn locate(&self, p: [u64; 2], scale: u8) -> (usize, [f64; 2]) {
        let s = scale.max(self.levels);
        let p = [p[0] << (s - scale), p[1] << (s - scale)];
        let mut lo = [0u64, 0];
        let mut hi = [self.cells[0] as u64 - 1, self.cells[1] as u64 - 1];
        for m in 0..=self.levels {
            let shift = s - m;
            let c = [(p[0] >> shift).clamp(lo[0], hi[0]), (p[1] >> shift).clamp(lo[1], hi[1])];
            let leaf = Leaf { level: m, i: c[0] as u32, j: c[1] as u32 };
            if let Some(k) = self.find(&leaf) {
                let w = (1u64 << shift) as f64;
                return (k, [(p[0] - (c[0] << shift)) as f64 / w, (p[1] - (c[1] << shift)) as f64 / w]);
            }
            lo = [2 * c[0], 2 * c[1]];
            hi = [2 * c[0] + 1, 2 * c[1] + 1];
        }
        unreachable!("the leaves of a forest tile its base grid")
    }

    /// Whether every pair of leaves sharing an edge (and a corner, for `Balance::Corner`)
    /// differs by at most one level.
    pub fn is_balanced(&self, balance: Balance) -> bool {
        let set: FastSet<Leaf> = self.leaves.iter().copied().collect();
        self.leaves.iter().all(|l| {
            directions(balance).iter().all(|d| match covering(&set, l, *d, self.cells) {
                Some(n) => n.level + 1 >= l.level,
                None => true,
            })
        })
    }

    /// The size of a base cell.
    pub fn base_h(&self) -> [f64; 2] {
        [
            (self.upper[0] - self.lower[0]) / self.cells[0] as f64,
            (self.upper[1] - self.lower[1]) / self.cells[1] as f64,
        ]
    }

    /// The physical coordinates of a point of the finest (`levels`) lattice.
    pub fn coordinates(&self, p: [u32; 2]) -> [f64; 2] {
        let n = [(self.cells[0] as u64) << self.levels, (self.cells[1] as u64) << self.levels];
        // Interpolating between the bounds keeps the box's corners exact.
        std::array::from_fn(|d| {
            let t = p[d] as f64 / n[d] as f64;
            if p[d] as u64 == n[d] {
                self.upper[d]
            } else {
                self.lower[d] + t * (self.upper[d] - self.lower[d])
            }
        })
    }
}

fn directions(balance: Balance) -> &'static [[i64; 2]] {
    match balance {
        Balance::Edge => &DIRECTIONS[..4],
        Balance::Corner => &DIRECTIONS[..],
    }
}

/// The leaf of `set` covering the same-level neighbour of `leaf` in direction `d`, if that
/// neighbour is inside the domain and is covered by a leaf of the same or a coarser level.
fn covering(set: &FastSet<Leaf>, leaf: &Leaf, d: [i64; 2], cells: [u32; 2]) -> Option<Leaf> {
    let (i, j) = (leaf.i as i64 + d[0], leaf.j as i64 + d[1]);
    let n = [(cells[0] as i64) << leaf.level, (cells[1] as i64) << leaf.level];
    if i < 0 || j < 0 || i >= n[0] || j >= n[1] {
        return None;
    }
    let nb = Leaf { level: leaf.level, i: i as u32, j: j as u32 };
    (0..=leaf.level).rev().map(|m| nb.ancestor(m)).find(|a| set.contains(a))
}

/// Splits leaves until neighbours (per `balance`) differ by at most one level. The result is
/// the coarsest balanced refinement of the input, so it does not depend on the visiting order.
fn balance_set(
    set: &mut FastSet<Leaf>,
    cells: [u32; 2],
    balance: Balance,
    max_cells: usize,
) -> Result<(), ForestError> {
    let mut queue: VecDeque<Leaf> = set.iter().copied().filter(|l| l.level >= 2).collect();
    while let Some(leaf) = queue.pop_front() {
        if !set.contains(&leaf) {
            continue;
        }
        for d in directions(balance) {
            if let Some(n) = covering(set, &leaf, *d, cells) {
                if n.level + 1 < leaf.level {
                    set.remove(&n);
                    for c in n.children() {
                        set.insert(c);
                        if c.level >= 2 {
                            queue.push_back(c);
                        }
                    }
                    if set.len() > max_cells {
                        return Err(ForestError::TooManyCells { max: max_cells });
                    }
                    // The split neighbour may still be too coarse for this leaf.
                    queue.push_back(leaf);
                }
            }
        }
    }
    Ok(())
}

/// Sort key: base cell row-major, then the Morton index of the leaf's lower-left corner in
/// the finest lattice (unique among non-overlapping leaves).
fn order_key(leaf: &Leaf, levels: u8) -> (u32, u32, u64) {
    let (bi, bj) = (leaf.i >> leaf.level, leaf.j >> leaf.level);
    let s = levels - leaf.level;
    let (li, lj) = ((leaf.i - (bi << leaf.level)) << s, (leaf.j - (bj << leaf.level)) << s);
    (bj, bi, interleave(li) | (interleave(lj) << 1))
}

fn interleave(x: u32) -> u64 {
    let mut x = x as u64;
    x = (x | (x << 16)) & 0x0000_FFFF_0000_FFFF;
    x = (x | (x << 8)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x << 2)) & 0x3333_3333_3333_3333;
    x = (x | (x << 1)) & 0x5555_5555_5555_5555;
    x
}

/// The point of level `scale`'s lattice over `cells` base cells of the box `[lower, upper]`
/// nearest to `x` (vertex coordinates of a forest's mesh are exact lattice points, so rounding
/// recovers them; see [`Forest::coordinates`]).
pub fn lattice_point(cells: [u32; 2], lower: [f64; 2], upper: [f64; 2], scale: u8, x: [f64; 2]) -> [u32; 2] {
    std::array::from_fn(|d| {
        let n = ((cells[d] as u64) << scale) as f64;
        ((x[d] - lower[d]) / (upper[d] - lower[d]) * n).round().clamp(0.0, n) as u32
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A forest refined to `levels` in the leaves touching the point `(x, y)` of the unit box.
    pub(crate) fn point_forest(cells: u32, levels: u8, x: f64, y: f64, balance: Balance) -> Forest {
        Forest::build([cells, cells], [0.0, 0.0], [1.0, 1.0], levels, balance, usize::MAX, |l| {
            let n = (cells << l.level) as f64;
            let inside = (l.i as f64 <= x * n && x * n <= l.i as f64 + 1.0)
                && (l.j as f64 <= y * n && y * n <= l.j as f64 + 1.0);
            if inside {
                levels
            } else {
                0
            }
        })
        .unwrap()
    }

    /// A forest whose target is pseudo-random per leaf: refinement patterns no geometry gives.
    pub(crate) fn random_forest(cells: u32, levels: u8, seed: u64, balance: Balance) -> Forest {
        Forest::build([cells, cells], [0.0, 0.0], [1.0, 1.0], levels, balance, usize::MAX, |l| {
            let h = (l.i as u64 * 73856093) ^ (l.j as u64 * 19349663) ^ (l.level as u64 * 83492791) ^ seed;
            let h = h.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 59; // 0..32
            if h < 10 {
                levels
            } else {
                l.level
            }
        })
        .unwrap()
    }

    fn area(f: &Forest) -> u64 {
        f.leaves.iter().map(|l| 1u64 << (2 * (f.levels - l.level))).sum()
    }

    #[test]
    fn leaves_tile_the_base_and_are_ordered() {
        let f = point_forest(4, 5, 0.3, 0.6, Balance::Edge);
        assert_eq!(area(&f), 16 << 10);
        let set: FastSet<Leaf> = f.leaves.iter().copied().collect();
        assert_eq!(set.len(), f.leaves.len());
        // No leaf has an ancestor that is also a leaf.
        assert!(f.leaves.iter().all(|l| (0..l.level).all(|m| !set.contains(&l.ancestor(m)))));
        let keys: Vec<_> = f.leaves.iter().map(|l| order_key(l, f.levels)).collect();
        assert!(keys.windows(2).all(|w| w[0] < w[1]));
        // The first leaves belong to base cell (0, 0), the last to (3, 3).
        assert_eq!(f.leaves[0], Leaf { level: 0, i: 0, j: 0 });
        assert_eq!(*f.leaves.last().unwrap(), Leaf { level: 0, i: 3, j: 3 });
        assert!(f.leaves.iter().any(|l| l.level == 5));
    }

    #[test]
    fn balance_holds_and_corner_balance_adds_cells() {
        for (x, y) in [(0.3, 0.6), (0.5, 0.5), (0.0, 0.0), (1.0, 0.37)] {
            let e = point_forest(3, 6, x, y, Balance::Edge);
            let c = point_forest(3, 6, x, y, Balance::Corner);
            assert!(e.is_balanced(Balance::Edge));
            assert!(c.is_balanced(Balance::Corner));
            assert!(c.leaves.len() >= e.leaves.len());
        }
        for seed in 0..8 {
            for balance in [Balance::Edge, Balance::Corner] {
                let f = random_forest(3, 5, seed, balance);
                assert!(f.is_balanced(balance));
                assert_eq!(area(&f), 9 << 10);
                assert!(f.leaves.iter().any(|l| l.level >= 2));
            }
        }
        // Grading, not uniform refinement: far base cells stay at level 0.
        let e = point_forest(3, 6, 0.3, 0.6, Balance::Edge);
        assert!(e.leaves.iter().any(|l| l.level == 0));
    }

    #[test]
    fn rebuild_is_deterministic_and_coarsens() {
        let a = point_forest(4, 4, 0.3, 0.6, Balance::Edge);
        let b = point_forest(4, 4, 0.3, 0.6, Balance::Edge);
        assert_eq!(a.leaves, b.leaves);
        // A target of zero everywhere gives the base grid back, whatever came before.
        let u = Forest::uniform([4, 4], [0.0, 0.0], [1.0, 1.0], 4).unwrap();
        assert_eq!(u.leaves.len(), 16);
        assert!(u.leaves.iter().all(|l| l.level == 0));
    }

    #[test]
    fn refuses_bad_levels_and_too_many_cells() {
        let r = Forest::build([4, 4], [0.0; 2], [1.0; 2], MAX_LEVELS + 1, Balance::Edge, usize::MAX, |_| 0);
        assert_eq!(r.unwrap_err(), ForestError::Levels { levels: MAX_LEVELS + 1, max: MAX_LEVELS });
        let r = Forest::build([4, 4], [0.0; 2], [1.0; 2], 3, Balance::Edge, 100, |_| 3);
        assert_eq!(r.unwrap_err(), ForestError::TooManyCells { max: 100 });
        assert!(Forest::build([4, 4], [0.0; 2], [1.0; 2], 3, Balance::Edge, 1024, |_| 3).is_ok());
    }

    #[test]
    fn locate_finds_the_containing_leaf() {
        let f = point_forest(2, 3, 0.3, 0.6, Balance::Edge);
        let scale = 5; // finer than the forest's lattice
        let n = 2u64 << scale;
        for px in (0..=n).step_by(3) {
            for py in (0..=n).step_by(5) {
                let (k, xi) = f.locate([px, py], scale);
                let l = f.leaves[k];
                let w = 1u64 << (scale - l.level);
                assert!(xi.iter().all(|x| (0.0..=1.0).contains(x)));
                assert_eq!((l.i as u64 * w) as f64 + xi[0] * w as f64, px as f64);
                assert_eq!((l.j as u64 * w) as f64 + xi[1] * w as f64, py as f64);
            }
        }
    }
}
