# Adaptive variant of translate_disc.yaml (same scene, same finest cell).
# Transport only: a disc carried by a uniform velocity. Q1 holds ξ = x − c t exactly, so
# `xi_error_max` in diagnostics.csv stays at solver tolerance.
name: translate-disc-adapt
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
# The adaptive variant (issue 12): a 10 × 10 base refined 2 levels around the disc (finest
# cell 1/40, the uniform case's); every transfer keeps ξ = x − c t exact.
mesh:
  cells: [10, 10]
  adapt: {levels: 2, buffer: 4}
bodies:
  - disc: {center: [0.3, 0.5], radius: 0.15}
phase_field: {width_cells: 1.5}
velocity: {uniform: [0.2, 0.05]}
time: {t_end: 1.0, dt: 0.01}
output: {interval: 0.1}
# The linear solver is PETSc's default (GMRES on block-Jacobi ILU(0)), which suits the
# transport's mass-dominated blocks; the Newton tolerances are this case's own.
petsc:
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
# Measured on 2 ranks (2026-12-20): 23 steps, 2 adaptations; scripts/check_cases.sh checks these.
expect:
  - {quantity: t_final, value: 1.0, tolerance: 1.0e-9}
  - {quantity: max(xi_error_max), min: 0.0, max: 1.0e-9}        # measured 3.9e-11
  - {quantity: min(phi_min), min: -0.045, max: -0.035}          # measured -0.0388
  - {quantity: final.phase_volume, value: 0.077137, tolerance: 2.0e-5}
  - {quantity: adaptations.count, min: 1, max: 4}               # measured 2
