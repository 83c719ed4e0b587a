//! Phase-field ingredients (formulation §3; paper Eqs. 5–10, 13).
//!
//! Double well `W(φ)`, the smooth Heaviside `H(φ)` that weights the solid, the initial
//! `tanh` profile and signed distances of the simple bodies a case file can describe.

use nalgebra::Vector2;

/// Double well `W(φ) = φ²(1 − φ)²` (§3).
pub fn double_well(phi: f64) -> f64 {
    let s = phi * (1.0 - phi);
    s * s
}

/// `W'(φ) = 2φ(1 − φ)(1 − 2φ)` (§3; the paper's `φ(4φ² − 6φ + 2)`).
pub fn double_well_deriv(phi: f64) -> f64 {
    2.0 * phi * (1.0 - phi) * (1.0 - 2.0 * phi)
}

/// `W''(φ) = 12φ² − 12φ + 2` (Jacobian of the Allen–Cahn term).
pub fn double_well_second_deriv(phi: f64) -> f64 {
    12.0 * phi * phi - 12.0 * phi + 2.0
}

/// Which form of the smooth Heaviside to use (§3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeavisideKind {
    /// `Ĥ = (H(φ) − H(0)) / (H(1) − H(0))`: exactly 0 and 1 at the pure phases (default).
    #[default]
    Rescaled,
    /// The paper's `H(φ) = ½[tanh((φ − a)/h) + 1]` (Eq. 13); `H(0) > 0`.
    Raw,
}

/// Smooth Heaviside `H(φ) = ½[tanh((φ − a)/h) + 1]`, raw or rescaled (§3, Eq. 13).
///
/// No clamping: φ may leave [0, 1] slightly (transport over/undershoot), and both forms stay
/// smooth, strictly increasing and bounded there. The raw form stays in (0, 1); the rescaled
/// form goes slightly below 0 for φ < 0 (never below `−H(0)/(H(1) − H(0))`, ≈ −4.5e-5 for
/// `a = 0.5`, `h = 0.1`) and slightly above 1 for φ > 1. Callers that need a non-negative
/// weight (e.g. the `H > H_tol` test of §2) see it as "no solid". `width` must be > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heaviside {
    /// Centre `a` (default 0.5).
    center: f64,
    /// Slope width `h` (default 0.1).
    width: f64,
    /// Raw or rescaled (default rescaled).
    kind: HeavisideKind,
    /// `H(0)` and `H(1) − H(0)` of the raw form, kept so that an evaluation costs one `exp`
    /// (the terms evaluate H at every point).
    offset: f64,
    scale: f64,
}

impl Default for Heaviside {
    fn default() -> Self {
        Self::new(0.5, 0.1, HeavisideKind::Rescaled)
    }
}

impl Heaviside {
    pub fn new(center: f64, width: f64, kind: HeavisideKind) -> Self {
        let raw = |phi: f64| logistic(center, width, phi);
        let offset = raw(0.0);
        Self { center, width, kind, offset, scale: raw(1.0) - offset }
    }

    /// The same centre and width, of `kind`.
    pub fn with_kind(self, kind: HeavisideKind) -> Self {
        Self::new(self.center, self.width, kind)
    }

    pub fn center(&self) -> f64 {
        self.center
    }

    pub fn width(&self) -> f64 {
        self.width
    }

    /// `(offset, scale)` with `H = (H_raw − offset) / scale` in the selected form: `(H(0), H(1) −
    /// H(0))` rescaled, `(0, 1)` raw.
    pub fn rescaling(&self) -> (f64, f64) {
        match self.kind {
            HeavisideKind::Raw => (0.0, 1.0),
            HeavisideKind::Rescaled => (self.offset, self.scale),
        }
    }

    /// Raw `H(φ) = ½[tanh((φ − a)/h) + 1]`, evaluated as the equal logistic
    /// `1 / (1 + e^{−2(φ−a)/h})` for full relative accuracy near 0.
    pub fn raw(&self, phi: f64) -> f64 {
        logistic(self.center, self.width, phi)
    }

    /// Raw `H'(φ) = (1 − tanh²)/(2h) = 2 H (1 − H) / h`.
    pub fn raw_deriv(&self, phi: f64) -> f64 {
        let h = self.raw(phi);
        2.0 * h * (1.0 - h) / self.width
    }

    /// Raw `H''(φ) = 2 H' (1 − 2H) / h`.
    pub fn raw_second_deriv(&self, phi: f64) -> f64 {
        self.raw_all(phi).2
    }

    /// Raw `(H, H', H'')` from one logistic.
    fn raw_all(&self, phi: f64) -> (f64, f64, f64) {
        let h = self.raw(phi);
        let d = 2.0 * h * (1.0 - h) / self.width;
        (h, d, 2.0 * d * (1.0 - 2.0 * h) / self.width)
    }

    /// `(H, H', H'')` of the selected form: `H` raw, or `Ĥ(φ) = (H(φ) − H(0)) / (H(1) − H(0))`
    /// rescaled (§3).
    pub fn value_derivs(&self, phi: f64) -> (f64, f64, f64) {
        let (h, d, d2) = self.raw_all(phi);
        match self.kind {
            HeavisideKind::Raw => (h, d, d2),
            // (x − x)/s = 0 and s/s = 1 exactly in IEEE arithmetic: exact pure phases.
            HeavisideKind::Rescaled => ((h - self.offset) / self.scale, d / self.scale, d2 / self.scale),
        }
    }

    /// `(H, H')` of the selected form.
    pub fn value_deriv(&self, phi: f64) -> (f64, f64) {
        let (h, d, _) = self.value_derivs(phi);
        (h, d)
    }

    /// `H(φ)` (raw) or `Ĥ(φ)` (rescaled), §3.
    pub fn value(&self, phi: f64) -> f64 {
        match self.kind {
            HeavisideKind::Raw => self.raw(phi),
            HeavisideKind::Rescaled => (self.raw(phi) - self.offset) / self.scale,
        }
    }

    /// `dH/dφ` of the selected form.
    pub fn deriv(&self, phi: f64) -> f64 {
        self.value_deriv(phi).1
    }

    /// `d²H/dφ²` of the selected form.
    pub fn second_deriv(&self, phi: f64) -> f64 {
        self.value_derivs(phi).2
    }
}

/// `1 / (1 + e^{−2(φ−a)/h})`. Remembers its last argument: the several terms at a quadrature
/// point each evaluate `H` at the same φ, and the `exp` is most of their cost there.
fn logistic(center: f64, width: f64, phi: f64) -> f64 {
    use std::cell::Cell;
    thread_local! {
        static LAST: Cell<([u64; 3], f64)> = const { Cell::new(([u64::MAX; 3], 0.0)) };
    }
    let key = [center.to_bits(), width.to_bits(), phi.to_bits()];
    LAST.with(|last| {
        let (k, v) = last.get();
        if k == key {
            return v;
        }
        let v = 1.0 / (1.0 + (-2.0 * (phi - center) / width).exp());
        last.set((key, v));
        v
    })
}

/// Initial profile `φ₀ = ½[1 − tanh(d / (√2 w))]` from a signed distance `d` (negative
/// inside) and interface width `w` (§3).
///
/// Its `tanh` scale is `√2 w`: it is the 1D equilibrium of `ε² φ'' = W'(φ)` for `ε = w`.
pub fn initial_profile(d: f64, w: f64) -> f64 {
    0.5 * (1.0 - (d / (std::f64::consts::SQRT_2 * w)).tanh())
}

/// Signed distance to a disc: `|p − c| − r` (negative inside).
pub fn disc_distance(p: &Vector2<f64>, center: &Vector2<f64>, radius: f64) -> f64 {
    (p - center).norm() - radius
}

/// Exact signed distance to the axis-aligned rectangle `[lower, upper]` (negative inside),
/// including the Euclidean distance to the nearest corner in the corner regions.
pub fn rectangle_distance(p: &Vector2<f64>, lower: &Vector2<f64>, upper: &Vector2<f64>) -> f64 {
    let center = (lower + upper) * 0.5;
    let half = (upper - lower) * 0.5;
    // q > 0 component-wise means outside that slab.
    let q = (p - center).abs() - half;
    let outside = q.map(|v| v.max(0.0)).norm();
    let inside = q.x.max(q.y).min(0.0);
    outside + inside
}

/// Signed distance to a union: `min(d₁, d₂)`.
///
/// Exact outside the union; inside an overlap it bounds `|d|` from below, which is all the
/// initial profile needs (`φ₀ ≈ 1` there anyway).
pub fn union_distance(d1: f64, d2: f64) -> f64 {
    d1.min(d2)
}

/// A simple body a case can describe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Disc { center: Vector2<f64>, radius: f64 },
    Rectangle { lower: Vector2<f64>, upper: Vector2<f64> },
}

impl Shape {
    /// Signed distance from `p` (negative inside).
    pub fn signed_distance(&self, p: &Vector2<f64>) -> f64 {
        match self {
            Shape::Disc { center, radius } => disc_distance(p, center, *radius),
            Shape::Rectangle { lower, upper } => rectangle_distance(p, lower, upper),
        }
    }
}

/// Signed distance to the union of `shapes` (`+∞` for none, i.e. no solid anywhere).
pub fn shapes_distance(shapes: &[Shape], p: &Vector2<f64>) -> f64 {
    shapes.iter().map(|s| s.signed_distance(p)).fold(f64::INFINITY, union_distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn central(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-6;
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn double_well_values_and_derivatives() {
        assert_eq!(double_well(0.0), 0.0);
        assert_eq!(double_well(1.0), 0.0);
        assert_eq!(double_well(0.5), 0.0625);
        assert_eq!(double_well_deriv(0.0), 0.0);
        assert_eq!(double_well_deriv(0.5), 0.0);
        assert_eq!(double_well_deriv(1.0), 0.0);
        for phi in [-0.2, 0.0, 0.1, 0.3, 0.5, 0.77, 1.0, 1.15] {
            assert!(close(central(double_well, phi), double_well_deriv(phi), 1e-8));
            // The paper's form φ(4φ² − 6φ + 2).
            let paper = phi * (4.0 * phi * phi - 6.0 * phi + 2.0);
            assert!((paper - double_well_deriv(phi)).abs() < 1e-14);
            assert!(close(central(double_well_deriv, phi), double_well_second_deriv(phi), 1e-8));
        }
    }

    #[test]
    fn heaviside_pure_phases() {
        let r = Heaviside::default();
        assert_eq!(r.kind, HeavisideKind::Rescaled);
        assert_eq!(r.value(0.0), 0.0);
        assert_eq!(r.value(1.0), 1.0);
        assert!((r.value(0.5) - 0.5).abs() < 1e-15);

        let raw = Heaviside::default().with_kind(HeavisideKind::Raw);
        // H(0) = ½[1 − tanh 5] = 4.5398e-5 for h = 0.1 (§3).
        let h0 = raw.value(0.0);
        assert!((h0 - 0.5 * (1.0 - 5f64.tanh())).abs() < 1e-15);
        assert!((h0 - 4.5398e-5).abs() < 1e-9, "{h0}");
        assert!((raw.value(1.0) - (1.0 - h0)).abs() < 1e-15);
        assert_eq!(raw.value(0.5), 0.5);
    }

    #[test]
    fn heaviside_matches_tanh_form() {
        let raw = Heaviside::new(0.4, 0.07, HeavisideKind::Raw);
        for phi in [-0.3f64, 0.0, 0.2, 0.4, 0.6, 1.0, 1.3] {
            let tanh_form = 0.5 * (((phi - 0.4) / 0.07).tanh() + 1.0);
            assert!((raw.value(phi) - tanh_form).abs() < 1e-15);
        }
    }

    /// The remembered last evaluation answers only the same φ of the same profile: two
    /// profiles and two φ interleaved each get their own exact value.
    #[test]
    fn heaviside_remembers_only_its_own_last_value() {
        let (a, b) = (Heaviside::default(), Heaviside::new(0.4, 0.07, HeavisideKind::Raw));
        let direct = |c: f64, w: f64, phi: f64| 1.0 / (1.0 + (-2.0 * (phi - c) / w).exp());
        for phi in [0.3, 0.3, 0.45, 0.3, -0.0, 0.0] {
            assert_eq!(a.raw(phi), direct(0.5, 0.1, phi));
            assert_eq!(b.raw(phi), direct(0.4, 0.07, phi));
            assert_eq!(a.raw(phi), direct(0.5, 0.1, phi));
        }
    }

    #[test]
    fn heaviside_derivatives_match_fd() {
        for kind in [HeavisideKind::Raw, HeavisideKind::Rescaled] {
            for (a, h) in [(0.5, 0.1), (0.3, 0.05), (0.6, 0.3)] {
                let hv = Heaviside::new(a, h, kind);
                for phi in [-0.1, 0.0, 0.25, 0.45, 0.5, 0.62, 1.0, 1.1] {
                    assert!(close(central(|x| hv.value(x), phi), hv.deriv(phi), 1e-6));
                    assert!(close(central(|x| hv.deriv(x), phi), hv.second_deriv(phi), 1e-6));
                }
            }
        }
    }

    #[test]
    fn heaviside_outside_unit_interval() {
        // Not clamped: smooth and monotone, rescaled dips just below 0 and above 1.
        let r = Heaviside::default();
        let below = r.value(-0.05);
        assert!(below < 0.0 && below > -5e-5, "{below}");
        assert!(r.value(1.05) > 1.0 && r.value(1.05) < 1.0 + 5e-5);
        assert!(r.deriv(-0.05) > 0.0 && r.deriv(1.05) > 0.0);
        assert!(r.value(-1e3).is_finite() && r.value(1e3).is_finite());
        assert!(r.deriv(-1e3) == 0.0 && r.deriv(1e3) == 0.0);
    }

    #[test]
    fn initial_profile_values() {
        assert_eq!(initial_profile(0.0, 0.1), 0.5);
        assert!(initial_profile(-1.0, 0.05) > 1.0 - 1e-9);
        assert!(initial_profile(1.0, 0.05) < 1e-9);
        // φ₀ is the equilibrium profile of ε²φ'' = W'(φ) with ε = w.
        let w = 0.2;
        let eps = w;
        for d in [-0.3, -0.1, 0.05, 0.2] {
            let h = 1e-4;
            let phi = initial_profile(d, w);
            let lap = (initial_profile(d + h, w) - 2.0 * phi + initial_profile(d - h, w)) / (h * h);
            assert!((eps * eps * lap - double_well_deriv(phi)).abs() < 1e-6);
        }
        // Symmetry φ₀(−d) = 1 − φ₀(d).
        assert!((initial_profile(-0.07, 0.1) + initial_profile(0.07, 0.1) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn disc_distances() {
        let c = Vector2::new(1.0, 2.0);
        assert_eq!(disc_distance(&c, &c, 0.5), -0.5);
        assert!((disc_distance(&Vector2::new(4.0, 6.0), &c, 0.5) - 4.5).abs() < 1e-15);
        assert!(disc_distance(&Vector2::new(1.5, 2.0), &c, 0.5).abs() < 1e-15);
    }

    #[test]
    fn rectangle_distances() {
        let lo = Vector2::new(0.0, 0.0);
        let up = Vector2::new(4.0, 2.0);
        let d = |x: f64, y: f64| rectangle_distance(&Vector2::new(x, y), &lo, &up);
        // Inside: distance to the nearest side.
        assert!((d(2.0, 1.0) + 1.0).abs() < 1e-15);
        assert!((d(0.5, 1.0) + 0.5).abs() < 1e-15);
        assert!((d(3.0, 1.8) + 0.2).abs() < 1e-15);
        // On the boundary.
        assert_eq!(d(4.0, 1.0), 0.0);
        // Outside, facing a side.
        assert!((d(2.0, 3.5) - 1.5).abs() < 1e-15);
        assert!((d(-1.0, 1.0) - 1.0).abs() < 1e-15);
        // Corner region: Euclidean distance to the corner (4, 2).
        assert!((d(7.0, 6.0) - 5.0).abs() < 1e-15);
        assert!((d(-3.0, -4.0) - 5.0).abs() < 1e-15);
    }

    #[test]
    fn unions() {
        assert_eq!(union_distance(0.3, -0.2), -0.2);
        let shapes = [
            Shape::Disc { center: Vector2::new(0.0, 0.0), radius: 1.0 },
            Shape::Rectangle { lower: Vector2::new(3.0, -1.0), upper: Vector2::new(5.0, 1.0) },
        ];
        let d = |x: f64, y: f64| shapes_distance(&shapes, &Vector2::new(x, y));
        assert!((d(0.0, 0.0) + 1.0).abs() < 1e-15);
        assert!((d(4.0, 0.0) + 1.0).abs() < 1e-15);
        // Midway between the two: 1.0 from both.
        assert!((d(2.0, 0.0) - 1.0).abs() < 1e-15);
        assert!((d(1.5, 0.0) - 0.5).abs() < 1e-15);
        assert_eq!(shapes_distance(&[], &Vector2::zeros()), f64::INFINITY);
    }
}
