# Adaptive variant of bar_clamped.yaml (same scene, same finest cell).
# Paper §3.1, Fig. 4: a bar clamped at the left wall (it extends past the wall, where v = 0)
# and stretched at its right end by a material drive. Expected: the bar elongates and thins
# laterally; in the quasi-static limit the lateral stretch follows the plane-strain uniaxial
# λ₂(λ₁) of formulation §9 (track with the material points `top`/`bottom`).
name: bar-clamped-adapt
domain: {lower: [0.0, 0.0], upper: [2.0, 0.6]}
# The adaptive variant (issue 12): a 50 × 15 base refined 2 levels around the interface and through the bar (`interior_level`), so the bar and its band have the uniform case's cells (1/100 m) and the background 2–4× their size; the mesh follows the bar's end as it is pulled. SUPG as in the uniform case (a wiggle of φ in the interface tail folds the map under the clamped corner without it).
mesh:
  cells: [50, 15]
  adapt: {levels: 2, buffer: 3, interior_level: 2}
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
# LU on a Jacobian reused across steps). Until 2026-12-24 this case kept the lagged LU: with the
# reused Jacobian 2 ranks folded at t = 4.69 s at the bar's end. The cause was the reuse's
# bookkeeping (a Jacobian built in a solve that failed at its first correction was not
# recorded, so the retries ran on it at shifts far from its own), fixed then: 2 ranks complete.
# Measured on 2 ranks (2026-12-21, scripts/check_cases.sh, LU at every Newton iteration): 213
# steps, 76 s; 2026-12-22 with the default solver: 217 steps, 65 s, every expectation met; the uniform case's
# results to 1e-4 (tip 1.3211 against 1.3212 m, thickness 0.07068 against 0.07070 m).
# 2026-12-24, 2 levels (1/100 m) with SUPG and the τ above (2 ranks): 221 steps (82 rejected),
# 5,340–6,096 cells against the uniform case's 12,000, 174 s against 219 s; tip 1.32019 m and
# thickness 0.07089 m (uniform 1.32004, 0.07090), mass drift ≤ 0.139 % (uniform 0.156 %).
# 2026-12-25, with the drive's τ holding it, dt_max and the compact drive indicator (as the
# uniform case; scripts/check_cases.sh, 2 ranks): 289 steps, 132 s against the uniform case's
# 191 s; tip 1.449475 m, thickness 0.062217 m and drift ≤ 0.161 %, the uniform case's to 1e-6 m
# and 4e-6.
# 2026-12-25, the interface Courant limit (time.interface_courant, default 0.2 cells per step)
# in place of dt_max (scripts/check_cases.sh, 2 ranks): 319 steps, 82 s; tip 1.449476 m,
# thickness 0.062222 m, mass drift ≤ 0.146 %, the uniform case's to 1e-6 m.
# 2026-12-25, the step adaptor's new defaults (the velocity's error weighed by density, the
# interface Courant limit 0.1; scripts/check_cases.sh, 2 ranks, tests beside it): 605 steps,
# 230 s; tip 1.44948 m, thickness 0.06232 m, mass drift ≤ 0.112 %, φ ≥ −0.0166, the uniform
# case's to 1e-6 m.
expect:
  - {quantity: t_final, value: 5.0, tolerance: 1.0e-9}
  - {quantity: last(tip_x), value: 1.4495, tolerance: 0.003}              # 0.95 -> 1.45 m (0.95 + 0.1 × 5)
  - {quantity: last(top_y - bottom_y), value: 0.0622, tolerance: 0.002}   # 0.100 -> 0.062 m
  - {quantity: max(mass_drift), min: 0.0, max: 0.002}                     # measured 0.00146 (issue 12 asks ≤ 0.2 %)
  - {quantity: last(drive0_vx), value: 0.0996, tolerance: 0.001}          # the drive's slip: 0.36 %
  - {quantity: min(J_min), min: 0.998, max: 1.0}                          # measured 0.99870
  - {quantity: max(J_max), value: 1.0170, tolerance: 0.001}               # measured 1.01698
  - {quantity: min(phi_min), min: -0.02, max: 0.0}                        # measured -0.0166 (SUPG; -0.0132 on the error norm before 2026-12-25)
