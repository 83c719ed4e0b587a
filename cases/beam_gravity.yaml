# Paper §3.2, Fig. 6: a beam clamped at both walls (it extends past them) sagging under its own
# weight. Expected: zero slope at the walls and mid-span, maximum deflection at mid-span. Without
# dissipation the mid-span oscillates about the Euler–Bernoulli + Timoshenko deflection δ of
# formulation §9 with amplitude δ (first maximum 2δ). Here: L = 1, t = 0.1, G = 2e6, κ = 2e8,
# ρ = 1000, g = 9.81 → δ = 4.61e-3 m (δ/t = 0.046, small-deflection regime; shear term 3.6 %).
name: beam-gravity
domain: {lower: [0.0, 0.0], upper: [1.0, 0.3]}
mesh: {cells: [100, 30]}
bodies:
  - rectangle: {lower: [-0.05, 0.1], upper: [1.05, 0.2]}
# A Heaviside half as wide as the paper's (h = 0.05 in H = ½[tanh((φ − a)/h) + 1]): the smeared
# surfaces add to the second moment of the stress weight, ∫ Ĥ y² dy, which stiffens the beam in
# bending (1.3 % at h = 0.1 and 0.4 % at h = 0.05 for this profile on the 2×2 rule; the mass
# ∫ Ĥ dy is exact either way). The first maximum is then 0.98 % short of the Lagrangian
# solver's 8.9956e-3 m (400 × 40 cells, tight tolerances) instead of 2.4 %, in the same steps
# (docs/accuracy.md, "The beams against a converged reference").
phase_field: {width_cells: 1.0, heaviside: {width: 0.05}}
material: {shear: 2.0e6, bulk: 2.0e8, density: 1000.0}
# The interface viscosity (formulation §4.3, 1000 μ_b) keeps the interface's light nodes with the
# beam, so the background that the sagging beam compresses stays out of the cells the stress
# gate reads (docs/accuracy.md, "The interface viscosity"): 4.3x fewer steps, 24x less mass drift.
background: {viscosity: 1.0e-3, interface_viscosity: 1.0}
gravity: [0.0, -9.81]
points:
  - {name: mid, at: [0.5, 0.15]}
time: {t_end: 0.25, dt: 2.0e-4, rtol: 1.0e-4, atol: 1.0e-5}
output: {interval: 0.01}
solver: {background_map: transport}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`: MUMPS's
# LU on a Jacobian kept across steps, Newton converged in the step adaptor's error norm).
# Measured on 2 ranks (2026-12-23, another job on the cores): 474 steps (37 rejected), 134 s;
# the first maximum at mid-span is 8.779e-3 m = 0.952 × 2δ at t = 0.057 s, mass drift
# ≤ 6.5e-5, J ∈ [0.99968, 1.00032]. Without the interface viscosity: 2016 steps (190 rejected),
# 513 s, first maximum 8.781e-3 m, mass drift ≤ 1.56e-3.
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 475 steps
# (40 rejected), 174 Jacobians for 1650 Newton iterations, 25 s; every expectation met.
# 2026-12-24, the Heaviside's width 0.05 (2 ranks): 455 steps (27 rejected), 119 Jacobians for 1406
# Newton iterations, 26 s; the first maximum 8.907e-3 m (8.779e-3 m at 0.1), mass drift ≤ 3.3e-5,
# J ∈ [0.99966, 1.00035], φ ∈ [−0.0003, 0.9992].
expect:
  - {quantity: t_final, value: 0.25, tolerance: 1.0e-9}
  - {quantity: min(mid_y), value: 0.141093, tolerance: 2.0e-4}        # 0.15 - 8.907e-3
  - {quantity: max(mass_drift), min: 0.0, max: 2.0e-4}                # measured 3.3e-5
  - {quantity: min(J_min), min: 0.9995, max: 1.0}
  - {quantity: max(J_max), min: 1.0, max: 1.0005}
