# Paper §3.1, Fig. 4: a bar clamped at the left wall (it extends past the wall, where v = 0)
# and stretched at its right end by a material drive. Expected: the bar elongates and thins
# laterally; in the quasi-static limit the lateral stretch follows the plane-strain uniaxial
# λ₂(λ₁) of formulation §9 (track with the material points `top`/`bottom`).
name: bar-clamped
domain: {lower: [0.0, 0.0], upper: [2.0, 0.6]}
mesh: {cells: [100, 30]}
bodies:
  - rectangle: {lower: [-0.1, 0.2], upper: [1.0, 0.4]}
phase_field: {width_cells: 1.5}
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000.0}
# μ_b = 1 Pa·s (as the ball): with 1e-2 a single-node velocity mode grows in the nearly empty
# interface tail under the clamped corner (0.3 m/s by t = 1.28 s) until the map folds there.
background: {viscosity: 1.0}
drives:
  - region: {lower: [0.85, 0.1], upper: [1.1, 0.5]}
    velocity: [0.1, 0.0]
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
expect:
  - {quantity: t_final, value: 5.0, tolerance: 1.0e-9}
  - {quantity: last(tip_x), value: 1.3212, tolerance: 0.003}              # 0.95 -> 1.32 m
  - {quantity: last(top_y - bottom_y), value: 0.0707, tolerance: 0.002}   # 0.100 -> 0.071 m
  - {quantity: max(mass_drift), min: 0.0, max: 0.0035}                    # measured 0.0026 (0.0038 on the 2×2 rule before 2026-12-24)
  - {quantity: min(J_min), min: 0.999, max: 1.0}                          # measured 0.99961
  - {quantity: max(J_max), value: 1.0107, tolerance: 0.001}
  - {quantity: min(phi_min), min: -0.005, max: 0.0}                       # measured -0.0030
