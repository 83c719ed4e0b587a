# Transport only: a disc carried by a uniform velocity. Q1 holds ξ = x − c t exactly, so
# `xi_error_max` in diagnostics.csv stays at solver tolerance.
name: translate-disc
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [40, 40], element: quad}
bodies:
  - disc: {center: [0.3, 0.5], radius: 0.15}
phase_field: {width_cells: 1.5}
velocity: {uniform: [0.2, 0.05]}
time: {t_end: 1.0, dt: 0.01}
output: {interval: 0.1}
petsc:
  ksp_type: gmres
  pc_type: bjacobi
  sub_pc_type: ilu
  snes_rtol: 1.0e-10
  snes_atol: 1.0e-12
