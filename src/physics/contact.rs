//! Solid–wall contact as a short-range repulsion on the solid's mass.
//!
//! Why: a solid that meets a no-slip wall squeezes the background film between them into the
//! last cell, whose reference map then holds material from both sides, crushed to `J ≈ 0.2`
//! inside the diffuse interface. Its `H`-weighted strain energy is not the energy of any
//! continuum state and grows as φ moves into it (a ball dropped onto the wall bounced back with
//! 2.5× the work gravity did). The grid cannot resolve the film, so contact is modelled, as in
//! the reference-map literature: walls repel the solid's material within a distance `d_c`.
//!
//! Potential per unit mass, with `d_w(x)` the distance from wall `w` and `n_w` its inward normal:
//!
//! ```text
//! U(x) = Σ_w ½ k (d_c − d_w(x))₊²,    a(x) = −∇U = Σ_w k (d_c − d_w(x))₊ n_w
//! ```
//!
//! The force density is `(H ρ_s / J) a(x)`, a body force like gravity (formulation §4.4, §4.7), so it
//! is conservative: `∫ (H ρ_s / J) U` is a potential energy, counted in the total energy.
//! A material point arriving at speed `v` stops `v / √k` inside the range.

/// One wall of the box Ω.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wall {
    Left,
    Right,
    Bottom,
    Top,
}

impl Wall {
    pub const ALL: [Wall; 4] = [Wall::Left, Wall::Right, Wall::Bottom, Wall::Top];

    /// Distance of `x` from the wall of the box `[lower, upper]`, and the wall's inward normal.
    fn distance(self, lower: [f64; 2], upper: [f64; 2], x: [f64; 2]) -> (f64, [f64; 2]) {
        match self {
            Wall::Left => (x[0] - lower[0], [1.0, 0.0]),
            Wall::Right => (upper[0] - x[0], [-1.0, 0.0]),
            Wall::Bottom => (x[1] - lower[1], [0.0, 1.0]),
            Wall::Top => (upper[1] - x[1], [0.0, -1.0]),
        }
    }
}

/// The repulsion of the walls `walls` of the box `[lower, upper]`.
#[derive(Debug, Clone, PartialEq)]
pub struct WallRepulsion {
    pub lower: [f64; 2],
    pub upper: [f64; 2],
    /// Range `d_c` (m).
    pub distance: f64,
    /// Stiffness `k` (1/s²).
    pub stiffness: f64,
    pub walls: Vec<Wall>,
}

impl WallRepulsion {
    /// `a(x) = Σ_w k (d_c − d_w)₊ n_w` (m/s²).
    pub fn acceleration(&self, x: [f64; 2]) -> [f64; 2] {
        let mut a = [0.0; 2];
        for w in &self.walls {
            let (d, n) = w.distance(self.lower, self.upper, x);
            let p = (self.distance - d).max(0.0);
            a[0] += self.stiffness * p * n[0];
            a[1] += self.stiffness * p * n[1];
        }
        a
    }

    /// Whether `x` lies within the range `d_c` of one of the walls: where the repulsion acts, and
    /// where the step adaptor keeps the velocity on `time.atol` (formulation §5).
    pub fn within_range(&self, x: [f64; 2]) -> bool {
        self.walls.iter().any(|w| w.distance(self.lower, self.upper, x).0 < self.distance)
    }

    /// `U(x) = Σ_w ½ k (d_c − d_w)₊²` (J/kg).
    pub fn potential(&self, x: [f64; 2]) -> f64 {
        self.walls
            .iter()
            .map(|w| {
                let p = (self.distance - w.distance(self.lower, self.upper, x).0).max(0.0);
                0.5 * self.stiffness * p * p
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_walls() -> WallRepulsion {
        WallRepulsion {
            lower: [0.0, -1.0],
            upper: [2.0, 1.0],
            distance: 0.1,
            stiffness: 1e4,
            walls: Wall::ALL.to_vec(),
        }
    }

    #[test]
    fn zero_beyond_the_range() {
        let c = box_walls();
        for x in [[1.0, 0.0], [0.1, -0.89], [1.89, 0.89], [0.100001, 0.0]] {
            assert_eq!(c.acceleration(x), [0.0, 0.0], "{x:?}");
            assert_eq!(c.potential(x), 0.0, "{x:?}");
        }
        // on a wall: k d_c, pointing into the box
        assert_eq!(c.acceleration([1.0, -1.0]), [0.0, 1e3]);
        assert_eq!(c.acceleration([2.0, 0.0]), [-1e3, 0.0]);
        assert!((c.potential([1.0, 1.0]) - 0.5 * 1e4 * 0.01).abs() < 1e-12);
    }

    #[test]
    fn within_range_where_the_repulsion_acts() {
        let mut c = box_walls();
        for x in [[1.0, 0.0], [0.1, -0.89], [1.89, 0.89], [0.100001, 0.0], [0.05, -0.95], [1.0, -0.92]] {
            assert_eq!(c.within_range(x), c.potential(x) > 0.0, "{x:?}");
        }
        assert!(c.within_range([1.0, -0.95]) && !c.within_range([1.0, -0.85]));
        // only the named walls count
        c.walls = vec![Wall::Top];
        assert!(!c.within_range([1.0, -0.95]) && c.within_range([1.0, 0.95]));
    }

    #[test]
    fn acceleration_is_minus_the_gradient_of_the_potential() {
        let c = box_walls();
        let e = 1e-7;
        // near a wall, in a corner (two walls add), and at the edge of the range
        for x in [[1.0, -0.97], [0.03, 0.95], [1.96, -0.93], [0.5, 0.95]] {
            let a = c.acceleration(x);
            for d in 0..2 {
                let (mut xp, mut xm) = (x, x);
                xp[d] += e;
                xm[d] -= e;
                let fd = -(c.potential(xp) - c.potential(xm)) / (2.0 * e);
                assert!((fd - a[d]).abs() < 1e-6 * (1.0 + a[d].abs()), "{x:?} {d}: {fd} vs {}", a[d]);
            }
        }
    }

    #[test]
    fn only_the_listed_walls_repel() {
        let c = WallRepulsion { walls: vec![Wall::Bottom], ..box_walls() };
        assert_eq!(c.acceleration([1.0, 0.97]), [0.0, 0.0]);
        assert_eq!(c.acceleration([0.01, 0.0]), [0.0, 0.0]);
        assert!(c.acceleration([1.0, -0.97])[1] > 0.0);
    }

    /// A point mass dropped into the range at speed v stops `v/√k` inside it and leaves with
    /// speed v (the potential is conservative), after half a period `π/√k`.
    #[test]
    fn a_point_mass_bounces_elastically() {
        let c = WallRepulsion { walls: vec![Wall::Bottom], ..box_walls() };
        let v0 = 2.0;
        let (mut y, mut v, dt) = (-0.9 + 1e-12, -v0, 1e-6);
        let (mut deepest, mut t_in, mut t) = (y, 0.0, 0.0);
        // velocity Verlet: symplectic, so the energy error stays O(dt²)
        let mut a = c.acceleration([1.0, y])[1];
        while y <= -0.9 || v < 0.0 {
            v += 0.5 * dt * a;
            y += dt * v;
            a = c.acceleration([1.0, y])[1];
            v += 0.5 * dt * a;
            t += dt;
            deepest = deepest.min(y);
            if y < -0.9 && t_in == 0.0 {
                t_in = t;
            }
        }
        let k = c.stiffness;
        assert!(((-0.9 - deepest) - v0 / k.sqrt()).abs() < 1e-5, "penetration {}", -0.9 - deepest);
        assert!((v - v0).abs() < 1e-4 * v0, "rebound speed {v}");
        assert!((t - t_in - std::f64::consts::PI / k.sqrt()).abs() < 1e-4, "contact time {}", t - t_in);
    }
}
