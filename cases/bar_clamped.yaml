# Paper §3.1, Fig. 4: a bar clamped at the left wall (it extends past the wall, where v = 0)
# and stretched at its right end by a material drive. Expected: the bar elongates and thins
# laterally; in the quasi-static limit the lateral stretch follows the plane-strain uniaxial
# λ₂(λ₁) of formulation §9 (track with the material points `top`/`bottom`).
name: bar-clamped
domain: {lower: [0.0, 0.0], upper: [2.0, 0.6]}
# 1/100 m cells (issue 12: mass drift ≤ 0.2 %; 0.26 % at the 1/50 m of the case until
# 2026-12-24). On them plain Galerkin transport folds the map under the clamped corner at
# t = 3.2–3.6 s: a wiggle of φ in the interface tail turns the stress gate on over the
# background's folded map. SUPG damps the wiggle (cases/README.md).
mesh: {cells: [200, 60]}
stabilization: supg
bodies:
  - rectangle: {lower: [-0.1, 0.2], upper: [1.0, 0.4]}
phase_field: {width_cells: 1.5}
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000.0}
# μ_b = 1 Pa·s (as the ball): with 1e-2 a single-node velocity mode grows in the nearly empty
# interface tail under the clamped corner (0.3 m/s by t = 1.28 s) until the map folds there.
background: {viscosity: 1.0}
# τ = 0.01 ρ_s L_d |v_d| / E' = 3.79e-6 s (L_d = 0.15 m; README, "The drive slips") holds the
# end at 0.0996 m/s: 1 % slip per unit strain. The default (h / c_p = 3.1e-4 s here) let it slip
# 45 %, to x = 1.32 m instead of 1.45 m, and changed with the mesh. The interface Courant limit
# (time.interface_courant, default 0.1) keeps the end's move per step within a tenth of a cell
# (0.1 m/s × 0.01 s = 0.001 m): without it the adaptor takes steps of up to 0.12 s (1.2 cells),
# BDF2's transport overshoots at the end (φ up to 1.08) and the mass drifts 0.59–0.66 %.
drives:
  - region: {lower: [0.85, 0.1], upper: [1.1, 0.5]}
    velocity: [0.1, 0.0]
    relaxation_time: 3.79e-6
points:
  - {name: tip, at: [0.95, 0.3]}
  - {name: top, at: [0.5, 0.35]}
  - {name: bottom, at: [0.5, 0.25]}
time: {t_end: 5.0, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-3}
output: {interval: 0.25}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`: MUMPS's
# LU on a Jacobian kept across steps, Newton converged in the step adaptor's error norm).
# Measured on 2 ranks (2026-12-20): 223 steps (71 rejected; issue 16, item 7: the counts differ
# from run to run), 951 s with the 2 cores shared; 2026-12-21 (scripts/check_cases.sh): 202
# steps, 97 s, with GMRES on an LU at every Newton iteration; 2026-12-22 with the default
# solver: 213 steps, 90 s, every expectation met.
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 261 steps
# (106 rejected), 397 Jacobians for 1361 Newton iterations, 40 s; every expectation met.
# 2026-12-24, after the fix of the reuse's bookkeeping (a Jacobian built in a failed solve was
# not recorded; 2-rank runs were then cut to dt_min about once in 20): 260 steps, 381 Jacobians,
# 23 s; every expectation met.
# 2026-12-24, on 200 × 60 cells with SUPG and the τ above (2 ranks): 208 steps (58 rejected),
# 219 s; tip 1.32004 m and thickness 0.07090 m against 1.3212 and 0.0707 m on 100 × 30, mass
# drift ≤ 0.156 % against 0.259 %.
# 2026-12-25, with the drive's τ holding it (3.79e-6 s), dt_max 0.02 s and the compact drive
# indicator (formulation §4.6; scripts/check_cases.sh, 2 ranks): 288 steps, 191 s; tip 1.44947 m
# of the 1.45 m an exact drive gives, thickness 0.06222 m, mass drift ≤ 0.162 %.
# 2026-12-25, the interface Courant limit (time.interface_courant, default 0.2 cells per step)
# in place of dt_max (scripts/check_cases.sh, 2 ranks; a test ran beside it): 321 steps, 279 s;
# tip 1.449476 m, thickness 0.062222 m, mass drift ≤ 0.146 %.
# 2026-12-25, the step adaptor's new defaults (the velocity's error weighed by density, the
# interface Courant limit 0.1; scripts/check_cases.sh, 2 ranks, tests beside it): 605 steps,
# 400 s; tip 1.44948 m, thickness 0.06232 m, mass drift ≤ 0.110 %, φ ≥ −0.0166.
expect:
  - {quantity: t_final, value: 5.0, tolerance: 1.0e-9}
  - {quantity: last(tip_x), value: 1.4495, tolerance: 0.003}              # 0.95 -> 1.45 m (0.95 + 0.1 × 5)
  - {quantity: last(top_y - bottom_y), value: 0.0622, tolerance: 0.002}   # 0.100 -> 0.062 m
  - {quantity: max(mass_drift), min: 0.0, max: 0.002}                     # measured 0.00146 (issue 12 asks ≤ 0.2 %)
  - {quantity: last(drive0_vx), value: 0.0996, tolerance: 0.001}          # the drive's slip: 0.36 %
  - {quantity: min(J_min), min: 0.998, max: 1.0}                          # measured 0.99872
  - {quantity: max(J_max), value: 1.0170, tolerance: 0.001}               # measured 1.01696
  - {quantity: min(phi_min), min: -0.02, max: 0.0}                        # measured -0.0166 (SUPG; -0.0132 on the error norm before 2026-12-25)
