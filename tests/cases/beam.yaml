# The clamped–clamped beam of formulation §9 at test size (tests/solid.rs): L = 1, t = 0.12,
# 12 cells through the thickness, up to just past the first maximum (t ≈ 0.049 s) of the
# mid-span deflection; δ = 3.42e-3 m, δ/t = 0.029.
name: beam
domain: {lower: [0.0, 0.0], upper: [1.0, 0.3]}
mesh: {cells: [100, 30]}
bodies:
  - rectangle: {lower: [-0.05, 0.09], upper: [1.05, 0.21]}
phase_field: {width_cells: 1.0}
material: {shear: 2.0e6, bulk: 2.0e8, density: 1000.0}
background: {viscosity: 1.0e-3}
gravity: [0.0, -9.81]
points:
  - {name: mid, at: [0.5, 0.15]}
solver: {background_map: transport}
time: {t_end: 0.056, dt: 2.0e-4, rtol: 1.0e-3, atol: 1.0e-4}
output: {fields: false}
petsc:
  ksp_type: gmres
  pc_type: lu
  pc_factor_mat_solver_type: mumps
  snes_lag_preconditioner: 4
  snes_lag_preconditioner_persists: true
  snes_rtol: 1.0e-8
