# A bar clamped at the left wall (it extends past it) and stretched slowly at its right end by a
# material drive (tests/solid.rs): its middle section must thin to the plane-strain uniaxial
# λ₂(λ₁) of formulation §9, up to λ₁ ≈ 1.2. Stretch rate 0.2/s: a pressure wave crosses the bar
# in 0.03 s, so the stretch is quasi-static.
name: bar
domain: {lower: [0.0, 0.0], upper: [1.4, 0.4]}
mesh: {cells: [70, 20]}
bodies:
  - rectangle: {lower: [-0.05, 0.15], upper: [1.0, 0.25]}
phase_field: {width_cells: 1.0}
material: {shear: 1.0e4, bulk: 1.0e6, density: 1000.0}
background: {viscosity: 1.0e-2}
drives:
  - region: {lower: [0.9, 0.1], upper: [1.1, 0.3]}
    velocity: [0.2, 0.0]
points:
  - {name: a, at: [0.3, 0.2]}
  - {name: b, at: [0.6, 0.2]}
  - {name: top, at: [0.45, 0.225]}
  - {name: bottom, at: [0.45, 0.175]}
solver: {background_map: transport}
time: {t_end: 1.1, dt: 1.0e-3, rtol: 1.0e-3, atol: 1.0e-4}
output: {fields: false}
petsc:
  ksp_type: gmres
  pc_type: lu
  pc_factor_mat_solver_type: mumps
  snes_lag_preconditioner: 4
  snes_lag_preconditioner_persists: true
  snes_rtol: 1.0e-8
