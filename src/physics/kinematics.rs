//! Eulerian kinematics from the reference map (formulation §2, paper Eqs. 4, 14).
//!
//! The solver carries `ξ(x, t)`, so the deformation gradient is the inverse of its gradient:
//! `F = (∇ξ)⁻¹`, `J = det F = 1 / det ∇ξ`. Plane strain: the 3×3 `F` is `diag(F₂ₓ₂, 1)`.
//!
//! Index convention: `(∇ξ)_{ij} = ∂ξ_i/∂x_j`.

use std::fmt;

use nalgebra::Matrix2;

/// `det ∇ξ ≤ 0` or non-finite data: `F = (∇ξ)⁻¹` does not exist as a deformation (§2).
///
/// The solver treats this as a domain error (reject the step, retry smaller), never a NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DomainError {
    /// The offending `det ∇ξ` (may be NaN or infinite).
    pub det_grad_xi: f64,
}

impl fmt::Display for DomainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "reference map is folded or degenerate: det ∇ξ = {:e} (must be finite and > 0)",
            self.det_grad_xi
        )
    }
}

impl std::error::Error for DomainError {}

/// Kinematic quantities at one point, computed once from `∇ξ` (§2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// `∇ξ`, `(∇ξ)_{ij} = ∂ξ_i/∂x_j`.
    pub grad_xi: Matrix2<f64>,
    /// `F = (∇ξ)⁻¹`.
    pub f: Matrix2<f64>,
    /// `det ∇ξ` (= `1/J`, also the current-to-reference volume ratio).
    pub det_grad_xi: f64,
    /// `J = det F = 1 / det ∇ξ`.
    pub j: f64,
}

/// `F = (∇ξ)⁻¹`, `J = 1 / det ∇ξ` (§2).
///
/// Errors when `det ∇ξ ≤ 0`, when any entry or `det ∇ξ` is non-finite, or when `J` overflows.
pub fn kinematics(grad_xi: &Matrix2<f64>) -> Result<Kinematics, DomainError> {
    let det = grad_xi.determinant();
    let err = DomainError { det_grad_xi: det };
    if !(det.is_finite() && det > 0.0) || grad_xi.iter().any(|v| !v.is_finite()) {
        return Err(err);
    }
    let j = 1.0 / det;
    // Explicit adjugate inverse: no unwrap, and exact at ∇ξ = I.
    let f = cofactor(grad_xi).transpose() * j;
    if !j.is_finite() || f.iter().any(|v| !v.is_finite()) {
        return Err(err);
    }
    Ok(Kinematics { grad_xi: *grad_xi, f, det_grad_xi: det, j })
}

/// Cofactor matrix `cof A = det(A) A⁻ᵀ`, i.e. `∂ det A / ∂A` (defined for any `A`).
pub fn cofactor(a: &Matrix2<f64>) -> Matrix2<f64> {
    Matrix2::new(a[(1, 1)], -a[(1, 0)], -a[(0, 1)], a[(0, 0)])
}

/// In-plane part of the plane-strain left Cauchy–Green tensor, `B₂ₓ₂ = F Fᵀ` (§2).
pub fn left_cauchy_green(f: &Matrix2<f64>) -> Matrix2<f64> {
    f * f.transpose()
}

/// 3D trace of the plane-strain `B = diag(B₂ₓ₂, 1)`: `tr B₃ = tr B₂ₓ₂ + 1` (§2).
pub fn trace_b3(b: &Matrix2<f64>) -> f64 {
    b.trace() + 1.0
}

impl Kinematics {
    /// `B₂ₓ₂ = F Fᵀ` (§2).
    pub fn left_cauchy_green(&self) -> Matrix2<f64> {
        left_cauchy_green(&self.f)
    }

    /// `tr B₃ = tr(F Fᵀ) + 1` (§2, plane strain `B₃₃ = 1`).
    pub fn trace_b3(&self) -> f64 {
        trace_b3(&self.left_cauchy_green())
    }

    /// Directional derivative of `F = (∇ξ)⁻¹`: `dF[δG] = −F δG F`.
    pub fn d_f(&self, d_grad_xi: &Matrix2<f64>) -> Matrix2<f64> {
        -(self.f * d_grad_xi * self.f)
    }

    /// Directional derivative of `J = 1/det ∇ξ`: `dJ[δG] = −J tr(F δG)`.
    pub fn d_j(&self, d_grad_xi: &Matrix2<f64>) -> f64 {
        -self.j * (self.f * d_grad_xi).trace()
    }

    /// Directional derivative of `B₂ₓ₂ = F Fᵀ`: `dB = dF Fᵀ + F dFᵀ` with `dF = −F δG F`.
    pub fn d_b(&self, d_grad_xi: &Matrix2<f64>) -> Matrix2<f64> {
        let df_ft = self.d_f(d_grad_xi) * self.f.transpose();
        df_ft + df_ft.transpose()
    }

    /// Gradient `∂J/∂(∇ξ)_{kl} = −J F_{lk}`, i.e. the matrix `−J Fᵀ`.
    pub fn grad_j(&self) -> Matrix2<f64> {
        -self.j * self.f.transpose()
    }
}

/// The unit matrix `E_{kl}` (1 at `(k, l)`), the direction of `∂/∂(∇ξ)_{kl}`.
pub(crate) fn unit(k: usize, l: usize) -> Matrix2<f64> {
    let mut e = Matrix2::zeros();
    e[(k, l)] = 1.0;
    e
}

#[cfg(test)]
pub(crate) mod test_util {
    use nalgebra::Matrix2;

    /// Tiny deterministic LCG (Knuth MMIX constants), uniform in [-1, 1).
    pub struct Lcg(pub u64);

    impl Lcg {
        pub fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }

        /// `I + amp·R` with `R` uniform in [-1, 1)⁴, redrawn until `det > 0.2`.
        pub fn near_identity(&mut self, amp: f64) -> Matrix2<f64> {
            loop {
                let m = Matrix2::identity()
                    + amp * Matrix2::new(self.next(), self.next(), self.next(), self.next());
                if m.determinant() > 0.2 {
                    return m;
                }
            }
        }
    }

    /// `max |a − b|` over entries.
    pub fn max_abs_diff(a: &Matrix2<f64>, b: &Matrix2<f64>) -> f64 {
        (a - b).abs().max()
    }

    pub fn rotation(theta: f64) -> Matrix2<f64> {
        let (s, c) = theta.sin_cos();
        Matrix2::new(c, -s, s, c)
    }
}

#[cfg(test)]
mod tests {
    use super::test_util::*;
    use super::*;

    #[test]
    fn identity_gives_identity() {
        let k = kinematics(&Matrix2::identity()).expect("I is admissible");
        assert_eq!(k.f, Matrix2::identity());
        assert_eq!(k.j, 1.0);
        assert_eq!(k.det_grad_xi, 1.0);
        assert_eq!(k.left_cauchy_green(), Matrix2::identity());
        assert_eq!(k.trace_b3(), 3.0);
    }

    #[test]
    fn f_is_inverse_and_j_is_det_f() {
        let mut rng = Lcg(7);
        for _ in 0..20 {
            let g = rng.near_identity(0.5);
            let k = kinematics(&g).expect("det > 0");
            assert!(max_abs_diff(&(k.f * g), &Matrix2::identity()) < 1e-13);
            assert!((k.j - k.f.determinant()).abs() < 1e-13 * k.j);
            assert!((k.j * k.det_grad_xi - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn stretch_gives_known_b() {
        // ∇ξ = diag(1/2, 1/3) ⇒ F = diag(2, 3), J = 6, B = diag(4, 9), tr B₃ = 14.
        let k = kinematics(&Matrix2::new(0.5, 0.0, 0.0, 1.0 / 3.0)).expect("det > 0");
        assert!(max_abs_diff(&k.f, &Matrix2::new(2.0, 0.0, 0.0, 3.0)) < 1e-15);
        assert!((k.j - 6.0).abs() < 1e-14);
        assert!((k.trace_b3() - 14.0).abs() < 1e-13);
    }

    #[test]
    fn domain_errors() {
        let bad = [
            Matrix2::zeros(),
            Matrix2::new(1.0, 0.0, 0.0, -1.0),     // reflection, det < 0
            Matrix2::new(1.0, 2.0, 0.5, 1.0),      // det = 0
            Matrix2::new(f64::NAN, 0.0, 0.0, 1.0), // NaN
            Matrix2::new(f64::INFINITY, 0.0, 0.0, 1.0),
            Matrix2::new(1e-300, 0.0, 0.0, 1e-300), // det underflows to 0
            Matrix2::new(1e-160, 0.0, 0.0, 1e-160), // det > 0 but J overflows
        ];
        for g in bad {
            let e = kinematics(&g).expect_err("must be rejected");
            assert!(!e.to_string().is_empty());
        }
        let e = kinematics(&Matrix2::new(1.0, 0.0, 0.0, -2.0)).unwrap_err();
        assert_eq!(e.det_grad_xi, -2.0);
    }

    #[test]
    fn derivatives_match_central_fd() {
        let mut rng = Lcg(42);
        let h = 1e-6;
        for _ in 0..10 {
            let g = rng.near_identity(0.4);
            let k = kinematics(&g).expect("det > 0");
            let dg = Matrix2::new(rng.next(), rng.next(), rng.next(), rng.next());
            let kp = kinematics(&(g + h * dg)).expect("det > 0");
            let km = kinematics(&(g - h * dg)).expect("det > 0");
            let fd_f = (kp.f - km.f) / (2.0 * h);
            let fd_j = (kp.j - km.j) / (2.0 * h);
            let fd_b = (kp.left_cauchy_green() - km.left_cauchy_green()) / (2.0 * h);
            let df = k.d_f(&dg);
            let db = k.d_b(&dg);
            assert!(max_abs_diff(&fd_f, &df) < 1e-6 * df.abs().max().max(1.0));
            assert!((fd_j - k.d_j(&dg)).abs() < 1e-6 * k.d_j(&dg).abs().max(1.0));
            assert!(max_abs_diff(&fd_b, &db) < 1e-6 * db.abs().max().max(1.0));
            // grad_j is the same derivative as a gradient: ∂J/∂G : δG = dJ[δG].
            assert!((k.grad_j().component_mul(&dg).sum() - k.d_j(&dg)).abs() < 1e-12);
            // cofactor is ∂ det/∂G.
            let fd_det = ((g + h * dg).determinant() - (g - h * dg).determinant()) / (2.0 * h);
            assert!((cofactor(&g).component_mul(&dg).sum() - fd_det).abs() < 1e-8);
        }
    }
}
