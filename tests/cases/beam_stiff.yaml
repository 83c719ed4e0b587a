# Issue 13's stiff beam at its test size (64 × 16; until 2026-12-25 cases/beam_stiff.yaml; the
# shipped scene is cases/beam_stiff_adapt.yaml, at 4× the resolution): a light, stiff beam
# clamped at both walls (it extends past them), sagging under its own weight from rest, run
# with the default time tolerances. It is the case on which the step adaptor collapses by
# default: the near-void under the beam sets the step (2.5e-3 s falling to 4e-5 s after
# t = 0.045 s, thousands of steps per period: the gated stress acting on the background's
# compressed map kicks a near-void node under the lower interface, which then rings at the
# bulk-wave period of a cell; docs/accuracy.md, "The stiff beam: what sets its step", and
# scripts/stiff_beam_kick.sh). Weighing the velocity's error by the density
# (time.velocity_error_by_density, the default since 2026-12-25; formulation §5 "The step
# adaptor's error norm") lets the solid's motion set it. Expected: one period of the oscillation (about 0.34 s) in about 200
# steps; the mid-span swings down about 0.076 m (at this resolution: 3.2 cells through the
# thickness) and comes back up.
# Euler–Bernoulli + Timoshenko (formulation §9): L = 2, t = 0.1, G = 2.5e4, κ = 2.5e6, ρ = 10,
# g = 9.81 → static δ = 0.050 m, first maximum 2δ = 0.10 m in the small-deflection theory
# (δ/t = 0.5 is not small: the clamped beam's membrane tension stiffens it).
name: beam-stiff-64x16
domain: {lower: [0.0, 0.0], upper: [2.0, 0.5]}
mesh: {cells: [64, 16]}
bodies:
  - rectangle: {lower: [-0.1, 0.2], upper: [2.1, 0.3]}
material: {shear: 2.5e4, bulk: 2.5e6, density: 10.0}
# μ_b = 1e-3 Pa·s and the default background density (1e-3 ρ_s): a near-void.
background: {viscosity: 1.0e-3}
gravity: [0.0, -9.81]
points:
  - {name: mid, at: [1.0, 0.25]}
# The default step adaptor (rtol = atol = 1e-4, the velocity's error weighed by density and the
# interface Courant limit 0.1; until 2026-12-25 the case set velocity_error_by_density, which
# was off by default).
time: {t_end: 0.34, dt: 1.0e-3}
output: {interval: 0.01}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`: MUMPS's
# LU on a Jacobian kept across steps, Newton converged in the step adaptor's error norm).
# Measured on 2 ranks (198 steps; 145 s with two other jobs on the cores; 18 s on 2026-12-21,
# scripts/check_cases.sh).
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 200 steps
# (41 rejected), 186 Jacobians for 858 Newton iterations, 7 s; every expectation met.
# 2026-12-25, the default interface viscosity (2e-3 √(ρ_s G) h = 0.0312 Pa·s here; 2 ranks): 99
# steps (18 rejected), 3.7 s, lowest mid-span 0.17543 m, 0.17409 m with interface_viscosity: 0
# (the layer's drag at 3.2 cells through the thickness; docs/accuracy.md, "The background's
# defaults").
expect:
  - {quantity: t_final, value: 0.34, tolerance: 1.0e-9}
  - {quantity: steps, min: 60, max: 300}
  - {quantity: min(mid_y), value: 0.1741, tolerance: 2.0e-3}
  - {quantity: max(mass_drift), min: 0.0, max: 0.008}     # measured 0.0056 (0.016 on the 2×2 rule before 2026-12-24)
  - {quantity: min(J_min), min: 0.999, max: 1.0}
