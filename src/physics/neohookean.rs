//! Compressible neo-Hookean solid in plane strain (formulation §2, §8; paper Eqs. 15, 25).
//!
//! `σ_s = G J^{-5/3} dev B + κ (J − 1) I`, with the 3×3 `B = diag(F₂ₓ₂ F₂ₓ₂ᵀ, 1)` and
//! `dev B = B − (tr B / 3) I` using the 3D trace. All inputs are `∇ξ`; `F = (∇ξ)⁻¹`.
//!
//! The stress is split into a deviatoric part `G J^{-5/3} dev B` and a volumetric coefficient
//! `p = κ (J − 1)` (times `I`) because the solver integrates the latter with one-point quadrature
//! (selective reduced integration against volumetric locking, §4.5).

use nalgebra::{Matrix2, Matrix3};

use super::kinematics::{cofactor, kinematics, unit, DomainError, Kinematics};

/// Derivative of a 2×2 stress with respect to `∇ξ`: `t[k][l] = ∂σ/∂(∇ξ)_{kl}`.
pub type Tangent = [[Matrix2<f64>; 2]; 2];

/// Compressible neo-Hookean material (§2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookean {
    /// Shear modulus `G`.
    pub shear: f64,
    /// Bulk modulus `κ`.
    pub bulk: f64,
}

/// `J = det F` and `F⁻ᵀ` of a deformation gradient (total-Lagrangian form). A non-positive or
/// non-finite `J` is the same domain error as a folded reference map (`det ∇ξ = 1/J`).
pub fn deformation(f: &Matrix2<f64>) -> Result<(f64, Matrix2<f64>), DomainError> {
    let j = f.determinant();
    let err = DomainError { det_grad_xi: if j != 0.0 { 1.0 / j } else { f64::NAN } };
    if !(j.is_finite() && j > 0.0) || f.iter().any(|v| !v.is_finite()) {
        return Err(err);
    }
    let finv_t = cofactor(f) / j;
    if finv_t.iter().any(|v| !v.is_finite()) {
        return Err(err);
    }
    Ok((j, finv_t))
}

/// `tr B₃` and the in-plane `dev B` (3D trace) of a plane-strain `B₂ₓ₂`.
fn dev_b(b: &Matrix2<f64>) -> (f64, Matrix2<f64>) {
    let tr = b.trace() + 1.0;
    (tr, b - Matrix2::identity() * (tr / 3.0))
}

impl NeoHookean {
    pub fn new(shear: f64, bulk: f64) -> Self {
        Self { shear, bulk }
    }

    /// Young's modulus `E = 9κG / (3κ + G)` (§9).
    pub fn youngs_modulus(&self) -> f64 {
        9.0 * self.bulk * self.shear / (3.0 * self.bulk + self.shear)
    }

    /// Poisson's ratio `ν = (3κ − 2G) / (2(3κ + G))` (§9).
    pub fn poisson_ratio(&self) -> f64 {
        (3.0 * self.bulk - 2.0 * self.shear) / (2.0 * (3.0 * self.bulk + self.shear))
    }

    /// In-plane deviatoric part `G J^{-5/3} dev B` (§2).
    fn dev_from(&self, k: &Kinematics) -> Matrix2<f64> {
        let (_, dev) = dev_b(&k.left_cauchy_green());
        dev * (self.shear * k.j.powf(-5.0 / 3.0))
    }

    /// In-plane Cauchy stress `σ_s = G J^{-5/3} dev B + κ (J − 1) I` (§2, Eq. 15).
    pub fn cauchy(&self, grad_xi: &Matrix2<f64>) -> Result<Matrix2<f64>, DomainError> {
        let k = kinematics(grad_xi)?;
        Ok(self.dev_from(&k) + Matrix2::identity() * (self.bulk * (k.j - 1.0)))
    }

    /// Out-of-plane `σ₃₃ = G J^{-5/3} (1 − tr B₃ / 3) + κ (J − 1)` (§2, `B₃₃ = 1`).
    pub fn cauchy_zz(&self, grad_xi: &Matrix2<f64>) -> Result<f64, DomainError> {
        let k = kinematics(grad_xi)?;
        let tr = k.trace_b3();
        Ok(self.shear * k.j.powf(-5.0 / 3.0) * (1.0 - tr / 3.0) + self.bulk * (k.j - 1.0))
    }

    /// Full 3×3 Cauchy stress `diag(σ₂ₓ₂, σ₃₃)` (plane strain: `σ₁₃ = σ₂₃ = 0`).
    pub fn cauchy_3d(&self, grad_xi: &Matrix2<f64>) -> Result<Matrix3<f64>, DomainError> {
        let s = self.cauchy(grad_xi)?;
        let szz = self.cauchy_zz(grad_xi)?;
        Ok(Matrix3::new(s[(0, 0)], s[(0, 1)], 0.0, s[(1, 0)], s[(1, 1)], 0.0, 0.0, 0.0, szz))
    }

    /// Von Mises stress `√(3/2 s:s)`, `s = σ − (tr σ / 3) I` of the full 3×3 `σ`.
    pub fn von_mises(&self, grad_xi: &Matrix2<f64>) -> Result<f64, DomainError> {
        let s = self.cauchy_3d(grad_xi)?;
        let dev = s - Matrix3::identity() * (s.trace() / 3.0);
        Ok((1.5 * dev.norm_squared()).sqrt())
    }

    /// Deviatoric stress `G J^{-5/3} dev B` (in-plane, §2), integrated at full quadrature.
    pub fn cauchy_deviatoric(&self, grad_xi: &Matrix2<f64>) -> Result<Matrix2<f64>, DomainError> {
        Ok(self.dev_from(&kinematics(grad_xi)?))
    }

    /// Volumetric coefficient `p = κ (J − 1)`; the volumetric stress is `p I` (§2, §4.5).
    pub fn cauchy_volumetric(&self, grad_xi: &Matrix2<f64>) -> Result<f64, DomainError> {
        let k = kinematics(grad_xi)?;
        Ok(self.bulk * (k.j - 1.0))
    }

    /// `G J^{-5/3} dev B` and its exact tangent `t[k][l] = ∂/∂(∇ξ)_{kl}`.
    ///
    /// `d(J^{-5/3}) = −(5/3) J^{-8/3} dJ`, `dB = dF Fᵀ + F dFᵀ`, `dF = −F δG F`,
    /// `dJ = −J tr(F δG)`.
    pub fn cauchy_deviatoric_tangent(
        &self,
        grad_xi: &Matrix2<f64>,
    ) -> Result<(Matrix2<f64>, Tangent), DomainError> {
        let k = kinematics(grad_xi)?;
        Ok(self.dev_tangent_from(&k))
    }

    fn dev_tangent_from(&self, k: &Kinematics) -> (Matrix2<f64>, Tangent) {
        let (_, dev) = dev_b(&k.left_cauchy_green());
        let c = self.shear * k.j.powf(-5.0 / 3.0);
        let dc_dj = -5.0 / 3.0 * c / k.j;
        let sigma = dev * c;
        let mut t: Tangent = [[Matrix2::zeros(); 2]; 2];
        for (kk, row) in t.iter_mut().enumerate() {
            for (l, entry) in row.iter_mut().enumerate() {
                let dg = unit(kk, l);
                let db = k.d_b(&dg);
                let ddev = db - Matrix2::identity() * (db.trace() / 3.0);
                *entry = dev * (dc_dj * k.d_j(&dg)) + ddev * c;
            }
        }
        (sigma, t)
    }

    /// `p = κ (J − 1)` and its gradient `∂p/∂(∇ξ) = −κ J Fᵀ` (entry `(k, l)` = `∂p/∂(∇ξ)_{kl}`).
    pub fn cauchy_volumetric_gradient(
        &self,
        grad_xi: &Matrix2<f64>,
    ) -> Result<(f64, Matrix2<f64>), DomainError> {
        let k = kinematics(grad_xi)?;
        Ok((self.bulk * (k.j - 1.0), k.grad_j() * self.bulk))
    }

    /// Full in-plane `σ_s` and its exact tangent `t[k][l] = ∂σ_s/∂(∇ξ)_{kl}` (§2).
    pub fn cauchy_tangent(&self, grad_xi: &Matrix2<f64>) -> Result<(Matrix2<f64>, Tangent), DomainError> {
        let k = kinematics(grad_xi)?;
        let (mut sigma, mut t) = self.dev_tangent_from(&k);
        sigma += Matrix2::identity() * (self.bulk * (k.j - 1.0));
        let dp = k.grad_j() * self.bulk;
        for (kk, row) in t.iter_mut().enumerate() {
            for (l, entry) in row.iter_mut().enumerate() {
                *entry += Matrix2::identity() * dp[(kk, l)];
            }
        }
        Ok((sigma, t))
    }

    /// Isochoric energy per reference volume `G/2 (J^{-2/3} tr B₃ − 3)` (§8).
    pub fn strain_energy_deviatoric(&self, grad_xi: &Matrix2<f64>) -> Result<f64, DomainError> {
        let k = kinematics(grad_xi)?;
        Ok(0.5 * self.shear * (k.j.powf(-2.0 / 3.0) * k.trace_b3() - 3.0))
    }

    /// Volumetric energy per reference volume `κ/2 (J − 1)²` (§8).
    pub fn strain_energy_volumetric(&self, grad_xi: &Matrix2<f64>) -> Result<f64, DomainError> {
        let k = kinematics(grad_xi)?;
        Ok(0.5 * self.bulk * (k.j - 1.0).powi(2))
    }

    /// `W_s(F) = G/2 (J^{-2/3} tr B₃ − 3) + κ/2 (J − 1)²` per reference volume (§8).
    ///
    /// Consistent with the stress: `σ_s = (1/J) (∂W_s/∂F) Fᵀ`.
    pub fn strain_energy(&self, grad_xi: &Matrix2<f64>) -> Result<f64, DomainError> {
        Ok(self.strain_energy_deviatoric(grad_xi)? + self.strain_energy_volumetric(grad_xi)?)
    }

    /// `P_dev = G J^{-2/3} (F − (tr B₃/3) F⁻ᵀ)` and its exact tangent `t[k][l] = ∂P_dev/∂F_kl`:
    /// the deviatoric first Piola–Kirchhoff stress of the total-Lagrangian form, `J σ_dev F⁻ᵀ`
    /// with `σ_dev = G J^{-5/3} dev B` (§2 pulled back; `∂/∂F` of `G/2 (J^{-2/3} tr B₃ − 3)`).
    ///
    /// `dP[E] = c [E − ⅔(F⁻ᵀ:E)(F − ⅓ tr B₃ F⁻ᵀ) − ⅔(F:E) F⁻ᵀ + ⅓ tr B₃ F⁻ᵀ Eᵀ F⁻ᵀ]`,
    /// `c = G J^{-2/3}` (from `dJ = J F⁻ᵀ:E`, `d tr B₃ = 2 F:E`, `dF⁻ᵀ = −F⁻ᵀ Eᵀ F⁻ᵀ`).
    pub fn piola_deviatoric_tangent(&self, f: &Matrix2<f64>) -> Result<(Matrix2<f64>, Tangent), DomainError> {
        let (j, finv_t) = deformation(f)?;
        let tr = (f * f.transpose()).trace() + 1.0;
        let c = self.shear * j.powf(-2.0 / 3.0);
        let core = f - finv_t * (tr / 3.0);
        let mut t: Tangent = [[Matrix2::zeros(); 2]; 2];
        for (k, row) in t.iter_mut().enumerate() {
            for (l, entry) in row.iter_mut().enumerate() {
                let e = unit(k, l);
                let dlogj = finv_t[(k, l)];
                let dtr = 2.0 * f[(k, l)];
                *entry = (e - core * (2.0 / 3.0 * dlogj) - finv_t * (dtr / 3.0)
                    + finv_t * e.transpose() * finv_t * (tr / 3.0))
                    * c;
            }
        }
        Ok((core * c, t))
    }

    /// `P_vol = κ (J − 1) cof F` (`cof F = J F⁻ᵀ`) and its exact tangent
    /// `dP[E] = κ (cof F : E) cof F + κ (J − 1) cof E`: the volumetric first Piola–Kirchhoff
    /// stress `J κ (J − 1) F⁻ᵀ` (§2 pulled back, integrated at one point under SRI, §4.5).
    pub fn piola_volumetric_tangent(&self, f: &Matrix2<f64>) -> Result<(Matrix2<f64>, Tangent), DomainError> {
        let (j, _) = deformation(f)?;
        let cof = cofactor(f);
        let mut t: Tangent = [[Matrix2::zeros(); 2]; 2];
        for (k, row) in t.iter_mut().enumerate() {
            for (l, entry) in row.iter_mut().enumerate() {
                *entry = (cof * cof[(k, l)] + cofactor(&unit(k, l)) * (j - 1.0)) * self.bulk;
            }
        }
        Ok((cof * (self.bulk * (j - 1.0)), t))
    }

    /// The whole first Piola–Kirchhoff stress `P = J σ_s F⁻ᵀ = ∂W_s/∂F` and its exact tangent.
    pub fn piola_tangent(&self, f: &Matrix2<f64>) -> Result<(Matrix2<f64>, Tangent), DomainError> {
        let (pd, mut t) = self.piola_deviatoric_tangent(f)?;
        let (pv, tv) = self.piola_volumetric_tangent(f)?;
        for k in 0..2 {
            for l in 0..2 {
                t[k][l] += tv[k][l];
            }
        }
        Ok((pd + pv, t))
    }

    /// Energy per current volume `W_s / J = W_s det ∇ξ` (§8: elastic energy `∫ H c(H) W_s / J`).
    pub fn energy_density_current(&self, grad_xi: &Matrix2<f64>) -> Result<f64, DomainError> {
        let k = kinematics(grad_xi)?;
        Ok(self.strain_energy(grad_xi)? * k.det_grad_xi)
    }
}

#[cfg(test)]
mod tests {
    use super::super::kinematics::test_util::*;
    use super::*;

    /// A stress-and-tangent function of F, as the tangent checks compare them.
    type PiolaTangent<'a> = dyn Fn(&Matrix2<f64>) -> (Matrix2<f64>, Tangent) + 'a;

    const MAT: NeoHookean = NeoHookean { shear: 1.0, bulk: 100.0 };

    fn tangent_close(fd: &Tangent, t: &Tangent, rel: f64) -> bool {
        let scale = t.iter().flatten().map(|m| m.abs().max()).fold(1.0, f64::max);
        t.iter().flatten().zip(fd.iter().flatten()).all(|(a, b)| max_abs_diff(a, b) <= rel * scale)
    }

    fn fd_tangent(
        f: impl Fn(&Matrix2<f64>) -> Result<Matrix2<f64>, DomainError>,
        g: &Matrix2<f64>,
    ) -> Tangent {
        let h = 1e-6;
        let mut t: Tangent = [[Matrix2::zeros(); 2]; 2];
        for (k, row) in t.iter_mut().enumerate() {
            for (l, entry) in row.iter_mut().enumerate() {
                let e = unit(k, l) * h;
                let p = f(&(g + e)).expect("admissible");
                let m = f(&(g - e)).expect("admissible");
                *entry = (p - m) / (2.0 * h);
            }
        }
        t
    }

    #[test]
    fn zero_stress_at_identity() {
        let i = Matrix2::identity();
        let s = MAT.cauchy(&i).unwrap();
        assert!(s.abs().max() <= 1e-14, "{s}");
        assert!(MAT.cauchy_zz(&i).unwrap().abs() <= 1e-14);
        assert!(MAT.von_mises(&i).unwrap().abs() <= 1e-14);
        assert!(MAT.strain_energy(&i).unwrap().abs() <= 1e-14);
        assert!(MAT.energy_density_current(&i).unwrap().abs() <= 1e-14);
    }

    #[test]
    fn zero_stress_under_rigid_rotation() {
        for theta in [0.3, 1.0, 2.5, -1.7] {
            // ξ = Qᵀx ⇒ ∇ξ = Qᵀ.
            let g = rotation(theta).transpose();
            let s = MAT.cauchy(&g).unwrap();
            assert!(s.abs().max() <= 1e-12, "θ = {theta}: {s}");
            assert!(MAT.cauchy_zz(&g).unwrap().abs() <= 1e-12);
            assert!(MAT.strain_energy(&g).unwrap().abs() <= 1e-12);
        }
    }

    #[test]
    fn frame_indifference_and_symmetry() {
        let mut rng = Lcg(2024);
        for _ in 0..20 {
            let g = rng.near_identity(0.5);
            let q = rotation(3.0 * rng.next());
            // F → QF ⇔ ∇ξ → ∇ξ Qᵀ.
            let s = MAT.cauchy(&g).unwrap();
            let s_rot = MAT.cauchy(&(g * q.transpose())).unwrap();
            let scale = s.abs().max().max(1.0);
            assert!(max_abs_diff(&s_rot, &(q * s * q.transpose())) < 1e-12 * scale);
            assert!((s[(0, 1)] - s[(1, 0)]).abs() < 1e-13 * scale);
            let zz = MAT.cauchy_zz(&g).unwrap();
            assert!((MAT.cauchy_zz(&(g * q.transpose())).unwrap() - zz).abs() < 1e-12 * scale);
            let vm = MAT.von_mises(&g).unwrap();
            assert!((MAT.von_mises(&(g * q.transpose())).unwrap() - vm).abs() < 1e-11 * scale);
        }
    }

    #[test]
    fn split_adds_up() {
        let mut rng = Lcg(5);
        for _ in 0..10 {
            let g = rng.near_identity(0.5);
            let s = MAT.cauchy(&g).unwrap();
            let d = MAT.cauchy_deviatoric(&g).unwrap();
            let p = MAT.cauchy_volumetric(&g).unwrap();
            assert!(max_abs_diff(&s, &(d + Matrix2::identity() * p)) < 1e-12);
            let w = MAT.strain_energy(&g).unwrap();
            let wd = MAT.strain_energy_deviatoric(&g).unwrap();
            let wv = MAT.strain_energy_volumetric(&g).unwrap();
            assert!((w - wd - wv).abs() < 1e-12);
        }
    }

    #[test]
    fn tangents_match_central_fd() {
        let mut rng = Lcg(99);
        let mats = [MAT, NeoHookean::new(3.0, 7.0)];
        for mat in mats {
            for _ in 0..8 {
                let g = rng.near_identity(0.45);
                let (s, t) = mat.cauchy_tangent(&g).unwrap();
                assert!(max_abs_diff(&s, &mat.cauchy(&g).unwrap()) < 1e-14);
                let fd = fd_tangent(|x| mat.cauchy(x), &g);
                assert!(tangent_close(&fd, &t, 1e-6), "full tangent at {g}");

                let (sd, td) = mat.cauchy_deviatoric_tangent(&g).unwrap();
                assert!(max_abs_diff(&sd, &mat.cauchy_deviatoric(&g).unwrap()) < 1e-14);
                let fdd = fd_tangent(|x| mat.cauchy_deviatoric(x), &g);
                assert!(tangent_close(&fdd, &td, 1e-6), "deviatoric tangent at {g}");

                let (p, dp) = mat.cauchy_volumetric_gradient(&g).unwrap();
                assert_eq!(p, mat.cauchy_volumetric(&g).unwrap());
                let h = 1e-6;
                for k in 0..2 {
                    for l in 0..2 {
                        let e = unit(k, l) * h;
                        let fd = (mat.cauchy_volumetric(&(g + e)).unwrap()
                            - mat.cauchy_volumetric(&(g - e)).unwrap())
                            / (2.0 * h);
                        assert!((fd - dp[(k, l)]).abs() < 1e-6 * dp.abs().max().max(1.0));
                    }
                }
            }
        }
    }

    /// `P(F)` with central differences in `F` (total-Lagrangian tangents).
    fn fd_tangent_f(p: impl Fn(&Matrix2<f64>) -> Matrix2<f64>, f: &Matrix2<f64>) -> Tangent {
        let h = 1e-6;
        let mut t: Tangent = [[Matrix2::zeros(); 2]; 2];
        for (k, row) in t.iter_mut().enumerate() {
            for (l, entry) in row.iter_mut().enumerate() {
                let e = unit(k, l) * h;
                *entry = (p(&(f + e)) - p(&(f - e))) / (2.0 * h);
            }
        }
        t
    }

    #[test]
    fn piola_is_the_pulled_back_cauchy_stress() {
        // P = J σ(F⁻¹) F⁻ᵀ, part by part, with σ from the Eulerian kernels (which take ∇ξ = F⁻¹)
        let mut rng = Lcg(77);
        for mat in [MAT, NeoHookean::new(3.0, 7.0)] {
            for _ in 0..20 {
                let f = rng.near_identity(0.5);
                let g = f.try_inverse().expect("invertible");
                let (j, finv_t) = deformation(&f).unwrap();
                assert!((j - f.determinant()).abs() < 1e-14 && max_abs_diff(&finv_t, &g.transpose()) < 1e-12);
                let scale = mat.cauchy(&g).unwrap().abs().max().max(1.0);
                let (pd, _) = mat.piola_deviatoric_tangent(&f).unwrap();
                let (pv, _) = mat.piola_volumetric_tangent(&f).unwrap();
                let (p, _) = mat.piola_tangent(&f).unwrap();
                let sd = mat.cauchy_deviatoric(&g).unwrap();
                let sv = mat.cauchy_volumetric(&g).unwrap();
                assert!(max_abs_diff(&pd, &(sd * finv_t * j)) < 1e-12 * scale);
                assert!(max_abs_diff(&pv, &(finv_t * (sv * j))) < 1e-12 * scale);
                assert!(max_abs_diff(&p, &(mat.cauchy(&g).unwrap() * finv_t * j)) < 1e-12 * scale);
            }
        }
        // no stress in the reference state or under a rigid rotation
        for f in [Matrix2::identity(), rotation(0.7), rotation(-2.2)] {
            assert!(MAT.piola_tangent(&f).unwrap().0.abs().max() < 1e-12);
        }
    }

    #[test]
    fn piola_tangents_match_central_fd() {
        let mut rng = Lcg(123);
        for mat in [MAT, NeoHookean::new(3.0, 7.0)] {
            for _ in 0..8 {
                let f = rng.near_identity(0.45);
                let cases: [(&PiolaTangent<'_>, &str); 3] = [
                    (&|x| mat.piola_deviatoric_tangent(x).unwrap(), "deviatoric"),
                    (&|x| mat.piola_volumetric_tangent(x).unwrap(), "volumetric"),
                    (&|x| mat.piola_tangent(x).unwrap(), "full"),
                ];
                for (pt, name) in cases {
                    let (_, t) = pt(&f);
                    let fd = fd_tangent_f(|x| pt(x).0, &f);
                    assert!(tangent_close(&fd, &t, 1e-6), "{name} Piola tangent at {f}");
                }
                // P is the derivative of the energy W_s(F) = strain_energy(F⁻¹)
                let (p, _) = mat.piola_tangent(&f).unwrap();
                let w = |x: &Matrix2<f64>| mat.strain_energy(&x.try_inverse().unwrap()).unwrap();
                for k in 0..2 {
                    for l in 0..2 {
                        let e = unit(k, l) * 1e-6;
                        let fd = (w(&(f + e)) - w(&(f - e))) / 2e-6;
                        assert!((fd - p[(k, l)]).abs() < 1e-6 * p.abs().max().max(1.0));
                    }
                }
            }
        }
        // a wrong (transposed) tangent is detected
        let f = Matrix2::new(1.1, 0.3, -0.2, 0.9);
        let (_, t) = MAT.piola_tangent(&f).unwrap();
        let wrong: Tangent = [[t[0][0], t[1][0]], [t[0][1], t[1][1]]];
        assert!(!tangent_close(&fd_tangent_f(|x| MAT.piola_tangent(x).unwrap().0, &f), &wrong, 1e-6));
        // an inverted or degenerate F is a domain error
        for f in [Matrix2::new(1.0, 0.0, 0.0, -1.0), Matrix2::zeros(), Matrix2::new(f64::NAN, 0.0, 0.0, 1.0)]
        {
            assert!(MAT.piola_tangent(&f).is_err() && deformation(&f).is_err());
        }
    }

    #[test]
    fn tangent_fd_check_can_fail() {
        // Guard against a vacuous comparison: a wrong tangent (transposed index) is detected.
        let g = Matrix2::new(1.1, 0.3, -0.2, 0.9);
        let (_, t) = MAT.cauchy_tangent(&g).unwrap();
        let wrong: Tangent = [[t[0][0], t[1][0]], [t[0][1], t[1][1]]];
        let fd = fd_tangent(|x| MAT.cauchy(x), &g);
        assert!(!tangent_close(&fd, &wrong, 1e-6));
    }

    /// Lateral stretch `λ₂` with `σ_yy = 0` for `F = diag(λ₁, λ₂)` (§9), by Newton on the kernels.
    fn uniaxial_lambda2(mat: &NeoHookean, l1: f64) -> f64 {
        let mut l2 = 1.0 / l1;
        for _ in 0..50 {
            let g = Matrix2::new(1.0 / l1, 0.0, 0.0, 1.0 / l2);
            let (s, t) = mat.cauchy_tangent(&g).unwrap();
            // d(∇ξ)₁₁/dλ₂ = −1/λ₂².
            let ds = t[1][1][(1, 1)] * (-1.0 / (l2 * l2));
            let step = s[(1, 1)] / ds;
            l2 -= step;
            if step.abs() < 1e-15 {
                break;
            }
        }
        let g = Matrix2::new(1.0 / l1, 0.0, 0.0, 1.0 / l2);
        let s = mat.cauchy(&g).unwrap();
        assert!(s[(1, 1)].abs() < 1e-10, "σ_yy = {}", s[(1, 1)]);
        assert!(s[(0, 1)].abs() < 1e-14);
        l2
    }

    #[test]
    fn plane_strain_uniaxial_stress() {
        for (l1, expected) in [(1.2, 0.836210), (1.5, 0.671816), (2.0, 0.507297)] {
            let l2 = uniaxial_lambda2(&MAT, l1);
            assert!((l2 - expected).abs() < 1e-6, "λ₁ = {l1}: λ₂ = {l2:.8}");
            // Closed form of §9 holds at the root.
            let j: f64 = l1 * l2;
            let r = j.powf(-5.0 / 3.0) * (l2 * l2 - (l1 * l1 + l2 * l2 + 1.0) / 3.0) + 100.0 * (j - 1.0);
            assert!(r.abs() < 1e-9);
            // Tension along x.
            let g = Matrix2::new(1.0 / l1, 0.0, 0.0, 1.0 / l2);
            assert!(MAT.cauchy(&g).unwrap()[(0, 0)] > 0.0);
        }
    }

    #[test]
    fn stress_is_energy_derivative() {
        // σ = (1/J) (∂W_s/∂F) Fᵀ, with ∂W_s/∂F by central FD on F (∇ξ = F⁻¹).
        let mut rng = Lcg(31337);
        let w_of_f = |f: &Matrix2<f64>| {
            let g = f.try_inverse().expect("invertible");
            MAT.strain_energy(&g).expect("admissible")
        };
        for _ in 0..10 {
            let f = rng.near_identity(0.4);
            let h = 1e-6;
            let mut p = Matrix2::zeros();
            for k in 0..2 {
                for l in 0..2 {
                    let e = unit(k, l) * h;
                    p[(k, l)] = (w_of_f(&(f + e)) - w_of_f(&(f - e))) / (2.0 * h);
                }
            }
            let j = f.determinant();
            let from_energy = p * f.transpose() / j;
            let g = f.try_inverse().expect("invertible");
            let s = MAT.cauchy(&g).unwrap();
            assert!(max_abs_diff(&from_energy, &s) < 1e-6 * s.abs().max().max(1.0), "{from_energy} vs {s}");
            let wc = MAT.energy_density_current(&g).unwrap();
            assert!((wc - MAT.strain_energy(&g).unwrap() / j).abs() < 1e-12);
        }
    }

    #[test]
    fn energy_nonnegative() {
        let mut rng = Lcg(8);
        for _ in 0..50 {
            let g = rng.near_identity(0.6);
            assert!(MAT.strain_energy(&g).unwrap() >= -1e-14);
        }
    }

    #[test]
    fn von_mises_known_value() {
        // F = diag(2, 1): B = diag(4, 1, 1), dev B = diag(2, −1, −1), J = 2,
        // σ_dev = 2^{-5/3} diag(2, −1, −1), so VM = 2^{-5/3} · 3 (G = 1).
        let g = Matrix2::new(0.5, 0.0, 0.0, 1.0);
        let vm = MAT.von_mises(&g).unwrap();
        assert!((vm - 3.0 * 2f64.powf(-5.0 / 3.0)).abs() < 1e-12, "{vm}");
        let zz = MAT.cauchy_zz(&g).unwrap();
        assert!((zz - (-(2f64.powf(-5.0 / 3.0)) + 100.0)).abs() < 1e-12);
    }

    #[test]
    fn moduli() {
        assert!((MAT.youngs_modulus() - 900.0 / 301.0).abs() < 1e-14);
        assert!((MAT.poisson_ratio() - 298.0 / 602.0).abs() < 1e-14);
    }

    #[test]
    fn domain_error_never_nan() {
        for g in [Matrix2::new(1.0, 0.0, 0.0, -1.0), Matrix2::zeros(), Matrix2::new(f64::NAN, 0.0, 0.0, 1.0)]
        {
            assert!(MAT.cauchy(&g).is_err());
            assert!(MAT.cauchy_zz(&g).is_err());
            assert!(MAT.von_mises(&g).is_err());
            assert!(MAT.cauchy_deviatoric(&g).is_err());
            assert!(MAT.cauchy_volumetric(&g).is_err());
            assert!(MAT.cauchy_tangent(&g).is_err());
            assert!(MAT.cauchy_deviatoric_tangent(&g).is_err());
            assert!(MAT.cauchy_volumetric_gradient(&g).is_err());
            assert!(MAT.strain_energy(&g).is_err());
            assert!(MAT.energy_density_current(&g).is_err());
        }
    }
}
