# Adaptive variant of rotate_disc.yaml (same scene, same finest cell).
# Transport only: a disc off the centre carried once around by a rigid rotation (ω = 2π rad/s,
# t_end = 1 s). The exact solution returns to the start: compare phase_volume and xi_error_max.
name: rotate-disc-adapt
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
# The adaptive variant (issue 12): a 16 × 16 base refined 2 levels around the disc (finest
# cell 1/64, the uniform case's); the mesh follows the disc round.
mesh:
  cells: [16, 16]
  adapt: {levels: 2, buffer: 4}
bodies:
  - disc: {center: [0.5, 0.72], radius: 0.12}
phase_field: {width_cells: 2.0}
velocity:
  rotation: {center: [0.5, 0.5], omega: 6.283185307179586}
time: {t_end: 1.0, dt: 0.002, rtol: 1.0e-4, atol: 1.0e-4}
output: {interval: 0.05}
# The linear solver is PETSc's default (GMRES on block-Jacobi ILU(0)), which suits the
# transport's mass-dominated blocks; the Newton tolerances are this case's own.
petsc:
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
  # As rotate_disc.yaml: the step adaptor controls the largest local error (the interface's),
  # so that the adapted and the uniform mesh are held to the same error.
  ts_adapt_wnormtype: infinity
# Measured on 2 ranks (2026-12-21): 334 steps (the uniform case's), 29 adaptations, 12.3 s
# (the uniform case 17.5 s); the same ξ error as the uniform case and 1.07× its volume change.
expect:
  - {quantity: t_final, value: 1.0, tolerance: 1.0e-9}
  - {quantity: final.xi_error_max, value: 3.88e-4, tolerance: 5.0e-5}
  - {quantity: min(phi_min), value: -0.0126, tolerance: 0.003}
  - {quantity: max(phi_max), value: 1.0191, tolerance: 0.003}
  - {quantity: final.phase_volume, value: 0.0502665, tolerance: 2.5e-5}   # initial 0.0502689
  - {quantity: adaptations.count, min: 20, max: 40}              # measured 29
