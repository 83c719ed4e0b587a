# Test case (tests/adapt.rs): tests/cases/translate.yaml on a mesh adapted once at t = 0: base
# 12 × 12 cells, 2 levels around the disc (finest cell 1/48), so the mesh has hanging vertices.
# Q1 + BDF2 reproduce ξ = x − c t exactly only if the hanging-vertex constraints reproduce
# linear fields exactly: `xi_error_max` stays at solver tolerance (< 1e-9) on every step.
name: test-adapt-translate
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh:
  cells: [12, 12]
  adapt: {levels: 2, buffer: 2, eps: 0.01}
bodies:
  - disc: {center: [0.35, 0.45], radius: 0.15}
phase_field: {width_cells: 1.5}
velocity: {uniform: [0.3, 0.1]}
time: {t_end: 0.3, dt: 0.01}
output: {interval: 0.15}
petsc:
  ksp_type: gmres
  pc_type: bjacobi
  sub_pc_type: lu
  ksp_rtol: 1.0e-12
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
