# The bouncing ball of cases/ball_bounce.yaml at test size (tests/solid.rs, ignored): 32²,
# dropped from a gap of 0.15 m (centre at 0.30 m) onto the bottom wall, to t = 0.34 s.
name: ball
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [32, 32]}
bodies:
  - disc: {center: [0.5, 0.3], radius: 0.15}
phase_field: {width_cells: 2.0}
material: {shear: 1.0e5, bulk: 1.0e7, density: 1000.0}
# μ_b = 1 Pa·s (glycerol-like; μ_b/G = 1e-5 s, far below the ball's time scales). With 1e-2 the
# interface layer, sheared by the background flow, becomes unstable near t = 0.1 s at 40².
background: {viscosity: 1.0}
gravity: [0.0, -9.81]
points:
  - {name: center, at: [0.5, 0.3]}
  - {name: bottom, at: [0.5, 0.17]}
time: {t_end: 0.34, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-3}
output: {fields: false}
petsc:
  ksp_type: gmres
  pc_type: lu
  snes_lag_preconditioner: 4
  snes_lag_preconditioner_persists: true
  pc_factor_mat_solver_type: mumps
  snes_rtol: 1.0e-8
