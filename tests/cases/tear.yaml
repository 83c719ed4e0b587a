# A run that cannot continue (tests/failure.rs): a very soft disc (G = 1 Pa) torn by two drives
# shearing it at ±3 m/s. Its reference map folds inside the solid at t ≈ 0.22 s, every retry
# ends in the same domain error, and the run must stop at time.dt_min with the reason.
name: tear
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [16, 16]}
bodies:
  - disc: {center: [0.5, 0.5], radius: 0.3}
phase_field: {width_cells: 1.5}
material: {shear: 1.0, bulk: 100.0, density: 1000.0}
background: {viscosity: 1.0e-3}
drives:
  - region: {lower: [0.2, 0.2], upper: [0.5, 0.8]}
    velocity: [0.0, 3.0]
  - region: {lower: [0.5, 0.2], upper: [0.8, 0.8]}
    velocity: [0.0, -3.0]
time: {t_end: 0.3, dt: 1.0e-3, dt_min: 1.0e-5}
output: {fields: true, interval: 0.05}
# Plain Galerkin transport: with SUPG (the default) the same tear completes, so this case pins
# the scheme under which it is known to fail.
stabilization: none
petsc: {pc_type: lu}
