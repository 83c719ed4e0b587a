# Test case (tests/transport.rs): a disc carried by a uniform velocity c = (0.3, 0.1) m/s.
# Q1 reproduces ξ = x − c t exactly and BDF2 integrates it exactly, so `xi_error_max` stays at
# solver tolerance (< 1e-9) on every step. Small (24 × 24 cells) so that a run takes ~1 s.
# The output interval does not divide t_end on purpose: the last output must be at t_end.
name: test-translate
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [24, 24]}
bodies:
  - disc: {center: [0.35, 0.45], radius: 0.15}
phase_field: {width_cells: 1.5}
velocity: {uniform: [0.3, 0.1]}
time: {t_end: 0.5, dt: 0.01}
output: {interval: 0.15}
petsc:
  ksp_type: gmres
  pc_type: bjacobi
  sub_pc_type: lu
  ksp_rtol: 1.0e-12
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
