# Transport only: a disc off the centre carried once around by a rigid rotation (ω = 2π rad/s,
# t_end = 1 s). The exact solution returns to the start: compare phase_volume and xi_error_max.
name: rotate-disc
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [64, 64], element: quad}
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
  # The step adaptor controls the largest local error, not the RMS over all dofs: the error
  # lives in the interface (a few % of the nodes), which the RMS averages down. With the RMS
  # (PETSc's default) the adaptor took 119 steps of Courant number ~0.75 at the disc, where
  # BDF2's dispersion made φ overshoot to [-0.101, 1.068] (issue 16, item 4; formulation §6).
  ts_adapt_wnormtype: infinity
# Measured on 2 ranks (2026-12-20, with the CI running beside it): 334 steps, 63 s; 19 s on
# 2026-12-21 (scripts/check_cases.sh).
expect:
  - {quantity: t_final, value: 1.0, tolerance: 1.0e-9}
  - {quantity: final.xi_error_max, value: 3.88e-4, tolerance: 5.0e-5}
  - {quantity: min(phi_min), value: -0.0126, tolerance: 0.003}
  - {quantity: max(phi_max), value: 1.0191, tolerance: 0.003}
  - {quantity: final.phase_volume, value: 0.0502665, tolerance: 2.5e-5}   # initial 0.0502688
