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
petsc:
  ksp_type: gmres
  pc_type: bjacobi
  sub_pc_type: ilu
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
# Measured on 2 ranks with the default SUPG (2026-12-20): 119 steps, 7.6 s. φ overshoots to
# [-0.101, 1.068] (issue 16, item 4: SUPG must not overshoot more than Galerkin); these state
# what the case gives today, so that a fix shows as a change here.
expect:
  - {quantity: t_final, value: 1.0, tolerance: 1.0e-9}
  - {quantity: final.xi_error_max, value: 3.16e-3, tolerance: 3.0e-4}
  - {quantity: min(phi_min), value: -0.101, tolerance: 0.005}
  - {quantity: max(phi_max), value: 1.068, tolerance: 0.005}
  - {quantity: final.phase_volume, value: 0.050263, tolerance: 2.5e-5}   # initial 0.050269
