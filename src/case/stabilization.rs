//! `stabilization:`: SUPG or plain Galerkin for the φ and ξ transport equations.

use super::*;

/// Stabilization of the φ and ξ transport equations (formulation §6; `src/model/stabilization.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stabilization {
    /// `supg` (default of the transport problem): test functions `w + τ v·∇w` on the strong
    /// transport residuals, `τ = ((2/t_end)² + (2|v|/h)² + (4 L ε²/h²)²)^{-1/2}`. Transport has
    /// no physical diffusion, so plain Galerkin rings with a sharp profile (a 1-cell disc carried
    /// once around: φ ∈ [−0.343, 1.071] without, [−0.023, 1.028] with); SUPG vanishes at rest
    /// and fades where the Allen–Cahn diffusion dominates.
    #[default]
    Supg,
    /// `none` (default of the solid-mechanics problem): plain Galerkin, the paper's scheme. In
    /// the measured solid scenes φ stayed within [−0.05, 1.05] without SUPG, and the solid mass
    /// drifted less (disc 1.6e-3 vs 2.5e-3; a disc carried at 1 m/s 4e-3 vs 2e-2).
    None,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::test_cases::*;

    #[test]
    fn stabilization_key_in_both_problems() {
        // default supg for transport, none for mechanics, written in the resolved case; both
        // values accepted in both problems
        for (text, default, other) in [(VALID, "supg", "none"), (MECH_MINIMAL, "none", "supg")] {
            let c = parse(text, "t", &[]).unwrap();
            assert!(c.to_yaml().contains(&format!("\nstabilization: {default}\n")), "{}", c.to_yaml());
            let c2 = parse(text, "t", &s(&[&format!("stabilization={other}")])).unwrap();
            assert_ne!(c2.stabilization, c.stabilization);
            assert_eq!(parse(&c2.to_yaml(), "t", &[]).unwrap(), c2);
        }
        assert_eq!(parse(VALID, "t", &[]).unwrap().stabilization, Stabilization::Supg);
        assert_eq!(parse(MECH_MINIMAL, "t", &[]).unwrap().stabilization, Stabilization::None);
        assert_eq!(
            err(VALID, &["stabilization=sugp"]),
            "stabilization: unknown value `sugp`; did you mean `supg`? allowed: supg, none"
        );
        assert!(err(MECH, &["stabilization=true"])
            .starts_with("stabilization: invalid type: boolean `true`, expected one of `supg`, `none`"));
    }
}
