# Adaptive variant of bar_necking.yaml (same scene, same finest cell).
# Paper §3.1, Fig. 5: a free bar stretched equally from both ends by material drives.
# Expected: the bar elongates symmetrically and thins most in the middle, away from the
# driven ends ("necking").
name: bar-necking-adapt
domain: {lower: [0.0, 0.0], upper: [2.4, 0.6]}
# The adaptive variant (issue 12): a 60 × 15 base refined 1 level around the interface and through the bar (`interior_level`), so the bar and its band have the uniform case's cells and the background twice their size; the mesh follows the bar as it is pulled.
mesh:
  cells: [60, 15]
  adapt: {levels: 1, buffer: 3, interior_level: 1}
bodies:
  - rectangle: {lower: [0.6, 0.2], upper: [1.8, 0.4]}
phase_field: {width_cells: 1.5}
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000.0}
background: {viscosity: 1.0e-2}
drives:
  - region: {lower: [0.5, 0.1], upper: [0.75, 0.5]}
    velocity: [-0.1, 0.0]
  - region: {lower: [1.65, 0.1], upper: [1.9, 0.5]}
    velocity: [0.1, 0.0]
points:
  - {name: top, at: [1.2, 0.35]}
  - {name: bottom, at: [1.2, 0.25]}
  - {name: right, at: [1.75, 0.3]}
time: {t_end: 3.0, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-3}
output: {interval: 0.2}
# The solver is rmt-petsc's default for a solid case that names none (README, `petsc`: MUMPS's
# LU on a Jacobian kept across steps, Newton converged in the step adaptor's error norm).
# Measured on 2 ranks (2026-12-21, scripts/check_cases.sh, LU at every Newton iteration): 143
# steps, 82 s; 2026-12-22 with the default solver: 143 steps, 59 s, every expectation met; the uniform case's
# results to 1e-4 (right end 1.97247 against 1.9725 m, thickness 0.06972 against 0.0697 m).
# 2026-12-23, the default solver reusing its Jacobian (scripts/check_cases.sh, 2 ranks): 182 steps
# (65 rejected), 263 Jacobians for 945 Newton iterations, 27 s; every expectation met.
expect:
  - {quantity: t_final, value: 3.0, tolerance: 1.0e-9}
  - {quantity: last(top_y - bottom_y), value: 0.0697, tolerance: 0.002}   # 0.100 -> 0.070 m
  - {quantity: last(right_x), value: 1.9725, tolerance: 0.005}            # moved 0.22 of 0.3 m
  - {quantity: max(mass_drift), min: 0.0, max: 0.0025}                    # measured 0.0017 (0.0055 on the 2×2 rule before 2026-12-24)
  - {quantity: min(J_min), min: 0.999, max: 1.0}                          # measured 0.99956
  - {quantity: max(J_max), value: 1.0072, tolerance: 0.001}
  - {quantity: min(phi_min), min: -0.005, max: 0.0}                       # measured -0.0024
