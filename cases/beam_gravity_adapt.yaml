# Adaptive variant of beam_gravity.yaml: the same scene, the beam at the uniform case's cell and
# its interface at half of it.
# Paper §3.2, Fig. 6: a beam clamped at both walls (it extends past them) sagging under its own
# weight. Expected: zero slope at the walls and mid-span, maximum deflection at mid-span. Without
# dissipation the mid-span oscillates about the Euler–Bernoulli + Timoshenko deflection δ of
# formulation §9 with amplitude δ (first maximum 2δ). Here: L = 1, t = 0.1, G = 2e6, κ = 2e8,
# ρ = 1000, g = 9.81 → δ = 4.61e-3 m (δ/t = 0.046, small-deflection regime; shear term 3.6 %).
name: beam-gravity-adapt
domain: {lower: [0.0, 0.0], upper: [1.0, 0.3]}
# The adaptive variant (issue 12): a 50 × 15 base refined 2 levels around the interface and 1
# through the beam (`interior_level`: bending needs cells through the thickness), so the beam
# has the uniform case's 1/100 cells, its interface 1/200 (w = 1/200 m: a sharper interface, where
# the deflection is lost) and the background 1/50. The band at 1/200 needs the interface
# viscosity: without it the step collapses to 2e-6 s by t = 0.037 s (docs/accuracy.md, "The
# interface viscosity").
mesh:
  cells: [50, 15]
  adapt: {levels: 2, buffer: 4, interior_level: 1}
bodies:
  - rectangle: {lower: [-0.05, 0.1], upper: [1.05, 0.2]}
# The Heaviside half as wide as the paper's, as in beam_gravity.yaml: the smeared surfaces'
# second moment stiffens the beam (docs/accuracy.md, "The beams against a converged reference").
phase_field: {width_cells: 1.0, heaviside: {width: 0.05}}
material: {shear: 2.0e6, bulk: 2.0e8, density: 1000.0}
background: {viscosity: 1.0e-3, interface_viscosity: 1.0}
gravity: [0.0, -9.81]
points:
  - {name: mid, at: [0.5, 0.15]}
time: {t_end: 0.25, dt: 2.0e-4, rtol: 1.0e-4, atol: 1.0e-5}
output: {interval: 0.01}
solver: {background_map: transport}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`: MUMPS's
# LU on a Jacobian kept across steps, Newton converged in the step adaptor's error norm).
# Measured on 2 ranks (2026-12-23): 645 steps (46 rejected), 517 s; 8,400 cells, no adaptation (the sag stays
# inside the band); the first maximum at mid-span 8.925e-3 m, 0.41 % short of the Lagrangian
# solver's 8.962e-3 m at 100 × 10 cells (0.57 % of its 8.977e-3 m at 200 × 20), against 2.0 %
# for the uniform case; mass drift ≤ 8.5e-5, J ∈ [0.99960, 1.00041].
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 645 steps
# (49 rejected), 352 Jacobians for 2773 Newton iterations, 134 s; every expectation met.
# 2026-12-24, the Heaviside's width 0.05 (2 ranks): 1058 steps (173 rejected), 446 Jacobians for
# 4258 Newton iterations, 233 s; the first maximum 8.9694e-3 m at t = 0.0577 s (8.925e-3 m at 0.1):
# 0.29 % short of the Lagrangian solver's 8.9956e-3 m (400 × 40 cells in the beam, rtol 1e-6,
# atol 1e-7; about 0.45 % of its extrapolated 9.01e-3 m); mass drift ≤ 8.4e-5,
# J ∈ [0.99957, 1.00044], φ ∈ [−0.0031, 1.0014].
expect:
  - {quantity: t_final, value: 0.25, tolerance: 1.0e-9}
  - {quantity: min(mid_y), value: 0.141031, tolerance: 1.0e-4}        # 0.15 - 8.969e-3
  - {quantity: max(mass_drift), min: 0.0, max: 2.0e-4}                # measured 8.4e-5
  - {quantity: min(J_min), min: 0.9995, max: 1.0}                     # measured 0.99957
  - {quantity: max(J_max), min: 1.0, max: 1.0006}                     # measured 1.00044
